"""Each claim family of claims.md on small hand-made summaries: it can hold and it can fail.

The summaries below are made up for the test (shaped like summary.json, values
chosen near the paper's); no number here comes from a run.
"""

import copy
import re

import pytest

from quadftc_pyomo.paper import ALPHA, NMPC_FAULT_MEAN_MS, NMPC_HEALTHY_MEAN_MS
from quadftc_pyomo.studies.claims import checks as C
from quadftc_pyomo.studies.claims import render as R
from quadftc_pyomo.studies.claims import targets as T


def _event(t, alpha, hold, delay, rotor=4):
    return {"t": t, "rotor": rotor, "alpha_true": alpha, "hold": hold, "detected": True,
            "delay_s": delay, "rotor_isolated": rotor, "alpha_estimated": alpha,
            "alpha_error": 0.0, "beta_for_window": 0.0046}


def _nmpc(n, mean_ms, p99_ms):
    return {"n": n, "mean_ms": mean_ms, "p99_ms": p99_ms, "solver_failures": 0}


MAIN = {
    "outcome": "completed",
    "omega_max_rpm": 22000.0,
    "false_alarms": 0,
    "fdi": {"beta": 0.01, "gamma_rpm2": 6.8e6, "max_norm_d_before_fault": 268.0,
            "beta_before_fault": 3.9e-7},
    "faults": [_event(2.5, ALPHA[0], True, 0.01), _event(3.0, ALPHA[1], False, 0.001)],
    "tracking": {"rms_m": 0.015, "max_m": 0.035},
    "yaw": {"max_abs_psi_healthy_deg": 0.06, "max_abs_psi_fault_deg": 227.8,
            "max_abs_rate_rad_s": 8.7},
    "rotor_speeds": {"ref_min_rpm": 14000.0, "ref_max_rpm": 15500.0, "refs_within_bounds": True},
    "nmpc": {"healthy": _nmpc(250, 1.5, 5.0), "fault": _nmpc(150, 1.8, 4.0)},
}


def _main(**changes):
    """MAIN with nested changes: ``_main(tracking__rms_m=0.09)``."""
    s = copy.deepcopy(MAIN)
    for key, value in changes.items():
        *path, last = key.split("__")
        node = s
        for p in path:
            node = node[int(p)] if isinstance(node, list) else node[p]
        node[last] = value
    return s


def _holds(rows):
    return {r.id: r.holds for r in rows}


def test_nominal_claim_fails_on_a_false_alarm():
    assert _holds(C.nominal_claims(MAIN)) == {"C1": "yes"}
    assert _holds(C.nominal_claims(_main(false_alarms=1))) == {"C1": "no"}


@pytest.mark.parametrize("k, ids", [(0, ("C2", "C3", "C4")), (1, ("C5", "C6", "C7"))])
def test_fault_event_claims_hold_for_a_fast_correct_detection(k, ids):
    rows = C.fault_event_claims(MAIN, k, "event", ids)
    assert _holds(rows) == dict.fromkeys(ids, "yes")
    assert rows[2].paper == f"{ALPHA[k]:.2f}"
    # only the first event's detection row carries a note: the reading of beta
    assert [bool(r.note) for r in rows] == [k == 0, False, False]
    if k == 0:
        assert rows[0].note.startswith("Reading of beta") and "0.75 % of Omega_max" in rows[0].note


@pytest.mark.parametrize("k, ids", [(0, ("C2", "C3", "C4")), (1, ("C5", "C6", "C7"))])
def test_fault_event_claims_fail_one_by_one(k, ids):
    detect, isolate, alpha = ids
    late = C.fault_event_claims(_main(**{f"faults__{k}__delay_s": 0.25}), k, "e", ids)
    assert _holds(late) == {detect: "no", isolate: "yes", alpha: "yes"}
    wrong = C.fault_event_claims(_main(**{f"faults__{k}__rotor_isolated": 2}), k, "e", ids)
    assert _holds(wrong)[isolate] == "no"
    off = C.fault_event_claims(_main(**{f"faults__{k}__alpha_estimated": ALPHA[k] + 0.02}),
                               k, "e", ids)
    assert _holds(off)[alpha] == "no"
    # an estimate equal to a truth that is not the paper's alpha does not confirm the paper
    other = _main(**{f"faults__{k}__alpha_true": 0.6, f"faults__{k}__alpha_estimated": 0.6})
    assert _holds(C.fault_event_claims(other, k, "e", ids))[alpha] == "no"
    missing = _main(faults=[])
    assert set(_holds(C.fault_event_claims(missing, k, "e", ids)).values()) == {"no"}


def test_late_detection_of_a_held_rotor_is_explained_by_the_threshold():
    rows = C.fault_event_claims(_main(faults__0__delay_s=0.251), 0, "e", ("C2", "C3", "C4"))
    note = rows[0].note
    step, stuck = (float(x) for x in re.search(r"(\d+) rpm above the stuck (\d+) rpm",
                                                note).groups())
    # detection needs a squared-speed mismatch of beta Omega_max^2 (to the printed rpm)
    omega_max, beta = MAIN["omega_max_rpm"], MAIN["fdi"]["beta"]
    assert (stuck + step) ** 2 - stuck**2 == pytest.approx(beta * omega_max**2, rel=1e-2)
    assert "after 0.251 s" in note and "beta < 0.0046" in note
    # a late detection of the change of stuck value (hold false) has no such note
    rows = C.fault_event_claims(_main(faults__1__delay_s=0.25), 1, "e", ("C5", "C6", "C7"))
    assert rows[0].holds == "no" and rows[0].note == ""


def test_tracking_claim_needs_completion_and_a_small_rms():
    assert C.tracking_claim(MAIN)[0].holds == "yes"
    assert C.tracking_claim(_main(tracking__rms_m=T.RMS_TARGET_M))[0].holds == "no"
    assert C.tracking_claim(_main(outcome="diverged"))[0].holds == "no"


YAW = {"fault_steps": 124, "checked_steps": 123, "max_applied_vs_26": 3e-9,
       "max_logged_vs_26": 3e-9, "max_abs_psi_healthy_deg": 0.06, "max_abs_psi_fault_deg": 227.8}
CLIP = {"clipped_steps": 0, "at_bound_steps": 0, "steps": 400, "max_excess": 0.0,
        "pre_min_sq": 0.4, "pre_max_sq": 0.5, "logged_match": True}


def test_yaw_claim_needs_26_applied_and_the_yaw_left_to_drift():
    assert C.yaw_claim(MAIN, YAW)[0].holds == "yes"
    assert C.yaw_claim(MAIN)[0].holds == "no"  # no log check: cannot hold
    assert C.yaw_claim(_main(nmpc__fault__n=0), YAW)[0].holds == "no"
    assert C.yaw_claim(MAIN, {**YAW, "max_applied_vs_26": 0.01})[0].holds == "no"
    assert C.yaw_claim(MAIN, {**YAW, "max_logged_vs_26": 0.01})[0].holds == "no"
    assert C.yaw_claim(MAIN, {**YAW, "checked_steps": 0, "max_applied_vs_26": None,
                              "max_logged_vs_26": None})[0].holds == "no"
    assert C.yaw_claim(MAIN, {**YAW, "max_abs_psi_fault_deg": T.YAW_DRIFT_DEG})[0].holds == "no"


def test_rotor_bounds_claim_needs_no_clip_and_some_active_constraint():
    active = {**CLIP, "at_bound_steps": 19}
    clips = {"alpha_change": CLIP, "rotor_switch": active}
    row = C.rotor_bounds_claim(MAIN, clips)[0]
    assert row.holds == "yes" and "rotor_switch (19 steps)" in row.reproduced
    assert C.rotor_bounds_claim(MAIN)[0].holds == "no"  # no log check: cannot hold
    assert C.rotor_bounds_claim(MAIN, {"alpha_change": CLIP})[0].holds == "no"  # never active
    assert C.rotor_bounds_claim(MAIN, {**clips, "x": {**CLIP, "clipped_steps": 1}})[0].holds == "no"
    assert C.rotor_bounds_claim(MAIN, {**clips, "x": {**CLIP, "logged_match": False}}
                                )[0].holds == "no"
    row = C.rotor_bounds_claim(_main(rotor_speeds__refs_within_bounds=False,
                                     nmpc__healthy__solver_failures=2,
                                     nmpc__fault__solver_failures=1), clips)[0]
    assert row.holds == "no" and "3 fallback(s)" in row.reproduced


def test_swept_rows_get_their_condition_and_share():
    holds = {"family": {"shares": {c: [13, 42] for c in T.SWEPT},
                        "by_heading": {c: {"never": [0.0]} for c in T.SWEPT}},
             "choices": {"when": {c: {"beta": "beta <= 0.005"} for c in T.SWEPT}}}
    rows = C.paper_claims(MAIN, None, {}, holds=holds)
    swept = [r for r in rows if r.id in T.SWEPT]
    assert len(swept) == len(T.SWEPT)
    assert all(r.share == "13/42 (31 %)" and "beta <= 0.005" in r.holds_when for r in swept)
    assert all(not r.holds_when for r in rows if r.id not in T.SWEPT)
    bare = C.paper_claims(MAIN, None, {})
    assert all(r.holds_when.startswith("not swept") for r in bare if r.id in T.SWEPT)


def test_every_row_says_how_it_would_fail():
    rows = C.paper_claims(MAIN, MAIN, {"nominal": MAIN}, {"alpha_change": MAIN},
                          {1000.0: 0.0, 100.0: 0.0})
    text = R.claims_markdown(rows)
    for r in rows:
        assert f"- **{r.id}** fails on " in text
        assert "fails on ?" not in text


def test_mean_time_claims_compare_with_the_paper_per_mode():
    t1, t2 = C.mean_time_claims(MAIN, _main(nmpc__healthy__mean_ms=27.0))
    assert (t1.id, t2.id) == ("T1", "T2") and {t1.holds, t2.holds} == {"n/a"}
    assert f"{NMPC_HEALTHY_MEAN_MS / 27.0:.1f}x" in t1.reproduced
    assert f"persistent mean 1.80 ms ({NMPC_FAULT_MEAN_MS / 1.8:.1f}x" in t2.reproduced
    assert "fault" in t2.claim and "rebuild" in t1.reproduced


def test_real_time_claim_needs_every_path_above_the_period():
    slow = _main(nmpc__fault__p99_ms=60.0, nmpc__healthy__p99_ms=50.0)
    assert C.real_time_claim(slow, slow)[0].holds == "yes"
    assert C.real_time_claim(MAIN, slow)[0].holds == "no"
    assert C.real_time_claim(MAIN, None)[0].reproduced == "persistent: p99 5.00 ms"


def test_fault_slower_claim_and_its_note():
    row = C.fault_slower_claim(MAIN)[0]
    assert row.holds == "yes" and row.note == "" and row.reproduced == "1.20x (persistent)"
    row = C.fault_slower_claim(_main(nmpc__fault__mean_ms=1.2))[0]
    assert row.holds == "no" and row.note
    assert C.fault_slower_claim(_main(nmpc__fault__n=0)) == []


def test_scenario_claims_fail_on_any_missed_fault_false_alarm_or_rms():
    good = _main()
    assert _holds(C.scenario_claims({"b": good, "a": good})) == {"S1": "yes", "S2": "yes"}
    assert [r.source for r in C.scenario_claims({"b": good, "a": good})] == ["a", "b"]
    for bad in (_main(faults__1__alpha_error=0.02), _main(faults__0__rotor_isolated=1),
                _main(faults__0__detected=False), _main(false_alarms=1),
                _main(tracking__rms_m=0.09), _main(outcome="diverged")):
        assert _holds(C.scenario_claims({"x": bad})) == {"S1": "no"}
    healthy = C.scenario_claims({"nominal": _main(faults=[])})[0]
    assert healthy.holds == "yes" and healthy.reproduced.startswith("no fault")


def test_improvement_claims_report_both_rms_and_skip_unknown_bases():
    better = _main(tracking__rms_m=0.0394, tracking__max_m=0.1327)
    rows = C.improvement_claims(MAIN, {"low": _main(tracking__rms_m=0.09)},
                                {"alpha_change": MAIN, "low": better, "gone": better})
    assert [(r.id, r.source, r.holds) for r in rows] == [
        ("I1", "alpha_change_d14", "n/a"), ("I3", "low_d14", "n/a")]
    assert rows[1].reproduced.startswith("RMS 9.00 -> 3.94 cm, max 3.50 -> 13.27 cm")


def test_noise_claim_compares_the_fastest_fdi_with_the_control_rate():
    assert C.noise_claim({1000.0: 5e-3, 100.0: 1e-4})[0].holds == "yes"
    row = C.noise_claim({1000.0: 1e-4, 100.0: 5e-3})[0]
    assert row.holds == "no" and "0.0001 rad/s with 1 ms, 0.005 rad/s with 10 ms" in row.reproduced
    assert C.noise_claim({1000.0: None, 100.0: 0.0})[0].holds == "no"
    assert C.noise_claim({}) == []


def test_paper_claims_lists_the_families_in_order():
    rows = C.paper_claims(MAIN, MAIN, {"nominal": MAIN}, {"alpha_change": MAIN},
                          {1000.0: 0.0, 100.0: 0.0})
    assert [r.id for r in rows] == ["C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9",
                                    "C10", "T1", "T2", "T3", "T4", "S1", "I1", "N1"]
    text = R.claims_markdown(rows, "header line")
    assert "header line" in text and text.count("\n| ") == len(rows) + 2
    assert "| holds when | share of the family |" in text
    assert R.claims_csv(rows).count("\n") == len(rows) + 1
