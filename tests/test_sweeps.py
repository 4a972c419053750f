"""Sweeps: claim tests per row, conditions, C9/C10 log checks, the ROC counting.

Hand-made rows, logs and residual series; no number here comes from a run,
except the committed-results tests at the end, which recompute the tables
from the committed campaign rows.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.control.allocation import healthy_speeds_sq, uncontrolled_yaw_torque
from quadftc_pyomo.errors import UserError
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.studies.campaign.cases import expand
from quadftc_pyomo.studies.campaign.spec import campaign_from_dict
from quadftc_pyomo.studies.sweeps import checks, roc
from quadftc_pyomo.studies.sweeps.choices import base_scenario, choices_campaign, row_claims
from quadftc_pyomo.studies.sweeps.holds import condition
from quadftc_pyomo.studies.sweeps.report import holds_when, share_text

P = QuadParams()
ROOT = Path(__file__).resolve().parent.parent
GOOD = {"false_alarms": 0, "delay_s": 0.001, "delay2_s": 0.001, "rotor_isolated": 4,
        "rotor_isolated2": 4, "alpha_true": 0.6597, "alpha_error": 0.0, "alpha_error2": 0.0,
        "outcome": "completed", "rms_m": 0.015}


def test_row_claims_hold_on_a_good_row_and_fail_one_by_one():
    assert all(row_claims(GOOD, 0.01, 0.05).values())
    for key, bad, cid in [("false_alarms", 1, "C1"), ("delay_s", 0.021, "C2"),
                          ("delay_s", None, "C2"), ("rotor_isolated", 3, "C3"),
                          ("alpha_true", 0.64, "C4"), ("alpha_error", 0.02, "C4"),
                          ("delay2_s", 0.03, "C5"), ("rotor_isolated2", 1, "C6"),
                          ("alpha_error2", float("nan"), "C7"), ("rms_m", 0.05, "C8"),
                          ("outcome", "diverged", "C8")]:
        got = row_claims({**GOOD, key: bad}, 0.01, 0.05)
        assert not got[cid], (key, bad)
        assert sum(not v for v in got.values()) == 1, (key, bad)


@pytest.mark.parametrize("holds, text", [
    ([True, True, True], "always"), ([False, False, False], "never"),
    ([False, True, True], "a >= 2"), ([True, True, False], "a <= 2"),
    ([True, False, True], "a in {1, 3}")])
def test_condition_names_the_tail_where_a_claim_holds(holds, text):
    assert condition([1, 2, 3], holds, "a") == text


def test_holds_when_says_always_only_when_nothing_failed():
    s = {"family": {"by_heading": {"C2": {"always": [0.0, 90.0]}}},
         "choices": {"when": {"C2": {"a_lat": "always", "beta": "always"}}}}
    assert holds_when(s, "C2").startswith("always")
    s["choices"]["when"]["C2"]["beta"] = "beta <= 0.005"
    assert "beta <= 0.005" in holds_when(s, "C2")
    assert share_text([13, 42]) == "13/42 (31 %)" and share_text(None) == "n/a"


# ------------------------------------------------------------------ C10 and C9 on logs
def _log(rows):
    return pd.DataFrame(rows)


def _healthy_row(T, tau):
    sq = healthy_speeds_sq(P, T, np.array(tau))
    ref = np.sqrt(np.clip(sq, 0.0, P.Omega_max_sq))
    return {"T_r": T, "tau_phi_r": tau[0], "tau_theta_r": tau[1], "tau_psi_r": tau[2],
            "mode_rotor": 0, "mode_alpha": np.nan,
            **{f"Omega{i + 1}_r": ref[i] for i in range(4)}}


def test_clip_report_counts_a_reference_the_clip_changed():
    hover = P.m * P.g
    inside = _healthy_row(hover, [0.0, 0.0, 0.0])
    top = _healthy_row(4 * P.K_T * P.Omega_max_sq, [0.0, 0.0, 0.0])  # all four at Omega_max
    beyond = _healthy_row(hover, [0.0, 0.0, 0.02])  # yaw torque beyond what the rotors give
    rep = checks.clip_report(_log([inside, top]), P)
    assert rep["clipped_steps"] == 0 and rep["at_bound_steps"] == 1 and rep["logged_match"]
    rep = checks.clip_report(_log([inside, beyond]), P)
    assert rep["clipped_steps"] == 1 and rep["max_excess"] > 0.1
    wrong = {**inside, "Omega1_r": inside["Omega1_r"] + 50.0}
    assert not checks.clip_report(_log([wrong]), P)["logged_match"]


def _fault_row(psi, tau_psi_offset=0.0):
    fa = FaultAllocation.for_rotor(P, 4)
    oa = (0.68 * P.Omega_max) ** 2
    T, tau2 = P.m * P.g, np.array([1e-4, -1e-4])
    pred = uncontrolled_yaw_torque(fa, T, tau2, oa)
    return {"T_r": T, "tau_phi_r": tau2[0], "tau_theta_r": tau2[1], "tau_psi_r": pred,
            "tau_psi": pred + tau_psi_offset, "mode_rotor": 4, "mode_alpha": 0.68,
            "stuck_rotor_true": 4, "stuck_alpha_true": 0.68, "psi": psi}


def test_yaw_report_compares_the_applied_yaw_torque_with_26():
    healthy = {"mode_rotor": 0, "psi": 0.001, "stuck_rotor_true": 0,
               "stuck_alpha_true": np.nan}
    rep = checks.yaw_report(_log([healthy, _fault_row(0.5), _fault_row(2.0)]), P)
    assert rep["checked_steps"] == 2 and rep["max_applied_vs_26"] < 1e-12
    assert rep["max_abs_psi_fault_deg"] == pytest.approx(np.degrees(2.0))
    off = 0.01 * P.b * P.Omega_max_sq
    rep = checks.yaw_report(_log([healthy, _fault_row(0.5, off)]), P)
    assert rep["max_applied_vs_26"] == pytest.approx(0.01)


# ------------------------------------------------------------------ ROC counting
def test_alarms_are_control_periods_with_an_isolated_sample_over_the_threshold():
    t = np.arange(1, 41) * 1e-3  # 40 samples at 1 kHz: periods (0, 10], (10, 20], ...
    norm = np.zeros(40)
    rotor = np.full(40, 4)
    norm[[2, 5, 14, 35]] = 2.0  # periods 1, 1, 2, 4
    assert roc.count_alarms(t, norm, rotor, 1.0) == 3
    rotor[35] = 0  # not isolated: no reconfiguration
    assert roc.count_alarms(t, norm, rotor, 1.0) == 2
    assert roc.count_alarms(t, norm, rotor, 2.0) == 0


def test_first_detection_is_after_the_fault_and_names_its_rotor():
    t = np.arange(1, 101) * 1e-3
    norm = np.zeros(100)
    rotor = np.zeros(100, dtype=int)
    norm[[10, 60]], rotor[[10, 60]] = 5.0, (2, 4)
    assert roc.first_detection(t, norm, rotor, 1.0, 0.05) == (pytest.approx(0.011), 4)
    assert roc.first_detection(t, norm, rotor, 9.0, 0.05) == (None, 0)


def test_the_moving_mean_filter_averages_the_last_samples():
    d = np.arange(30, dtype=float).reshape(10, 3)
    f = roc.filtered(d, 4)
    np.testing.assert_allclose(f[5], d[2:6].mean(axis=0))
    np.testing.assert_allclose(f[1], d[:2].mean(axis=0))  # a short start
    assert roc.filtered(d, 1) is d


def test_noise_levels_scale_every_channel_and_keep_the_seed():
    sc = roc.noisy(_base_scenario(), 0.5, 7)
    assert sc.noise.seed == 7
    for k, v in roc.TYPICAL.items():
        assert getattr(sc.noise, k) == pytest.approx(0.5 * v)
    assert sc.noise.attitude_bias_std == 0.0


def _base_scenario():
    from quadftc_pyomo.spec.scenario import scenario_from_dict

    return scenario_from_dict(base_scenario())


# ------------------------------------------------------------------ campaigns
def test_the_newest_row_of_a_case_is_read(tmp_path):
    from quadftc_pyomo.studies.sweeps.holds import read_rows

    rows = [{"hash": h, "index": 0, "case.trajectory": "a0_h0_climb", "delay_s": d}
            for h, d in (("old", 0.3), ("new", 0.2))]
    rows.append({"hash": "x", "index": 1, "case.trajectory": "a0.1_h90_climb", "delay_s": 0.1})
    (tmp_path / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    df = read_rows(tmp_path)
    assert list(df["hash"]) == ["new", "x"] and list(df["heading"]) == [0.0, 90.0]


def test_the_choices_campaign_has_the_documented_product():
    assert len(expand(choices_campaign(base_scenario()))) == 6 * 4 * 3 * 2


def test_a_sweep_axis_naming_an_unknown_key_is_refused_before_any_case_runs(tmp_path):
    from quadftc_pyomo.studies.campaign.engine import run_campaign

    camp = campaign_from_dict({"name": "bad", "base": base_scenario(),
                               "axes": {"fdi.betta": [0.01]}}, "sweeps: bad")
    with pytest.raises(UserError, match="fdi.betta"):
        run_campaign(camp, tmp_path / "out", workers=1)
    assert not (tmp_path / "out" / "rows.jsonl").exists()


def test_the_committed_holds_follow_from_the_committed_rows():
    from quadftc_pyomo.studies.claims.targets import ALPHA_TOL, RMS_TARGET_M
    from quadftc_pyomo.studies.sweeps.choices import case_counts
    from quadftc_pyomo.studies.sweeps.holds import read_rows, summarise

    folder = ROOT / "results" / "sweeps"
    if not (folder / "holds.json").exists():
        pytest.fail("results/sweeps/holds.json missing: run `make sweeps` and commit it")
    fam = read_rows(folder / "claims_family")
    ch = read_rows(folder / "claims_choices")
    cost = read_rows(folder / "claims_cost")
    s = summarise(fam, ch, ALPHA_TOL, RMS_TARGET_M, cost)
    s["missing"] = sum(case_counts().values()) - len(fam) - len(ch) - len(cost)
    assert s["missing"] == 0
    assert json.loads(json.dumps(s)) == json.loads((folder / "holds.json").read_text())
    assert s["missing"] == 0 and s["errors"] == 0


def test_the_committed_roc_tables_follow_from_the_committed_flights(tmp_path):
    import shutil

    src = ROOT / "results" / "fdi_roc.csv"
    if not src.exists():
        pytest.fail("results/fdi_roc.csv missing: run `make sweeps` and commit it")
    shutil.copy(src, tmp_path / "fdi_roc.csv")
    tab = roc.write_roc_tables(tmp_path)
    assert (tmp_path / "fdi_roc.md").read_text() == (ROOT / "results" / "fdi_roc.md").read_text()
    # the free flights resolve one alarm per minute: 3 min per cell
    free = tab[tab["minutes"].notna()]
    assert (free["minutes"] >= 2.99).all() and (free["per_min_ub95"].dropna() <= 1.01).all()


def test_the_cost_campaign_sweeps_both_readings_of_d4():
    from quadftc_pyomo.studies.campaign.cases import expand
    from quadftc_pyomo.studies.sweeps.choices import (
        A_LATS,
        COST_READINGS,
        base_scenario,
        cost_campaign,
    )

    cases = expand(cost_campaign(base_scenario()))
    assert len(cases) == len(A_LATS) * len(COST_READINGS) == 12
    readings = {c.scenario["controller"]["cost_reading"] for c in cases}
    assert readings == {"d4", "literal"}
    # the reading reaches both NMPC models of each case's resolved scenario
    from quadftc_pyomo.spec.scenario import scenario_from_dict

    for c in cases:
        ctrl = scenario_from_dict(c.scenario).controller
        assert ctrl.healthy.cost_reading == ctrl.fault.cost_reading == ctrl.cost_reading
