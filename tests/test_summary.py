"""``summary.json`` from a made-up run: every figure against a value worked out here.

The log is a handful of hand-built rows, so each key has one expected value,
computed in the test from its definition (docs/outputs.md) and not by the code
under test: a wrong column, percentile, norm, mask or comparison changes a value.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.control.modes import DetectionEvent
from quadftc_pyomo.loop.outcome import Outcome
from quadftc_pyomo.outputs.summary import SCHEMA_VERSION, summarize, timing_stats
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.scenario import load_scenario

P = QuadParams()
SC = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "alpha_change.yaml")


def _percentile(values, q):
    """Linear-interpolation percentile written out (numpy's default definition)."""
    v = sorted(values)
    rank = q / 100.0 * (len(v) - 1)
    lo = math.floor(rank)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (rank - lo) * (v[hi] - v[lo])


# ---- timing_stats ---------------------------------------------------------------------


def test_timing_stats_of_a_skewed_sample():
    ms = [k * k / 100.0 for k in range(1, 101)]  # 0.01 .. 100, mean != median
    st = timing_stats(ms)
    assert st["n"] == 100 and isinstance(st["n"], int)
    assert st["mean_ms"] == pytest.approx(sum(ms) / 100.0, rel=1e-12)
    assert st["median_ms"] == pytest.approx((ms[49] + ms[50]) / 2.0, rel=1e-12)
    assert st["p95_ms"] == pytest.approx(_percentile(ms, 95), rel=1e-12)
    assert st["p99_ms"] == pytest.approx(_percentile(ms, 99), rel=1e-12)
    assert st["max_ms"] == 100.0
    # the four are distinct here, so a swapped key or percentile shows
    assert len({st["median_ms"], st["p95_ms"], st["p99_ms"], st["max_ms"]}) == 4


def test_timing_stats_of_integers_and_of_nothing():
    st = timing_stats(np.array([1, 2, 4]))
    assert st["mean_ms"] == pytest.approx(7 / 3) and st["median_ms"] == 2.0
    assert all(isinstance(st[k], float) for k in ("mean_ms", "p95_ms", "max_ms"))
    empty = timing_stats([])
    assert empty == {"n": 0, "mean_ms": None, "median_ms": None, "p95_ms": None,
                     "p99_ms": None, "max_ms": None}  # fmt: skip


# ---- a made-up run ------------------------------------------------------------------


def _log():
    """Six attitude steps; the fault NMPC runs the last three (mode_rotor 4)."""
    t = np.array([0.00, 0.01, 0.02, 0.03, 0.04, 0.05])
    pos_err = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0], [0.0, 0.0, -1.2],
                        [0.1, 0.0, 0.0], [0.0, -0.2, 0.0], [0.0, 0.0, 0.5]])  # fmt: skip
    ref = np.array([1.0, -2.0, 3.0])
    rows = {
        "t": t,
        "x": ref[0] + pos_err[:, 0], "y": ref[1] + pos_err[:, 1], "z": ref[2] + pos_err[:, 2],
        "x_r": np.full(6, ref[0]), "y_r": np.full(6, ref[1]), "z_r": np.full(6, ref[2]),
        "phi": np.array([0.01, 0.02, -0.03, 0.0, 0.05, 0.0]),
        "phi_r": np.zeros(6),
        "theta": np.array([0.0, 0.0, 0.0, 0.04, 0.0, -0.06]),
        "theta_r": np.array([0.0, 0.0, 0.0, 0.0, 0.0, -0.01]),
        "psi": np.array([0.1, -0.3, 0.2, 2.0, -3.0, 1.5]),
        "wz": np.array([0.5, -1.0, 0.2, 7.0, -9.0, 3.0]),
        "mode_rotor": np.array([0, 0, 0, 4, 4, 4]),
        "nmpc_ms": np.array([1.0, 2.0, 6.0, 3.0, 5.0, 10.0]),
        "nmpc_fallback": np.array([False, True, False, False, False, False]),
        "nmpc_iterations": np.array([3, 5, 10, 2, 2, 5]),
        "nmpc_update_ms": np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]),
        "nmpc_solve_ms": np.array([0.8, 1.6, 5.4, 2.4, 4.0, 9.0]),
        "nmpc_load_ms": np.array([0.1, 0.2, 0.3, 0.2, 0.5, 0.4]),
    }
    speeds = np.array([[5000, 6000, 7000, 8000]] * 6, dtype=float)
    speeds[2, 1] = 4100.0
    speeds[4, 3] = 8300.0
    refs = speeds.copy()
    refs[1, 0] = 1200.0
    refs[5, 2] = 8700.0
    for j in range(4):
        rows[f"Omega{j + 1}"] = speeds[:, j]
        rows[f"Omega{j + 1}_r"] = refs[:, j]
    return pd.DataFrame(rows), pos_err


def _fdi_log(first_fault):
    t = np.round(np.arange(0.001, 0.061, 0.001), 9)
    norm_d = np.full(t.size, 100.0)
    norm_d[t == 0.012] = 4.0e5  # the largest before the fault
    norm_d[t == first_fault] = 9.0e9  # at the onset: not before it
    norm_d[t == 0.05] = 8.0e9  # after the onset
    return pd.DataFrame({"t": t, "norm_d": norm_d})


def _event(t, rotor, alpha):
    return DetectionEvent(t_detect=t, t_applied=t + 0.004, rotor=rotor,
                          Omega_alpha_sq=(alpha * P.Omega_max) ** 2,
                          alpha_estimated=alpha, case="2a")  # fmt: skip


def _result(log=None, fdi_log=None, faults=None, events=None, sc=SC, params=P,
            outcome=Outcome.COMPLETED):
    if log is None:
        log = _log()[0]
    faults = [{"t": 0.03, "rotor": 4, "alpha_given": 0.66, "hold": False,
               "alpha_true": 0.66}] if faults is None else faults  # fmt: skip
    first = faults[0]["t"] if faults else 1.0
    return SimpleNamespace(
        scenario=sc, outcome=outcome, log=log,
        fdi_log=_fdi_log(first) if fdi_log is None else fdi_log,
        events=[_event(0.01, 2, 0.9), _event(0.03, 4, 0.661), _event(0.045, 4, 0.662)]
        if events is None else events,
        unisolated=7, fault_truth=faults, solver_info={"path": "made-up"}, wall_s=12,
        params=params, time_split={"plant": 1, "fdi": 0.25},
    )  # fmt: skip


def test_summary_keys_and_run_figures():
    s = summarize(_result())
    assert list(s)[0] == "schema_version" and s["schema_version"] == SCHEMA_VERSION
    assert s["scenario"] == SC.name and s["duration_s"] == SC.duration
    assert s["outcome"] == "completed" and s["outcome_message"] == Outcome.COMPLETED.message
    assert s["t_end_s"] == 0.05
    assert s["solver_path"] == SC.controller.solver
    assert s["omega_max_rpm"] == P.Omega_max
    assert s["unisolated"] == 7 and s["solver"] == {"path": "made-up"}
    assert s["wall_s"] == 12.0 and isinstance(s["wall_s"], float)
    assert s["time_split_s"] == {"plant": 1.0, "fdi": 0.25}
    assert all(isinstance(v, float) for v in s["time_split_s"].values())


def test_detections_and_false_alarms():
    s = summarize(_result())
    assert s["detections"][0] == {"t": 0.01, "t_applied": 0.014, "rotor": 2,
                                  "alpha_estimated": 0.9, "case": "2a"}  # fmt: skip
    assert [d["t"] for d in s["detections"]] == [0.01, 0.03, 0.045]
    # one detection before the fault at 0.03; the one exactly at 0.03 is not a false alarm
    assert s["false_alarms"] == 1
    (f,) = s["faults"]
    assert f["detected"] and f["rotor_isolated"] == 4 and f["delay_s"] == pytest.approx(0.0)
    assert f["alpha_estimated"] == 0.662  # the last estimate of the period
    # no fault at all: every detection is a false alarm
    assert summarize(_result(faults=[]))["false_alarms"] == 3


def test_fdi_block_peak_before_the_fault():
    s = summarize(_result())
    fdi = s["fdi"]
    assert fdi["beta"] == SC.fdi.beta and fdi["mode"] == SC.fdi.mode
    assert fdi["gamma_rpm2"] == pytest.approx(math.sqrt(2.0) * SC.fdi.beta * P.Omega_max**2)
    assert fdi["max_norm_d_before_fault"] == 4.0e5  # not the 9e9 at the onset
    assert fdi["beta_before_fault"] == pytest.approx(4.0e5 / (math.sqrt(2.0) * P.Omega_max**2))
    (f,) = s["faults"]  # the window (0.03, 0.05] holds the 8e9 at 0.05, not the onset
    assert f["max_norm_d_in_window"] == 8.0e9
    # an FDI log that starts at the fault: nothing before it
    late = _fdi_log(0.03)
    none = summarize(_result(fdi_log=late[late["t"] >= 0.03]))["fdi"]
    assert none["max_norm_d_before_fault"] is None and none["beta_before_fault"] is None


def test_fdi_block_follows_the_scenarios_beta_and_vehicle():
    sc = replace(SC, fdi=replace(SC.fdi, beta=0.037))
    params = replace(P, Omega_max=7000.0)
    fdi = summarize(_result(sc=sc, params=params))["fdi"]
    assert fdi["gamma_rpm2"] == pytest.approx(math.sqrt(2.0) * 0.037 * 7000.0**2)
    assert fdi["beta_before_fault"] == pytest.approx(4.0e5 / (math.sqrt(2.0) * 7000.0**2))


def test_tracking_attitude_and_yaw():
    log, pos_err = _log()
    s = summarize(_result(log=log))
    err = [math.sqrt(sum(c * c for c in row)) for row in pos_err]  # 0, 0.5, 1.2, 0.1, 0.2, 0.5
    assert s["tracking"]["rms_m"] == pytest.approx(math.sqrt(sum(e * e for e in err) / 6))
    assert s["tracking"]["max_m"] == pytest.approx(1.2)
    assert s["tracking"]["final_m"] == pytest.approx(0.5)
    d_phi = [0.01, 0.02, -0.03, 0.0, 0.05, 0.0]
    d_theta = [0.0, 0.0, 0.0, 0.04, 0.0, -0.05]
    ms = sum(e * e for e in d_phi + d_theta) / 12.0
    assert s["attitude"]["rms_roll_pitch_deg"] == pytest.approx(math.degrees(math.sqrt(ms)))
    yaw = s["yaw"]
    assert yaw["psi_final_deg"] == pytest.approx(math.degrees(1.5))
    assert yaw["max_abs_psi_healthy_deg"] == pytest.approx(math.degrees(0.3))
    assert yaw["max_abs_psi_fault_deg"] == pytest.approx(math.degrees(3.0))
    assert yaw["max_abs_rate_rad_s"] == 9.0


def test_yaw_without_fault_steps():
    log = _log()[0].assign(mode_rotor=0)
    yaw = summarize(_result(log=log))["yaw"]
    assert yaw["max_abs_psi_fault_deg"] is None
    assert yaw["max_abs_psi_healthy_deg"] == pytest.approx(math.degrees(3.0))


def test_rotor_speed_ranges_and_bounds():
    rs = summarize(_result())["rotor_speeds"]
    assert rs == {"min_rpm": 4100.0, "max_rpm": 8300.0, "ref_min_rpm": 1200.0,
                  "ref_max_rpm": 8700.0, "refs_within_bounds": True}  # fmt: skip
    log = _log()[0]
    at_bounds = log.assign(Omega1_r=0.0, Omega2_r=P.Omega_max)
    assert summarize(_result(log=at_bounds))["rotor_speeds"]["refs_within_bounds"]
    for col, value in (("Omega3_r", -1e-6), ("Omega4_r", P.Omega_max + 1e-6)):
        bad = log.copy()
        bad.loc[2, col] = value
        assert not summarize(_result(log=bad))["rotor_speeds"]["refs_within_bounds"], col
    # the bound is the vehicle's Omega_max
    small = replace(P, Omega_max=8500.0)
    assert not summarize(_result(params=small))["rotor_speeds"]["refs_within_bounds"]


def test_nmpc_blocks_split_by_mode():
    s = summarize(_result())
    healthy, fault = s["nmpc"]["healthy"], s["nmpc"]["fault"]
    assert healthy["n"] == 3 and fault["n"] == 3
    assert healthy["mean_ms"] == pytest.approx(3.0) and fault["mean_ms"] == pytest.approx(6.0)
    assert healthy["max_ms"] == 6.0 and fault["median_ms"] == 5.0
    assert healthy["solver_failures"] == 1 and fault["solver_failures"] == 0
    assert healthy["mean_iterations"] == pytest.approx(6.0) and fault["mean_iterations"] == 3.0
    assert healthy["update_mean_ms"] == pytest.approx(0.2)
    assert healthy["solve_mean_ms"] == pytest.approx(2.6)
    assert healthy["load_mean_ms"] == pytest.approx(0.2)
    assert fault["update_mean_ms"] == pytest.approx(0.5)
    assert fault["solve_mean_ms"] == pytest.approx(5.1333333333)
    assert fault["load_mean_ms"] == pytest.approx(0.3666666667)


def test_a_run_without_fault_steps_has_an_empty_fault_block():
    log = _log()[0].assign(mode_rotor=0)
    fault = summarize(_result(log=log))["nmpc"]["fault"]
    assert fault["n"] == 0 and fault["mean_ms"] is None and fault["solver_failures"] == 0
    assert fault["mean_iterations"] is None
    assert fault["update_mean_ms"] is None and fault["solve_mean_ms"] is None
    assert fault["load_mean_ms"] is None


def test_a_run_stopped_before_its_first_step():
    empty = _log()[0].iloc[:0]
    s = summarize(_result(log=empty, events=[], fdi_log=pd.DataFrame({"t": [], "norm_d": []}),
                          outcome=Outcome.INTERRUPTED))  # fmt: skip
    assert s["t_end_s"] == 0.0 and s["outcome"] == "interrupted"
    assert s["tracking"] == {"rms_m": None, "max_m": None, "final_m": None}
    assert s["attitude"] == {} and s["yaw"] == {} and s["rotor_speeds"] == {}
    assert s["fdi"]["max_norm_d_before_fault"] is None
    assert s["faults"][0]["detected"] is False
    assert s["nmpc"]["healthy"]["n"] == 0
