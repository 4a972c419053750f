"""The paper's claims, one function per claim family, checked against ``summary.json``.

Each function takes run summaries (the dicts of :mod:`quadftc_pyomo.outputs.summary`)
and returns :class:`~.targets.Claim` rows with literal ids; :func:`paper_claims`
puts them in the order of ``results/claims.csv``. The paper's reported values come
from :mod:`quadftc_pyomo.paper`, the targets from :mod:`.targets`; :mod:`.render`
writes the rows.
"""

from __future__ import annotations

from ...paper import (
    ALPHA,
    ATTITUDE_PERIOD_S,
    DETECTION_DELAY_S,
    FAULT_TIMES_S,
    NMPC_FAULT_MEAN_MS,
    NMPC_HEALTHY_MEAN_MS,
    NMPC_MEAN_MS,
    STUCK_ROTOR,
)
from ..sweeps.checks import CLIP_TOL, YAW_TORQUE_TOL
from ..sweeps.report import with_sweeps
from .targets import (
    ALPHA_TOL,
    MODES,
    PERIOD_MS,
    RMS_TARGET_M,
    SRC,
    YAW_DRIFT_DEG,
    Claim,
)


def _yes(cond: bool) -> str:
    return "yes" if cond else "no"


def _fmt(x, spec: str = ".4f", unit: str = "") -> str:
    return "n/a" if x is None else f"{x:{spec}}{unit}"


def _ratio(a, b):
    return None if a is None or not b else a / b


def _cm(x):
    return None if x is None else 100.0 * x


def _fault(summary: dict, k: int) -> dict | None:
    faults = summary.get("faults", [])
    return faults[k] if k < len(faults) else None


def _rms_kept(tracking: dict) -> bool:
    return tracking["rms_m"] is not None and tracking["rms_m"] < RMS_TARGET_M


def nominal_claims(main: dict) -> list[Claim]:
    """C1: no detection before the first fault (Fig. 4)."""
    fa = main.get("false_alarms")
    peak = _ratio(main["fdi"].get("max_norm_d_before_fault"), main["fdi"]["gamma_rpm2"])
    return [Claim(
        "C1", f"No detection during nominal operation (0-{FAULT_TIMES_S[0]} s)",
        "none (Fig. 4)", f"{fa} detection(s); max ||d||/gamma = " + _fmt(peak, ".3f"),
        _yes(fa == 0), source=SRC)]


def late_detection_note(main: dict, f: dict) -> str:
    """Why a fault event was detected later than the paper's 0.02 s, from the run."""
    beta, a, delay = main["fdi"]["beta"], f["alpha_true"], f["delay_s"]
    step = ((a * a + beta) ** 0.5 - a) * main["omega_max_rpm"]  # mismatch of beta Omega_max^2
    note = (f"A rotor stuck at its own current speed gives no residual: (36) is zero "
            f"until the reference moves away. Detection (41)-(42) needs a squared-"
            f"speed mismatch of beta Omega_max^2, i.e. rotor {f['rotor']}'s reference "
            f"{step:.0f} rpm above the stuck {a * main['omega_max_rpm']:.0f} rpm; in this "
            f"run the NMPC's reference got there after {delay:.3f} s, and the FDI "
            f"fired on that sample.")
    bw, b_nom = f.get("beta_for_window"), main["fdi"].get("beta_before_fault")
    if bw is not None and b_nom is not None:
        note += (f" Within {DETECTION_DELAY_S:g} s the largest ||d|| was {bw / beta:.2f} "
                 f"gamma: the paper's {DETECTION_DELAY_S:g} s would hold with beta < "
                 f"{bw:.4f} instead of {beta:g}; the largest ||d|| of the nominal phase "
                 f"corresponds to beta = {b_nom:.1e} (noise-free model), so such a beta "
                 f"raises no false alarm here; with sensor noise it might (Sec. 4).")
    return note


def beta_reading_note(main: dict, f: dict) -> str:
    """The paper reads beta as sqrt(beta) Omega_max of speed; (42) makes it beta Omega_max^2."""
    beta, a = main["fdi"]["beta"], f["alpha_true"]
    step = (a * a + beta) ** 0.5 - a  # speed mismatch [Omega_max] giving beta Omega_max^2
    return (f"Reading of beta: the paper (Sec. 4) calls beta = {beta:g} \"an acceptable speed "
            f"tracking mismatch of {100 * beta ** 0.5:g} % of the maximum rotor speed\", i.e. "
            f"sqrt(beta); but (41)-(42) compare ||d|| with sqrt(2) beta Omega_max^2, a mismatch "
            f"of squared speeds of beta Omega_max^2, which is sqrt(beta) Omega_max only from a "
            f"rotor at rest; near the stuck speed {a:.2f} Omega_max it is a speed mismatch of "
            f"{100 * step:.2f} % of Omega_max.")


def fault_event_claims(main: dict, k: int, label: str,
                       ids: tuple[str, str, str]) -> list[Claim]:
    """Detection, isolation and stuck-value estimate of the paper's fault event ``k``.

    Parameters
    ----------
    main : dict
        summary.json of alpha_change.
    k : int
        0 for the rotor stuck at its previous speed, 1 for the change of stuck value.
    label : str
        The event as the claim text names it.
    ids : tuple of str
        Claim ids of the detection, isolation and estimate rows.
    """
    detect_id, isolate_id, alpha_id = ids
    f = _fault(main, k)
    delay = f["delay_s"] if f else None
    late = bool(f and f["hold"] and delay is not None and delay > DETECTION_DELAY_S)
    est = f["alpha_estimated"] if f else None
    true = f["alpha_true"] if f else None
    return [
        Claim(detect_id, f"Fault event '{label}' detected within {DETECTION_DELAY_S:g} s",
              f"<= {DETECTION_DELAY_S:g} s",
              _fmt(delay, ".3f", " s") if f and f["detected"] else "not detected",
              _yes(delay is not None and delay <= DETECTION_DELAY_S + 1e-9), source=SRC,
              note=" ".join(x for x in (late_detection_note(main, f) if late else "",
                                         beta_reading_note(main, f) if k == 0 and f else "")
                            if x)),
        Claim(isolate_id, f"Stuck rotor isolated after '{label}'", f"rotor {STUCK_ROTOR}",
              f"rotor {f['rotor_isolated']}" if f and f["detected"] else "not isolated",
              _yes(bool(f) and f["rotor_isolated"] == STUCK_ROTOR), source=SRC),
        Claim(alpha_id, f"Stuck value estimated, alpha_{k + 1} (43)", f"{ALPHA[k]:.2f}",
              f"true {_fmt(true)}, estimated {_fmt(est)}",
              _yes(est is not None and abs(est - true) <= ALPHA_TOL
                   and abs(true - ALPHA[k]) <= ALPHA_TOL), source=SRC),
    ]


def tracking_claim(main: dict) -> list[Claim]:
    """C8: the trajectory is still tracked under the faults (Fig. 6)."""
    tr = main["tracking"]
    return [Claim(
        "C8", "Trajectory tracking maintained under the faults", "converges (Fig. 6)",
        f"outcome {main['outcome']}; RMS {_fmt(_cm(tr['rms_m']), '.2f', ' cm')}, "
        f"max {_fmt(_cm(tr['max_m']), '.2f', ' cm')}",
        _yes(main["outcome"] == "completed" and _rms_kept(tr)), source=SRC)]


def yaw_claim(main: dict, yaw: dict | None = None) -> list[Claim]:
    """C9: under fault the yaw is given up and its torque predicted by (26).

    ``yaw`` is :func:`quadftc_pyomo.studies.sweeps.checks.yaw_report` of the run's log:
    holds when, at every fault step with an exact estimate, the NMPC's yaw torque
    and the applied one equal (26) recomputed from the logged references, and the
    yaw drifts beyond :data:`YAW_DRIFT_DEG` (it is not regulated). Without a log
    report the row cannot hold.
    """
    y = main.get("yaw", {})
    text = (f"max |psi| healthy {_fmt(y.get('max_abs_psi_healthy_deg'), '.2f', ' deg')}, "
            f"under fault {_fmt(y.get('max_abs_psi_fault_deg'), '.1f', ' deg')}")
    ok = False
    if yaw is not None:
        worst = max(yaw["max_applied_vs_26"] or 0.0, yaw["max_logged_vs_26"] or 0.0)
        ok = (main["nmpc"]["fault"]["n"] > 0 and yaw["checked_steps"] > 0
              and yaw["max_applied_vs_26"] is not None and worst <= YAW_TORQUE_TOL
              and (yaw["max_abs_psi_fault_deg"] or 0.0) > YAW_DRIFT_DEG)
        text += (f"; applied yaw torque = (26) on {yaw['checked_steps']} of "
                 f"{yaw['fault_steps']} fault steps (within {YAW_TORQUE_TOL:g} b Omega_max^2: "
                 f"{_yes(worst <= YAW_TORQUE_TOL)})")
    return [Claim("C9", "Yaw given up under fault, its torque predicted by (26)",
                  "yaw uncontrolled", text, _yes(ok), source=SRC)]


def rotor_bounds_claim(main: dict, clips: dict[str, dict] | None = None) -> list[Claim]:
    """C10: rotor-speed references inside [0, Omega_max] by (20), (25), not by the clip.

    ``clips`` is :func:`quadftc_pyomo.studies.sweeps.checks.clip_report` per run name:
    holds when no run's final clip changed a reference beyond the solver
    tolerance, the recomputed references match the logged ones, and some run
    had the constraints active (else the check says nothing about them).
    """
    rs = main.get("rotor_speeds", {})
    failures = sum(main["nmpc"][m]["solver_failures"] for m in MODES)
    text = (f"[{_fmt(rs.get('ref_min_rpm'), '.0f')}, {_fmt(rs.get('ref_max_rpm'), '.0f')}] rpm; "
            f"{failures} fallback(s)")
    ok = False
    if clips:
        clipped = sum(c["clipped_steps"] for c in clips.values())
        active = {n: c["at_bound_steps"] for n, c in sorted(clips.items()) if c["at_bound_steps"]}
        ok = (bool(rs.get("refs_within_bounds")) and clipped == 0 and bool(active)
              and all(c["logged_match"] for c in clips.values()))
        text += (f"; clip changed a reference (by > {CLIP_TOL:g} Omega_max^2) on {clipped} of "
                 f"{sum(c['steps'] for c in clips.values())} steps of {len(clips)} runs; "
                 "constraints active (a reference on a bound) in "
                 + (", ".join(f"{n} ({k} steps)" for n, k in active.items()) or "no run"))
    return [Claim("C10", "Rotor-speed references inside [0, Omega_max] by (20), (25)", "yes",
                  text, _yes(ok), source=SRC)]


def _timed(main: dict, rebuild: dict | None) -> list[tuple[str, dict]]:
    """The alpha_change runs that have timings, the paper's rebuild path first."""
    return [(name, s) for name, s in (("rebuild", rebuild), ("persistent", main))
            if s is not None]


def mean_time_claims(main: dict, rebuild: dict | None) -> list[Claim]:
    """T1, T2: mean NMPC time per step against the paper's (Fig. 7), per mode."""
    rows = []
    for cid, mode, label in (("T1", "healthy", "N_p = 5"), ("T2", "fault", "N_f = 8")):
        paper_ms = NMPC_MEAN_MS[mode]
        parts = [f"{name} mean {s['nmpc'][mode]['mean_ms']:.2f} ms "
                 f"({paper_ms / s['nmpc'][mode]['mean_ms']:.1f}x faster than the paper)"
                 for name, s in _timed(main, rebuild) if s["nmpc"][mode]["n"]]
        rows.append(Claim(
            cid, f"Mean NMPC time per step, {mode} ({label})", f"{paper_ms} ms",
            "; ".join(parts) or "n/a", "n/a", kind="timing", source=SRC))
    return rows


def real_time_claim(main: dict, rebuild: dict | None) -> list[Claim]:
    """T3: the paper's NMPC is slower than its own sampling period."""
    over = [(name, max((s["nmpc"][m]["p99_ms"] or 0.0) for m in MODES))
            for name, s in _timed(main, rebuild)]
    return [Claim(
        "T3", f"NMPC time is above the {PERIOD_MS:g} ms sampling period (not real-time)",
        f"yes ({NMPC_HEALTHY_MEAN_MS:g} and {NMPC_FAULT_MEAN_MS:g} ms)",
        "; ".join(f"{n}: p99 {w:.2f} ms" for n, w in over) or "n/a",
        _yes(all(w > PERIOD_MS for _, w in over)) if over else "n/a",
        kind="timing", source=SRC)]


def fault_slower_claim(main: dict) -> list[Claim]:
    """T4: the fault NMPC costs more than the healthy one; no row without both modes."""
    h, f = main["nmpc"]["healthy"], main["nmpc"]["fault"]
    if not (h["n"] and f["n"]):
        return []
    ratio = f["mean_ms"] / h["mean_ms"]
    note = ("On the persistent path a step costs about one IPOPT call plus 1-2 warm-"
            "started iterations, whatever N; the paper's cost grew with the model size.")
    return [Claim(
        "T4", "Fault NMPC slower than healthy NMPC (N_f = 8 > N_p = 5, yaw model (26))",
        f"{NMPC_FAULT_MEAN_MS / NMPC_HEALTHY_MEAN_MS:.2f}x", f"{ratio:.2f}x (persistent)",
        _yes(ratio > 1.0), kind="timing", source=SRC, note=note if ratio <= 1.0 else "")]


def _fault_line(d: dict) -> str:
    head = f"rotor {d['rotor']} @ {d['t']:.2f} s: "
    if not d["detected"]:
        return head + "not detected"
    return head + (f"isolated {d['rotor_isolated']} after {d['delay_s']:.3f} s, "
                   f"alpha {d['alpha_estimated']:.3f} (true {d['alpha_true']:.3f})")


def scenario_claims(others: dict[str, dict]) -> list[Claim]:
    """S1, S2, ...: the other scenario files (abstract: "various fault events"), by name."""
    rows = []
    for k, (name, s) in enumerate(sorted(others.items())):
        dets = s.get("faults", [])
        found = all(d["detected"] and d["rotor_isolated"] == d["rotor"]
                    and d["alpha_error"] is not None and d["alpha_error"] <= ALPHA_TOL
                    for d in dets)
        tr = s["tracking"]
        desc = ("; ".join(_fault_line(d) for d in dets) or "no fault") + (
            f"; RMS {_fmt(_cm(tr['rms_m']), '.2f', ' cm')}; {s['false_alarms']} false alarm(s)")
        rows.append(Claim(
            f"S{k + 1}", f"Scenario {name}: every fault detected, isolated and estimated; "
            f"tracking kept (RMS < {_cm(RMS_TARGET_M):g} cm)",
            "various stuck values and stuck rotors (abstract)", desc,
            _yes(s["outcome"] == "completed" and found and s["false_alarms"] == 0
                 and _rms_kept(tr)), source=name))
    return rows


def improvement_claims(main: dict, others: dict[str, dict],
                       improved: dict[str, dict]) -> list[Claim]:
    """I1, I2, ...: tracking with the FL inversion at the attitude rate (D14), by name."""
    rows = []
    for k, name in enumerate(sorted(improved)):
        base = main if name == SRC else others.get(name)
        if base is None:
            continue
        a, b = base["tracking"], improved[name]["tracking"]
        rate = base.get("yaw", {}).get("max_abs_rate_rad_s")
        rows.append(Claim(
            f"I{k + 1}",
            f"Scenario {name} with the FL inversion at {1 / ATTITUDE_PERIOD_S:g} Hz (D14)",
            "n/a (not in the paper)",
            f"RMS {_fmt(_cm(a['rms_m']), '.2f')} -> {_fmt(_cm(b['rms_m']), '.2f')} cm, "
            f"max {_fmt(_cm(a['max_m']), '.2f')} -> {_fmt(_cm(b['max_m']), '.2f')} cm; "
            f"yaw rate up to {_fmt(rate, '.1f')} rad/s",
            "n/a", kind="improvement", source=f"{name}_d14"))
    return rows


def noise_claim(noise_limits: dict[float, float | None]) -> list[Claim]:
    """N1: a Delta_FDI below the control period "to enhance the accuracy" (Sec. 3.2).

    ``noise_limits`` is :func:`quadftc_pyomo.studies.noise_study.clean_limits`: the largest
    clean gyro noise per FDI rate [Hz]; its fastest rate is compared with the
    control rate. No row without a study.
    """
    if not noise_limits:
        return []
    fast_hz, slow_hz = max(noise_limits), 1.0 / ATTITUDE_PERIOD_S
    fast, slow = noise_limits.get(fast_hz), noise_limits.get(slow_hz)
    fast_ms, slow_ms = f"{1e3 / fast_hz:g} ms", f"{PERIOD_MS:g} ms"

    def lim(x):
        return "never" if x is None else f"{x:g} rad/s"

    def rank(x):  # never clean ranks below clean at zero noise
        return -1.0 if x is None else x

    return [Claim(
        "N1", "Delta_FDI below the control period enhances the FDI's accuracy (Sec. 3.2)",
        f"yes ({fast_ms} better than {slow_ms})",
        f"clean up to gyro noise {lim(fast)} with {fast_ms}, {lim(slow)} with {slow_ms} "
        "(results/noise_study.md)",
        _yes(rank(fast) >= rank(slow)), kind="study", source=SRC,
        note="The observer (32) divides the change of the measured rates by Delta_FDI, "
             "so white gyro noise reaches the residual ten times larger at 1 ms than at "
             "10 ms; the paper's advice holds for noise-free rates only.")]


def paper_claims(main: dict, rebuild: dict | None, others: dict[str, dict],
                 improved: dict[str, dict] | None = None,
                 noise_limits: dict[float, float | None] | None = None,
                 checks: dict[str, dict] | None = None,
                 holds: dict | None = None) -> list[Claim]:
    """Claims of the paper checked against the runs' summaries.

    Parameters
    ----------
    main : dict
        summary.json of alpha_change on the persistent path.
    rebuild : dict or None
        summary.json of alpha_change on the rebuild path (timing claims).
    others : dict
        summary.json of other scenarios, by scenario name.
    improved : dict, optional
        summary.json of the scenarios run with ``inversion: attitude`` (D14), by name.
    noise_limits : dict, optional
        :func:`quadftc_pyomo.studies.noise_study.clean_limits` of the noise study.
    checks : dict, optional
        Log checks by run name, ``{"clip": clip_report, "yaw": yaw_report}``
        (``results/claim_checks.json``, :mod:`quadftc_pyomo.studies.sweeps.checks`); C9 and
        C10 cannot hold without them.
    holds : dict, optional
        ``results/sweeps/holds.json``: "holds when" and shares of the :data:`SWEPT` rows.
    """
    t1, t2 = FAULT_TIMES_S
    checks = checks or {}
    rows = [
        *nominal_claims(main),
        *fault_event_claims(main, 0, f"stuck at previous speed at {t1} s", ("C2", "C3", "C4")),
        *fault_event_claims(main, 1, f"stuck value change at {t2} s", ("C5", "C6", "C7")),
        *tracking_claim(main),
        *yaw_claim(main, checks.get(SRC, {}).get("yaw")),
        *rotor_bounds_claim(main, {n: c["clip"] for n, c in checks.items() if "clip" in c}),
        *mean_time_claims(main, rebuild),
        *real_time_claim(main, rebuild),
        *fault_slower_claim(main),
        *scenario_claims(others),
        *improvement_claims(main, others, improved or {}),
        *noise_claim(noise_limits or {}),
    ]
    return with_sweeps(rows, holds)
