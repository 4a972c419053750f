"""The class "beyond the sensor's range", the log column that says
when the gyro clipped, and the settle rule that ends a fault case once its verdict settles."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.control.ftc import checked_measurement
from quadftc_pyomo.loop import settle as st
from quadftc_pyomo.loop.simulation import simulate
from quadftc_pyomo.physics.sensors import Measurement, longest_beyond_range
from quadftc_pyomo.spec.scenario import scenario_from_dict

DT = 0.01  # [s] the attitude period: one log row each


def _times(n: int, t0: float = 1.0) -> np.ndarray:
    return np.array([t0 + k * DT for k in range(n)])  # sums of steps, as the loop's times


# ------------------------------------------------------------------ beyond the sensor's range
def _beyond(clipped: list[bool]) -> bool:
    t = _times(len(clipped))
    return st.beyond_range(longest_beyond_range(t, np.array(clipped)))


def test_a_gyro_clipped_for_more_than_0_1_s_is_beyond_the_sensors_range():
    # 12 consecutive clipped rows span 0.11 s
    assert _beyond([False] * 5 + [True] * 12 + [False] * 5)


def test_a_gyro_clipped_for_0_1_s_exactly_is_not_beyond_the_range():
    # 11 consecutive clipped rows span 0.1 s (from the first to the last), however the
    # floating-point times round
    for t0 in (0.0, 0.3, 1.1, 2.5, 3.6, 7.77):
        t = _times(31, t0)
        c = np.zeros(31, bool)
        c[10:21] = True
        assert longest_beyond_range(t, c) == pytest.approx(0.1)
        assert not st.beyond_range(longest_beyond_range(t, c)), t0


def test_brief_excursions_beyond_the_range_do_not_add_up():
    # 0.05 s clipped, 0.01 s in range, many times over: 0.6 s clipped in total
    pattern = ([True] * 6 + [False]) * 20
    assert not _beyond(pattern)
    assert _beyond(pattern[:-1] + [True] * 8)  # one stretch longer than 0.1 s is enough


def test_verdict_classes_and_their_precedence():
    assert st.verdict(False, False, True) == st.KEPT
    assert st.verdict(False, False, None) == st.KEPT  # no settle rule: as before
    assert st.verdict(False, False, False) == st.UNSETTLED
    assert st.verdict(False, True, True) == st.BEYOND
    assert st.verdict(False, True, False) == st.BEYOND
    assert st.verdict(True, True, False) == st.LOST
    assert st.verdict(None, False, True) is None  # no run
    # only one class keeps control
    kept = [(lost, b, s) for lost in (0, 1) for b in (0, 1) for s in (True, False, None)
            if st.verdict(bool(lost), bool(b), s) == st.KEPT]
    assert kept == [(0, 0, True), (0, 0, None)]


def test_an_outside_measurement_keeps_gyro_clipped_through_the_check():
    class Outside:  # not the package's Measurement: converted by checked_measurement
        t = 0.0
        pos = vel = eta = omega = [0.0, 0.0, 0.0]
        gyro_clipped = True

    assert checked_measurement(Outside()).gyro_clipped is True
    m = Measurement(0.0, *(np.zeros(3) for _ in range(4)), gyro_clipped=True)
    assert checked_measurement(m).gyro_clipped is True
    plain = Measurement(0.0, [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], gyro_clipped=True)
    assert checked_measurement(plain).gyro_clipped is True  # lists: rebuilt, flag kept


def _run(extra: dict, duration: float = 0.6):
    d = {"name": "t", "duration": duration, "trajectory": {"kind": "paper"}, **extra}
    return simulate(scenario_from_dict(d))


def test_the_log_says_when_the_gyro_clipped():
    # a range far below the manoeuvre's rates: clipped in flight, not at rest
    res = _run({"noise": {"gyro_range": 0.05}})
    log = res.log
    assert "gyro_clipped" in log.columns and log["gyro_clipped"].dtype == bool
    assert not log["gyro_clipped"].iloc[0]  # at rest, at t = 0
    w = np.abs(log[["wx", "wy", "wz"]].to_numpy()).max(axis=1)
    # a row says whether a reading since the row before was clipped (the FDI reads between
    # rows): clipped where the true rate is well beyond the range at the row, never where
    # it is well inside at the row and at the row before
    assert log["gyro_clipped"][w > 0.06].all()
    inside = (w < 0.04) & (np.concatenate(([0.0], w[:-1])) < 0.04)
    assert inside.any() and not log["gyro_clipped"][inside].any()
    g = res.summary["gyro"]
    assert 0.0 < g["clipped_share"] < 1.0
    assert g["beyond_range"] == (g["longest_beyond_range_s"] > 0.1)
    # without a range there is no such column, and the paper's columns are unchanged
    plain = _run({}, duration=0.1)
    assert "gyro_clipped" not in plain.log.columns and "gyro" not in plain.summary


# ------------------------------------------------------------------ the settle rule
def _feed(t, e, r, t_fault=0.0, after=0.0, tol=0.02, over=1.0):
    return st.settle_time(t, e, r, t_fault, after, tol, over)


T = np.arange(0, 801) * DT  # 8 s


def test_a_signal_that_settles_settles_once_two_windows_agree():
    e = 0.2 + 0.5 * np.exp(-T / 0.3)  # [m] converges to 20 cm
    r = 80.0 * (1 - np.exp(-T / 0.4))  # [rad/s] spins up to 80 rad/s
    ts = _feed(T, e, r)
    assert ts is not None and 2.0 - 1e-9 <= ts < 4.0
    # at its settle time the rule holds, one check earlier it did not
    assert st.has_settled(T, e, r, ts, 0.02, 1.0)
    assert ts == pytest.approx(2.0) or not st.has_settled(T, e, r, ts - st.CHECK_EVERY_S, 0.02,
                                                          1.0)


def test_a_signal_that_keeps_growing_never_settles():
    e = np.full_like(T, 0.05)
    r = 30.0 * T  # the drag-free spin: no bound
    assert _feed(T, e, r) is None
    e2 = 0.05 * (1 + T)  # tracking error drifting away, yaw at rest
    assert _feed(T, e2, np.zeros_like(T)) is None


def test_near_zero_signals_settle_on_the_absolute_floors():
    rng = np.random.default_rng(0)
    e = 1e-4 * np.abs(rng.normal(size=T.size))  # 0.1 mm of noise: its mean jumps by 10 %
    r = 0.05 * np.sin(7 * T) + 0.01 * rng.normal(size=T.size)
    assert _feed(T, e, r) == pytest.approx(2.0)
    # the same signals judged relative to themselves alone would never settle
    assert st._changed(float(np.mean(e[:100])), float(np.mean(e[100:200])) * 1.1, 0.02, 0.0)


def test_a_fast_oscillation_counts_by_its_level():
    r = 100.0 + 20.0 * np.sin(2 * np.pi * T / 0.2)  # wobble at 5 Hz about a steady spin
    assert _feed(T, np.full_like(T, 0.3), r) == pytest.approx(2.0)


def test_the_shortest_window_and_the_fault_time_are_kept():
    e, r = np.full_like(T, 0.1), np.full_like(T, 5.0)  # settled from the start
    assert _feed(T, e, r, t_fault=1.0, after=1.5) == pytest.approx(3.0)  # 2 windows after it
    assert _feed(T, e, r, t_fault=1.0, after=4.0) == pytest.approx(5.0)
    # a step of the yaw rate at 1 s: just under tol it has settled at the first check, just
    # over it not yet (the windows' means mix the two levels until the step is 2 s back)
    e = np.full_like(T, 0.1)
    under = 1000.0 * np.where(T < 1.0 - 1e-9, 1.0, 1.0199)
    over = 1000.0 * np.where(T < 1.0 - 1e-9, 1.0, 1.0211)
    assert _feed(T, e, under, tol=0.02) == pytest.approx(2.0)
    assert 2.0 < _feed(T, e, over, tol=0.02) <= 3.0 + 1e-9
    assert 2.0 < _feed(T, e, under, tol=0.01) <= 3.0 + 1e-9  # halved: later, still settles


def test_the_change_is_relative_to_the_last_windows_mean():
    # a step of the yaw rate by 2.02 % at 1 s: at 2 s the means are 1020.2 and 1000 rad/s,
    # their change 20.2 is within 2 % of the last (20.404), not of the one before (20.0)
    e = np.full_like(T, 0.1)
    r = 1000.0 * np.where(T < 1.0 - 1e-9, 1.0, 1.0202)
    assert _feed(T, e, r, tol=0.02) == pytest.approx(2.0, abs=1e-6)
    assert not st._changed(1020.2, 1000.0, 0.02, 0.0) and st._changed(1000.0, 1020.2, 0.02, 0.0)


def test_the_checks_start_two_windows_after_the_fault_when_after_fault_s_is_shorter():
    # checks every 0.1 s from t_fault + max(after_fault_s, 2 over_s): a rule checked from
    # t_fault + after_fault_s on would first find two windows at 3.05 s, not at 3.0 s
    e, r = np.full_like(T, 0.1), np.full_like(T, 5.0)  # settled from the start
    assert _feed(T, e, r, t_fault=1.0, after=0.05) == pytest.approx(3.0, abs=1e-6)
    assert _feed(T, e, r, t_fault=1.0, after=0.0, over=0.5) == pytest.approx(2.0, abs=1e-6)


def test_the_settled_yaw_rate_is_the_mean_over_the_last_window_only():
    mon = st.SettleMonitor(0.02, 0.5, t_fault=1.0, after_fault_s=10.0)  # never checks here
    t = _times(201, t0=1.0)  # 1 s .. 3 s
    for ti in t:
        assert not mon.observe(float(ti), 0.1, 10.0 * (ti - 1.0))  # spin-up at 10 rad/s^2
    last = t > t[-1] - 0.5 + 1e-9  # (2.5 s, 3 s]: 50 samples, mean rate 17.55 rad/s
    assert last.sum() == 50
    assert mon.yaw_rate() == pytest.approx(np.mean(10.0 * (t[last] - 1.0)), rel=1e-12)
    assert mon.yaw_rate() == pytest.approx(17.55, abs=1e-9)
    assert st.SettleMonitor(0.02, 0.5, 1.0, 1.0).yaw_rate() is None  # nothing observed


def test_loss_of_control_settles_the_monitor_at_once():
    mon = st.SettleMonitor(0.02, 1.0, t_fault=1.0, after_fault_s=1.5)
    assert not mon.observe(0.5, 5.0, 0.0, lost=True)  # before the fault: ignored
    assert not mon.observe(1.0, 0.1, 0.0)
    assert mon.observe(1.01, 1.2, 0.0, lost=True) and mon.reason == "loss of control"
    assert mon.t_settled == pytest.approx(1.01)
    assert st.lost_at(1.01, 0.0, 0.0) and st.lost_at(0.0, 0.0, math.radians(61))
    assert st.lost_at(math.nan, 0.0, 0.0) and not st.lost_at(0.99, 0.0, 0.0)


def _drag_run(alpha: float, tol: float):
    from quadftc_pyomo.studies.spin import drag_vehicle

    d = {"name": "t", "duration": 2.3, "faults": [{"t": 0.3, "rotor": 1, "alpha": alpha}],
         "settle": {"tol": tol, "over_s": 0.5, "after_fault_s": 0.5}}
    return simulate(scenario_from_dict(d), params=drag_vehicle())


@pytest.fixture(scope="module")
def settled_run():
    # rotor 1 stuck near its hover speed on a vehicle with rotor drag: the spin stays bounded
    return _drag_run(0.67, 0.02)


def test_a_run_with_a_settle_rule_ends_once_settled(settled_run):
    from quadftc_pyomo.loop.simulation import _monitor

    s = settled_run.summary
    assert s["settle"]["settled"] is True and s["settle"]["reason"] == "settled"
    assert s["t_end_s"] == pytest.approx(s["settle"]["t_settled_s"])
    assert 1.3 - 1e-9 <= s["t_end_s"] < 2.29  # two windows after the fault, before the end
    assert s["outcome"] == "completed"
    # without the rule (or without a fault) there is no monitor: the run flies its duration
    assert _monitor(scenario_from_dict({"name": "t", "duration": 2.3, "faults": [
        {"t": 0.3, "rotor": 1, "alpha": 0.67}]})) is None
    assert _monitor(scenario_from_dict({"name": "t", "duration": 2.3,
                                        "settle": {"tol": 0.02}})) is None


def test_halving_the_settle_tolerance_keeps_the_verdict_on_a_run(settled_run):
    from quadftc_pyomo.studies.campaign.metrics import metrics

    a, b = metrics(settled_run), metrics(_drag_run(0.67, 0.01))
    assert a["verdict"] == b["verdict"] == st.KEPT
    assert a["settled"] and b["settled"]


def test_verdicts_of_old_rows_are_derived_from_their_columns():
    from quadftc_pyomo.studies.campaign.report import headline, verdicts

    rows = pd.DataFrame({"hash": list("abcd"), "t_fault": [1.1] * 4, "baseline": ["paper"] * 4,
                         "loss_of_control": [True, False, False, None],
                         "fault_class": ["recoverable"] * 4})
    assert verdicts(rows).tolist() == [st.LOST, st.KEPT, st.KEPT, None]
    rows["beyond_range"] = [False, True, False, None]
    rows["settled"] = [True, True, False, None]
    rows["case.plant"] = ["paper", "paper", "realistic", "realistic"]
    assert verdicts(rows).tolist() == [st.LOST, st.BEYOND, st.UNSETTLED, None]
    h = headline(rows).iloc[0]
    assert h["loss of control (paper)"] == 1 and h["beyond range (paper)"] == 1
    assert h["unsettled (realistic)"] == 1
    assert h["recoverable lost (realistic)"] == 1  # the row without a run is not counted
    assert h["recoverable lost (paper)"] == 2  # lost and beyond range: neither keeps control


def test_a_run_whose_control_is_lost_under_a_settle_rule_ends_diverged(tmp_path):
    # the template PD law has no fault mode: rotor 1 stuck at 0.3 loses it. The settle rule
    # stops the run at the loss; the run is diverged (exit 1), not a completed one (exit 0)
    from tests.conftest import run_cli

    sc = {"name": "lost", "duration": 1.5, "vehicle": {"physics": "realistic"},
          "controller": {"kind": "tests.support.controllers:AlwaysFallsBack"},
          "faults": [{"t": 1.0, "rotor": 1, "alpha": 0.3}],
          "settle": {"tol": 0.02, "over_s": 0.1}}
    res = simulate(scenario_from_dict(sc))
    assert res.settle["reason"] == st.LOST and res.settle["settled"]
    assert res.outcome.value == "diverged" and "control lost at t = " in res.detail
    assert res.log["t"].iloc[-1] < 1.5 - 0.1  # it ended at the loss, not at the end
    import yaml

    path = tmp_path / "lost.yaml"
    path.write_text(yaml.safe_dump(sc))
    assert run_cli("run", path, "--out", tmp_path / "out", "--no-figures").returncode == 1
