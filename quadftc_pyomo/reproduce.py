"""``make reproduce``: run the paper's scenario and check the paper claim by claim.

Runs ``scenarios/alpha_change.yaml`` on the persistent path (and once more on
the rebuild path, the paper's way, for the timing claims), plus the other
scenario files for the "various fault events" claims, and every faulty
scenario once more with the FL inversion at the attitude rate (D14), and the
gyro-noise study of :mod:`quadftc_pyomo.noise_study`, then writes
``results/claims.csv`` and ``results/claims.md`` and regenerates
``docs/equations.md``. Every number comes from the runs' ``summary.json``.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from dataclasses import dataclass
from pathlib import Path

from .errors import UserError

ROOT = Path(__file__).resolve().parent.parent
PAPER_PERIOD_MS = 10.0  # paper Sec. 4: attitude controller at 100 Hz
PAPER_HEALTHY_MS = 49.5  # paper Sec. 4, Fig. 7
PAPER_FAULT_MS = 60.0  # paper Sec. 4, Fig. 7
DETECTION_DELAY_S = 0.02  # paper Sec. 4: "within two sampling time periods"
ALPHA_TOL = 0.01  # issue 4: estimate within 0.01 of the truth
RMS_TARGET_M = 0.05  # issue 4: RMS position error target

CLAIM_FIELDS = ("id", "claim", "paper", "reproduced", "holds", "kind", "source", "note")


@dataclass(frozen=True)
class Claim:
    """One row of claims.csv. ``kind`` is "timing" for machine-dependent rows."""

    id: str
    claim: str
    paper: str
    reproduced: str
    holds: str  # "yes", "no" or "n/a"
    kind: str = "result"
    source: str = ""
    note: str = ""


def _yes(cond: bool) -> str:
    return "yes" if cond else "no"


def _fmt(x, spec: str = ".4f", unit: str = "") -> str:
    return "n/a" if x is None else f"{x:{spec}}{unit}"


def _fault(summary: dict, k: int) -> dict | None:
    faults = summary.get("faults", [])
    return faults[k] if k < len(faults) else None


def paper_claims(main: dict, rebuild: dict | None, others: dict[str, dict],
                 improved: dict[str, dict] | None = None,
                 noise_limits: dict[float, float | None] | None = None) -> list[Claim]:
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
        :func:`quadftc_pyomo.noise_study.clean_limits` of the noise study.
    """
    improved = improved or {}
    src = "alpha_change"
    rows: list[Claim] = []
    fa = main.get("false_alarms")
    rows.append(Claim(
        "C1", "No detection during nominal operation (0-2.5 s)", "none (Fig. 4)",
        f"{fa} detection(s); max ||d||/gamma = "
        + _fmt(_ratio(main["fdi"].get("max_norm_d_before_fault"), main["fdi"]["gamma_rpm2"]),
               ".3f"),
        _yes(fa == 0), source=src))
    f1, f2 = _fault(main, 0), _fault(main, 1)
    for k, (f, label) in enumerate(((f1, "stuck at previous speed at 2.5 s"),
                                    (f2, "stuck value change at 3.0 s"))):
        delay = f["delay_s"] if f else None
        note = ""
        if f and f["hold"] and delay is not None and delay > DETECTION_DELAY_S:
            beta = main["fdi"]["beta"]
            a = f["alpha_true"]
            step = ((a * a + beta) ** 0.5 - a) * main["omega_max_rpm"]
            note = (f"A rotor stuck at its own current speed gives no residual: (36) is zero "
                    f"until the reference moves away. Detection (41)-(42) needs a squared-"
                    f"speed mismatch of beta Omega_max^2, i.e. rotor 4's reference {step:.0f} "
                    f"rpm above the stuck {a * main['omega_max_rpm']:.0f} rpm; in this run "
                    f"the NMPC's reference got there after {delay:.3f} s, and the FDI "
                    f"fired on that sample.")
            bw = f.get("beta_for_window")
            b_nom = main["fdi"].get("beta_before_fault")
            if bw is not None and b_nom is not None:
                note += (f" Within 0.02 s the largest ||d|| was {bw / beta:.2f} gamma: the "
                         f"paper's 0.02 s would hold with beta < {bw:.4f} instead of {beta:g}; "
                         f"the largest ||d|| of the nominal phase corresponds to beta = "
                         f"{b_nom:.1e} (noise-free model), so such a beta raises no false "
                         f"alarm here; with sensor noise it might (Sec. 4).")
        rows.append(Claim(
            f"C{2 + 3 * k}", f"Fault event '{label}' detected within 0.02 s",
            "<= 0.02 s", _fmt(delay, ".3f", " s") if f and f["detected"] else "not detected",
            _yes(delay is not None and delay <= DETECTION_DELAY_S + 1e-9), source=src,
            note=note))
        rows.append(Claim(
            f"C{3 + 3 * k}", f"Stuck rotor isolated after '{label}'", "rotor 4",
            f"rotor {f['rotor_isolated']}" if f and f["detected"] else "not isolated",
            _yes(bool(f) and f["rotor_isolated"] == 4), source=src))
        paper_alpha = (0.66, 0.68)[k]
        est = f["alpha_estimated"] if f else None
        true = f["alpha_true"] if f else None
        rows.append(Claim(
            f"C{4 + 3 * k}", f"Stuck value estimated, alpha_{k + 1} (43)",
            f"{paper_alpha:.2f}",
            f"true {_fmt(true)}, estimated {_fmt(est)}",
            _yes(est is not None and abs(est - true) <= ALPHA_TOL
                 and abs(true - paper_alpha) <= ALPHA_TOL), source=src))
    tr = main["tracking"]
    rows.append(Claim(
        "C8", "Trajectory tracking maintained under the faults", "converges (Fig. 6)",
        f"outcome {main['outcome']}; RMS {_fmt(_cm(tr['rms_m']), '.2f', ' cm')}, "
        f"max {_fmt(_cm(tr['max_m']), '.2f', ' cm')}",
        _yes(main["outcome"] == "completed" and tr["rms_m"] is not None
             and tr["rms_m"] < RMS_TARGET_M), source=src))
    yaw = main.get("yaw", {})
    rows.append(Claim(
        "C9", "Yaw given up under fault (not controlled by (28))", "yaw uncontrolled",
        f"max |psi| healthy {_fmt(yaw.get('max_abs_psi_healthy_deg'), '.2f', ' deg')}, "
        f"under fault {_fmt(yaw.get('max_abs_psi_fault_deg'), '.1f', ' deg')}",
        _yes(main["nmpc"]["faulty"]["n"] > 0), source=src))
    rs = main.get("rotor_speeds", {})
    rows.append(Claim(
        "C10", "Rotor-speed references inside [0, Omega_max] (20), (25)", "yes",
        f"[{_fmt(rs.get('ref_min_rpm'), '.0f')}, {_fmt(rs.get('ref_max_rpm'), '.0f')}] rpm; "
        f"{main['nmpc']['healthy']['solver_failures'] + main['nmpc']['faulty']['solver_failures']}"
        " fallback(s)",
        _yes(bool(rs.get("refs_within_bounds"))), source=src))

    # ---- timing claims (machine dependent; excluded from the regression test)
    for cid, mode, paper_ms, label in (("T1", "healthy", PAPER_HEALTHY_MS, "N_p = 5"),
                                       ("T2", "faulty", PAPER_FAULT_MS, "N_f = 8")):
        parts = []
        for name, s in (("rebuild", rebuild), ("persistent", main)):
            if s is not None and s["nmpc"][mode]["n"]:
                b = s["nmpc"][mode]
                parts.append(f"{name} mean {b['mean_ms']:.2f} ms "
                             f"({paper_ms / b['mean_ms']:.1f}x faster than the paper)")
        rows.append(Claim(
            cid, f"Mean NMPC time per step, {mode} ({label})", f"{paper_ms} ms",
            "; ".join(parts) or "n/a", "n/a", kind="timing", source=src))
    over = []
    for name, s in (("rebuild", rebuild), ("persistent", main)):
        if s is not None:
            worst = max((s["nmpc"][m]["p99_ms"] or 0.0) for m in ("healthy", "faulty"))
            over.append((name, worst))
    rows.append(Claim(
        "T3", "NMPC time is above the 10 ms sampling period (not real-time)",
        "yes (49.5 and 60 ms)",
        "; ".join(f"{n}: p99 {w:.2f} ms" for n, w in over) or "n/a",
        _yes(all(w > PAPER_PERIOD_MS for _, w in over)) if over else "n/a",
        kind="timing", source=src))
    h, f = main["nmpc"]["healthy"], main["nmpc"]["faulty"]
    if h["n"] and f["n"]:
        ratio = f["mean_ms"] / h["mean_ms"]
        rows.append(Claim(
            "T4", "Fault NMPC slower than healthy NMPC (N_f = 8 > N_p = 5, yaw model (26))",
            f"{PAPER_FAULT_MS / PAPER_HEALTHY_MS:.2f}x", f"{ratio:.2f}x (persistent)",
            _yes(ratio > 1.0), kind="timing", source=src,
            note="On the persistent path a step costs about one IPOPT call plus 1-2 warm-"
                 "started iterations, whatever N; the paper's cost grew with the model size."
            if ratio <= 1.0 else ""))

    # ---- other scenarios: various stuck values and a change of stuck rotor
    for k, (name, s) in enumerate(sorted(others.items())):
        dets = s.get("faults", [])
        ok = s["outcome"] == "completed" and all(
            d["detected"] and d["rotor_isolated"] == d["rotor"]
            and d["alpha_error"] is not None and d["alpha_error"] <= ALPHA_TOL for d in dets)
        desc = "; ".join(
            f"rotor {d['rotor']} @ {d['t']:.2f} s: "
            + (f"isolated {d['rotor_isolated']} after {d['delay_s']:.3f} s, "
               f"alpha {d['alpha_estimated']:.3f} (true {d['alpha_true']:.3f})"
               if d["detected"] else "not detected")
            for d in dets) or "no fault"
        tr = s["tracking"]
        desc += f"; RMS {_fmt(_cm(tr['rms_m']), '.2f', ' cm')}; {s['false_alarms']} false alarm(s)"
        rows.append(Claim(
            f"S{k + 1}", f"Scenario {name}: every fault detected, isolated and estimated; "
            "tracking kept (RMS < 5 cm)",
            "various stuck values and stuck rotors (abstract)", desc,
            _yes(ok and s["false_alarms"] == 0 and tr["rms_m"] is not None
                 and tr["rms_m"] < RMS_TARGET_M), source=name))

    # ---- improvement D14: FL inversion at the attitude rate
    for k, name in enumerate(sorted(improved)):
        base = main if name == "alpha_change" else others.get(name)
        if base is None:
            continue
        a, b = base["tracking"], improved[name]["tracking"]
        rows.append(Claim(
            f"I{k + 1}", f"Scenario {name} with the FL inversion at 100 Hz (D14)",
            "n/a (not in the paper)",
            f"RMS {_fmt(_cm(a['rms_m']), '.2f')} -> {_fmt(_cm(b['rms_m']), '.2f')} cm, "
            f"max {_fmt(_cm(a['max_m']), '.2f')} -> {_fmt(_cm(b['max_m']), '.2f')} cm; "
            f"yaw rate up to {_fmt(base.get('yaw', {}).get('max_abs_rate_rad_s'), '.1f')} rad/s",
            "n/a", kind="improvement", source=f"{name}_d14"))
    # ---- Sec. 3.2: a Delta_FDI below the control period "to enhance the accuracy"
    if noise_limits:
        fast, slow = noise_limits.get(1000.0), noise_limits.get(100.0)

        def lim(x):
            return "never" if x is None else f"{x:g} rad/s"

        rows.append(Claim(
            "N1", "Delta_FDI below the control period enhances the FDI's accuracy (Sec. 3.2)",
            "yes (1 ms better than 10 ms)",
            f"clean up to gyro noise {lim(fast)} with 1 ms, {lim(slow)} with 10 ms "
            "(results/noise_study.md)",
            _yes((fast or 0.0) >= (slow or 0.0)), kind="study", source="alpha_change",
            note="The observer (32) divides the change of the measured rates by Delta_FDI, "
                 "so white gyro noise reaches the residual ten times larger at 1 ms than at "
                 "10 ms; the paper's advice holds for noise-free rates only."))
    return rows


def _ratio(a, b):
    return None if a is None or not b else a / b


def _cm(x):
    return None if x is None else 100.0 * x


def claims_csv(rows: list[Claim]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CLAIM_FIELDS)
    for r in rows:
        w.writerow([getattr(r, f) for f in CLAIM_FIELDS])
    return buf.getvalue()


def claims_markdown(rows: list[Claim], header: str = "") -> str:
    out = ["# The paper's claims, checked", "",
           "Generated by `make reproduce` from the runs' `summary.json`; do not edit by hand.",
           "Rows T* depend on the machine (2-core runner) and are left out of the regression",
           "test; row N1 is checked by the slow test of the noise study. `holds` says",
           "whether this reproduction confirms the paper's statement.", ""]
    if header:
        out += [header, ""]
    out += ["| id | claim | paper | this package | holds |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        cells = (r.id, r.claim, r.paper, r.reproduced, r.holds)
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    notes = [r for r in rows if r.note]
    if notes:
        out += ["", "## Notes", ""]
        out += [f"- **{r.id}.** {r.note}" for r in notes]
    return "\n".join(out) + "\n"


def with_attitude_rate_inversion(sc):
    """The same scenario with the FL inversion redone at the attitude rate (D14)."""
    from dataclasses import replace

    pos = replace(sc.controller.position, inversion="attitude")
    return replace(sc, name=f"{sc.name}_d14", controller=replace(sc.controller, position=pos))


def _solver_line(summary: dict) -> str:
    info = summary.get("solver", {})
    if not info:
        return ""
    return (f"Closed-loop runs: {info.get('path', '?')} path, IPOPT "
            f"{info.get('ipopt_version', '?')} through {info.get('route', '?')}.")


def main(argv: list[str] | None = None) -> int:
    from .atomic import atomic_write_text
    from .equations import main as equations_main
    from .runner import run
    from .scenario import load_scenario

    ap = argparse.ArgumentParser(prog="python -m quadftc_pyomo.reproduce")
    ap.add_argument("--out", default="results")
    ap.add_argument("--no-rebuild", action="store_true", help="skip the rebuild-path run")
    args = ap.parse_args(argv)
    out = Path(args.out)
    scen = ROOT / "scenarios"
    others: dict[str, dict] = {}
    improved: dict[str, dict] = {}
    try:
        main_res = run(scen / "alpha_change.yaml", out / "alpha_change", solver="persistent")
        print(f"alpha_change (persistent): {main_res.summary['outcome']}")
        rebuild = None
        if not args.no_rebuild:
            rb = run(scen / "alpha_change.yaml", out / "alpha_change_rebuild", solver="rebuild")
            rebuild = rb.summary
            print(f"alpha_change (rebuild): {rb.summary['outcome']}")
        for path in sorted(scen.glob("*.yaml")):
            sc = load_scenario(path)
            if path.stem != "alpha_change":
                res = run(sc, out / path.stem, solver="persistent")
                others[path.stem] = res.summary
                print(f"{path.stem}: {res.summary['outcome']}")
            if sc.faults:
                d14 = with_attitude_rate_inversion(sc)
                res = run(d14, out / d14.name, solver="persistent", figures=False)
                improved[path.stem] = res.summary
                print(f"{d14.name}: {res.summary['outcome']}")
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    from .noise_study import clean_limits, write_study

    print("noise study ...")
    study = write_study(load_scenario(scen / "alpha_change.yaml"), out)
    rows = paper_claims(main_res.summary, rebuild, others, improved, clean_limits(study))
    atomic_write_text(out / "claims.csv", claims_csv(rows))
    atomic_write_text(out / "claims.md", claims_markdown(rows, _solver_line(main_res.summary)))
    print(out / "claims.md")
    return equations_main([])


if __name__ == "__main__":
    sys.exit(main())
