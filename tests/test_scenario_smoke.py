"""Every scenario file flown past its faults, shortened: isolation, estimate, no false alarm.

Each scenario is run as written except that its fault timeline is moved earlier
(first fault at 0.4 s, the spacing kept) and the run ends 0.15 s after the last
fault. The thresholds are the paper's: detection within two sampling periods
(0.02 s, Sec. 4), the stuck rotor isolated by Table 1, the speed estimated by
(43); a later fault is required to be detected only when its change of squared
speed exceeds the threshold (42) by half, following (36).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from quadftc_pyomo.loop.simulation import Outcome, simulate
from quadftc_pyomo.paper import DETECTION_DELAY_S
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
FIRST_FAULT_S = 0.4  # [s] after the start-up transient of every trajectory
TAIL_S = 0.15  # [s] flown after the last fault


def _shortened(path: Path):
    sc = load_scenario(path)
    shift = sc.faults[0].t - FIRST_FAULT_S
    faults = tuple(replace(f, t=round(f.t - shift, 9)) for f in sc.faults)
    return replace(sc, faults=faults), faults[-1].t + TAIL_S


def _with_faults():
    return [p for p in SCENARIOS if load_scenario(p).faults]


def test_only_the_nominal_scenario_has_no_fault():
    # the nominal one is flown without faults by tests/test_closed_loop.py
    assert [p.stem for p in SCENARIOS if p not in _with_faults()] == ["nominal"]


@pytest.mark.parametrize("path", _with_faults(), ids=lambda p: p.stem)
def test_scenario_reaches_its_faults_and_isolates_them(path):
    sc, duration = _shortened(path)
    res = simulate(sc, duration=duration)
    s = res.summary
    assert res.outcome is Outcome.COMPLETED, res.detail
    assert s["t_end_s"] >= sc.faults[-1].t + 0.1  # the run really went past the faults
    assert s["false_alarms"] == 0 and s["unisolated"] == 0
    first, *later = s["faults"]
    assert first["detected"] and first["rotor_isolated"] == sc.faults[0].rotor
    assert 0.0 < first["delay_s"] <= DETECTION_DELAY_S + 1e-9
    assert abs(first["alpha_estimated"] - first["alpha_true"]) < 0.01
    # every detection names a rotor that is stuck at that time
    stuck = {f.rotor for f in sc.faults}
    assert {d["rotor"] for d in s["detections"]} <= stuck
    prev = first
    for f in later:
        # (36): ||E d|| = sqrt(2) |dOmega^2|; (42): gamma = sqrt(2) beta Omega_max^2
        change = abs(f["alpha_true"] ** 2 - prev["alpha_true"] ** 2)
        if f["rotor"] != prev["rotor"] or change > 1.5 * sc.fdi.beta:
            assert f["detected"] and f["rotor_isolated"] == f["rotor"]
            assert f["delay_s"] <= DETECTION_DELAY_S + 1e-9
            assert abs(f["alpha_estimated"] - f["alpha_true"]) < 0.01
        prev = f
    # after the first fault, the fault NMPC flies the stuck rotor
    after = res.log["t"] > sc.faults[0].t + DETECTION_DELAY_S + 0.01
    assert (res.log.loc[after, "mode_rotor"] > 0).all()
    assert math.isfinite(s["tracking"]["max_m"]) and s["tracking"]["max_m"] < 0.5
