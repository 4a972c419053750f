"""Simulation against analysis: the feasibility boundary, harmless faults, disagreements.

For each case, :mod:`quadftc_pyomo.studies.feasibility` gives
the range of stuck values alpha for which the trajectory's thrust and torque
demand from the fault to the end is reachable by the three healthy rotors
inside [0, Omega_max] under (23)-(25) (``alpha_range``), and whether the
rotor is stuck near the speed it would have had anyway from the fault to the
end (``harmless``: no residual over the threshold of (42), no reconfiguration
needed). Each case gets a class:

* ``harmless``: "not detected, not needed" is then its own class, not a miss;
* ``recoverable``: alpha inside the range, not harmless, and the equilibrium yaw rate
  within the gyro's range;
* ``beyond range``: alpha inside the range, not harmless, but on a plant whose gyro has a
  range (``noise.gyro_range``) the equilibrium yaw rate r* of the torque balance (S1)
  (:func:`quadftc_pyomo.studies.spin.equilibrium`, with the drag terms the vehicle
  carries) lies beyond it, or no term bounds the spin (r* unbounded): the rates read are
  clipped once the spin has built up, and the package has no attitude estimator
  (docs/sensors.md);
* ``unrecoverable``: alpha outside the range (or no range at all).

The range check is made only where the scenario's gyro has a range: on the paper's
plant (an exact gyro) no case is ``beyond range`` by analysis, whatever its spin.

A *disagreement* is a ``paper`` case whose simulation contradicts its class:
recoverable but the FTC did not isolate the right rotor or lost control, or
unrecoverable but it kept control. Each gets a cause from its row
(:func:`cause`); the report lists them all.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache

import numpy as np
import pandas as pd

from ...loop.settle import BEYOND, KEPT, UNSETTLED
from ...loop.settle import verdict as settle_verdict

CLASSES = ("harmless", "recoverable", "beyond range", "unrecoverable")


def feasibility():
    """The module :mod:`quadftc_pyomo.studies.feasibility` (imported when first needed)."""
    from .. import feasibility as module

    return module


@lru_cache(maxsize=64)
def _vehicle_and_trajectory(text: str):
    """(QuadParams, trajectory) of a resolved scenario given as JSON (cached per scenario)."""
    from ...control.trajectory import make_trajectory
    from ...physics.params import QuadParams
    from ...spec.scenario import scenario_from_dict

    sc = scenario_from_dict(json.loads(text))
    vehicle = getattr(sc, "vehicle", None)
    params = vehicle.params() if vehicle is not None else QuadParams()
    return params, make_trajectory(sc.trajectory, sc.duration)


def spin_beyond_range(params, rotor: int, alpha: float, gyro_range) -> bool:
    """True if the equilibrium yaw rate r* (S1) of rotor ``rotor`` stuck at ``alpha`` lies
    beyond ``gyro_range`` [rad/s] (r* unbounded counts as beyond); False for an exact gyro
    (``gyro_range`` not a finite number)."""
    if not isinstance(gyro_range, (int, float)) or not math.isfinite(gyro_range):
        return False
    from .. import spin

    r_star = spin.equilibrium(params, rotor, alpha).r_star
    return not math.isfinite(r_star) or abs(r_star) > float(gyro_range)


def _base_key(scenario: dict) -> str:
    """The parts of a scenario the analysis depends on: vehicle, trajectory, duration."""
    keep = {k: scenario[k] for k in ("name", "duration", "trajectory", "vehicle") if k in scenario}
    return json.dumps(keep, sort_keys=True)


def classify(rows: pd.DataFrame, scenarios: dict[str, dict]) -> pd.DataFrame | None:
    """Columns ``alpha_lo``, ``alpha_hi``, ``harmless``, ``fault_class`` per row (by hash).

    ``scenarios`` maps a case hash to its resolved scenario. None for no rows.
    """
    feas = feasibility()
    if not len(rows):
        return None
    out = []
    ranges: dict = {}
    for _, r in rows.iterrows():
        sc = scenarios.get(r["hash"])
        alpha = r.get("alpha_true")
        if sc is None or pd.isna(r.get("rotor")) or alpha is None or pd.isna(alpha):
            out.append({"hash": r["hash"], "alpha_lo": None, "alpha_hi": None,
                        "harmless": None, "fault_class": None})
            continue
        params, traj = _vehicle_and_trajectory(_base_key(sc))
        rotor, t0, t1 = int(r["rotor"]), float(r["t_fault"]), float(sc["duration"])
        key = (_base_key(sc), rotor, t0, t1)
        if key not in ranges:
            ranges[key] = feas.alpha_range(params, traj, rotor, t0, t1)
        rng = ranges[key]
        # no residual from the fault to the end: not detected, and not needed (C2)
        grid = feas.time_grid(t0, t1)
        harmless = bool(feas.harmless(params, traj, rotor, float(alpha), grid,
                                      beta=float(sc["fdi"]["beta"])))
        inside = rng is not None and rng[0] <= float(alpha) <= rng[1]
        if harmless:
            cls = "harmless"
        elif not inside:
            cls = "unrecoverable"
        else:
            beyond = spin_beyond_range(params, rotor, float(alpha),
                                       (sc.get("noise") or {}).get("gyro_range"))
            cls = "beyond range" if beyond else "recoverable"
        out.append({"hash": r["hash"], "alpha_lo": rng[0] if rng else None,
                    "alpha_hi": rng[1] if rng else None, "harmless": harmless,
                    "fault_class": cls})
    return pd.DataFrame(out)


def row_verdict(r) -> str | None:
    """The verdict of a row: its ``verdict`` column, or (rows of a store before version 3)
    the one its loss of control, range and settle columns give (None: no verdict)."""
    v = r.get("verdict")
    if isinstance(v, str):
        return v
    lost = r.get("loss_of_control")
    lost = None if lost is None or pd.isna(lost) else bool(lost)
    beyond = r.get("beyond_range")
    settled = r.get("settled")
    return settle_verdict(lost, bool(beyond) if isinstance(beyond, (bool, np.bool_)) else False,
                          bool(settled) if isinstance(settled, (bool, np.bool_)) else None)


def _isolated_right(r) -> bool:
    iso = r.get("rotor_isolated")
    return bool(r.get("detected")) and not pd.isna(iso) and int(iso) == int(r["rotor"])


STALE_YAW = 0.5
"""[rad] yaw turned within one FL period beyond which its inversion (1b)-(2) is out of date
(the horizontal thrust then points up to ~30 deg off; D14 of docs/decisions.md)."""


def cause(r, beta: float, fl_period: float = 0.1, inversion: str = "position") -> str:
    """Why a ``paper`` case disagrees with the analysis, from its row (docs/campaign.md).

    ``fl_period`` [s] is the FL position period and ``inversion`` where (1b)-(2) is
    inverted (D14); a yaw spinning faster than :data:`STALE_YAW` per FL period with the
    paper's inversion is named as the cause of a loss after the right isolation.
    """
    lost = bool(r.get("loss_of_control"))
    if r["fault_class"] == "unrecoverable":
        lo, hi = r.get("alpha_lo"), r.get("alpha_hi")
        rng = "no alpha" if lo is None or pd.isna(lo) else f"[{lo:.3f}, {hi:.3f}]"
        return (f"saturated but within the bounds: alpha = {r['alpha_true']:.3f} is outside "
                f"{rng}, so the healthy rotors cannot meet the whole demand (they saturate), "
                f"yet up to the end ({r['t_end_s']:.2f} s) the position error stayed at most "
                f"{r['max_m']:.2f} m and the tilt at most {r['max_tilt_deg']:.0f} deg, inside "
                f"the loss-of-control bounds (1 m, 60 deg)")
    spin = float(r.get("max_yaw_rate_rad_s") or 0.0)
    if r["fault_class"] == "beyond range":
        return (f"kept control although the analysis puts the equilibrium yaw rate beyond the "
                f"gyro's range: the yaw rate reached at most {spin:.0f} rad/s and the gyro "
                f"stayed clipped for at most 0.1 s at a time up to the end "
                f"({r['t_end_s']:.2f} s): the trajectory's demand moves the balance (S1), which "
                f"is made in hover")
    if r["outcome"] == "error":
        return f"the case crashed: {r.get('outcome_detail')}"
    if not r.get("detected"):
        bw = r.get("beta_for_window")
        if bw is not None and not pd.isna(bw) and bw < beta:
            return (f"residual below the threshold: the largest ||d|| in the 20 ms after the "
                    f"fault is beta = {bw:.3g} < {beta:g} (42)")
        return "not detected although the residual crossed the threshold: no consistent isolation"
    if not _isolated_right(r):
        return f"isolated rotor {int(r['rotor_isolated'])} instead of rotor {int(r['rotor'])}"
    v = row_verdict(r)
    if not lost and v == BEYOND:
        settled = r.get("yaw_rate_settled_rad_s")
        at = "" if settled is None or pd.isna(settled) else f", settling at {settled:.0f} rad/s"
        return (f"beyond the sensor's range after the right isolation: the yaw rate reached "
                f"{spin:.0f} rad/s{at}, the gyro clipped for more than 0.1 s (no attitude "
                f"estimator: the rates read are wrong)")
    if not lost and v == UNSETTLED:
        return (f"unsettled: the tracking error or the yaw rate still changed by more than the "
                f"settle tolerance at the longest window ({r['t_end_s']:.2f} s)")
    if lost:
        what = (f"lost control at t = {r['t_loss_s']:.2f} s after the right isolation (delay "
                f"{1000 * r['delay_s']:.0f} ms, alpha error {r['alpha_error']:.3f}, "
                f"{int(r['solver_failures'])} NMPC fallbacks)")
        if spin * fl_period > STALE_YAW:
            d14 = "" if inversion == "attitude" else (
                "; the attitude-rate inversion does not keep control either, "
                "campaigns/d14_check.yaml")
            return (f"{what}: yaw spin -- the uncontrolled yaw (28) reaches {spin:.0f} rad/s, "
                    f"{spin * fl_period:.1f} rad per FL period, so the horizontal thrust the "
                    f"manoeuvre needs points the wrong way between updates (D14{d14})")
        return f"{what}: unknown"
    return "unknown"


def disagreements(rows: pd.DataFrame, beta: float, fl_period: float = 0.1,
                  inversion: str = "position") -> pd.DataFrame:  # fmt: skip
    """``paper`` rows whose simulation contradicts their class, each with its cause:
    recoverable but not isolated right or not ``control kept`` (lost, beyond the sensor's
    range, unsettled); unrecoverable but ``control kept``; beyond range by analysis but
    ``control kept``."""
    if "fault_class" not in rows:
        return rows.iloc[0:0]
    paper = rows[rows["baseline"] == "paper"]
    lost = paper["loss_of_control"].fillna(False).astype(bool)
    right = paper.apply(_isolated_right, axis=1).astype(bool) if len(paper) else lost
    kept = pd.Series([row_verdict(r) == KEPT for _, r in paper.iterrows()], index=paper.index,
                     dtype=bool)
    bad_rec = (paper["fault_class"] == "recoverable") & (lost | ~right | ~kept)
    bad_unrec = (paper["fault_class"] == "unrecoverable") & kept & (paper["outcome"] != "error")
    bad_beyond = (paper["fault_class"] == "beyond range") & kept
    out = paper[bad_rec | bad_unrec | bad_beyond].copy()
    out["cause"] = pd.Series([cause(r, beta, fl_period, inversion) for _, r in out.iterrows()],
                             index=out.index, dtype=object)
    return out
