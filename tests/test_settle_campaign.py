"""Campaign mechanics of the settle rule and the plants: the ``settle`` key, the ``plant``
axis, the row columns of store version 3 (no simulation here)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from quadftc_pyomo.studies.campaign import store as store_mod
from quadftc_pyomo.studies.campaign.cases import expand
from quadftc_pyomo.studies.campaign.spec import CampaignError, campaign_from_dict
from tests.conftest import run_cli

BASE = {"name": "t", "duration": 1.0, "trajectory": {"kind": "paper"}}
AXES = {"rotor": [1], "alpha": [0.5], "fault_time": [1.1]}
SETTLE = {"tol": 0.02, "over_s": 1.0, "max_after_fault_s": 8.0}


def _campaign(axes=None, **top):
    return campaign_from_dict({"name": "t", "base": dict(BASE), "axes": axes or dict(AXES),
                               **top}, "c.yaml")  # fmt: skip


def test_a_settle_rule_runs_each_case_to_its_longest_window_with_the_rule_in_its_scenario():
    (case,) = expand(_campaign(duration_after_fault=1.5, settle=SETTLE))
    sc = case.scenario
    assert sc["duration"] == pytest.approx(1.1 + 8.0)
    assert sc["settle"] == {"tol": 0.02, "over_s": 1.0, "after_fault_s": 1.5}
    # without it the case is what it was: the fault plus duration_after_fault, no rule
    (old,) = expand(_campaign(duration_after_fault=1.5))
    assert old.scenario["duration"] == pytest.approx(2.6)
    assert old.scenario["settle"]["tol"] == "none"


def test_the_case_hash_changes_with_the_settle_settings_and_only_with_them():
    h = lambda **top: expand(_campaign(duration_after_fault=1.5, **top))[0].hash  # noqa: E731
    plain, ruled = h(), h(settle=SETTLE)
    assert plain != ruled
    assert h(settle={**SETTLE, "tol": 0.01}) not in (plain, ruled)  # halved: another case
    assert h(settle={**SETTLE, "over_s": 0.5}) != ruled
    assert h(settle=dict(SETTLE)) == ruled  # the same settings: the same case
    # a campaign without settle keeps the hashes its rows were stored under
    from quadftc_pyomo.studies.campaign.cases import case_hash

    base = expand(_campaign(duration_after_fault=1.5))[0].scenario
    assert case_hash({k: v for k, v in base.items() if k != "settle"}) == plain


@pytest.mark.parametrize("settle, key, words", [
    ({**SETTLE, "tol": 1.5}, "settle.tol", "must be < 1"),
    ({**SETTLE, "tol": 0}, "settle.tol", "must be > 0"),
    ({**SETTLE, "over_s": "long"}, "settle.over_s", "finite number"),
    ({**SETTLE, "max_after_fault_s": 1.0}, "settle.max_after_fault_s", ">= duration_after_fault"),
    ({"tol": 0.02, "over_s": 1.0}, "settle.max_after_fault_s", "missing required key"),
    ({**SETTLE, "floor": 1}, "settle.floor", "unknown key; allowed keys: tol, over_s"),
    ({**SETTLE, "over_s": 4.5}, "settle.over_s", "two windows (9 s) must fit"),
])
def test_a_bad_settle_key_is_one_line_naming_it(settle, key, words):
    with pytest.raises(CampaignError) as err:
        _campaign(duration_after_fault=1.5, settle=settle)
    assert f"c.yaml: {key}:" in str(err.value) and words in str(err.value)


def test_settle_needs_the_shortest_window():
    with pytest.raises(CampaignError, match=r"c.yaml: settle: needs duration_after_fault"):
        _campaign(settle=SETTLE)


def test_a_bad_settle_key_from_the_command_line_exits_2_without_a_traceback(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(json.dumps({"name": "t", "base": BASE, "axes": AXES, "duration_after_fault": 1,
                             "settle": {**SETTLE, "tol": 2}}))  # fmt: skip
    res = run_cli("campaign", f, "--out", tmp_path / "o", "--workers", "1")
    assert res.returncode == 2
    assert "settle.tol: must be < 1" in res.stderr and "Traceback" not in res.stderr


def test_the_plant_axis_sets_its_dotted_keys_and_labels_the_rows():
    c = _campaign({**AXES, "plant": {"paper": {}, "ranged": {"noise.gyro_range": 34.9}}},
                  duration_after_fault=1.5)
    a, b = expand(c)
    assert a.key["plant"] == "paper" and b.key["plant"] == "ranged"
    assert a.scenario["noise"]["gyro_range"] == "none"
    assert b.scenario["noise"]["gyro_range"] == 34.9
    with pytest.raises(CampaignError, match=r"c.yaml: axes.plant: .*noise.gyro_range"):
        expand(_campaign({**AXES, "plant": {"bad": {"noise.gyro_range": -1}}},
                         duration_after_fault=1.5))
    with pytest.raises(CampaignError, match=r"c.yaml: axes.plant"):
        _campaign({**AXES, "plant": ["paper", "realistic"]})


def _row(**extra) -> dict:
    return {"hash": "0123456789abcdef", "index": 0, "outcome": "completed", **extra}


def test_the_version_3_columns_are_typed_in_the_store():
    assert store_mod.STORE_VERSION == 3
    line = store_mod.encode_row(_row(settled=False, verdict="unsettled", beyond_range=True,
                                     beyond_range_s=0.31, t_settled_s=None,
                                     yaw_rate_settled_rad_s=-83.2))  # fmt: skip
    back = json.loads(line)
    assert store_mod.row_problem(back) is None and back["verdict"] == "unsettled"
    for bad in ({"settled": "no"}, {"verdict": 3}, {"beyond_range_s": True}):
        with pytest.raises(ValueError, match=f"column '{next(iter(bad))}'"):
            store_mod.encode_row(_row(**bad))


def test_a_row_written_before_version_3_still_loads():
    legacy = dict.fromkeys((*store_mod._LEGACY, *store_mod._LEGACY_RUN))
    old = _row(**legacy)
    assert store_mod.row_problem(old) is None  # no crc32, none of the new columns
    assert not set(store_mod.VERSION3_COLUMNS) & set(old)


def test_a_recheck_fails_on_a_changed_verdict_or_an_rms_beyond_1_percent():
    from quadftc_pyomo.studies.campaign.checks import Recheck

    same = Recheck("h", "half step", "d", "control kept", "control kept", 0.1, 0.1005)
    assert same.ok and same.rms_change == pytest.approx(0.005)
    assert not Recheck("h", "half step", "d", "control kept", "control kept", 0.1, 0.102).ok
    assert not Recheck("h", "half tol", "d", "control kept", "unsettled", 0.1, 0.1).ok
    assert Recheck("h", "half tol", "d", "unsettled", "unsettled", 0.1, 0.5).ok  # RMS: step only
    assert "BAD" in Recheck("h", "half tol", "d", "a", "b", None, None).line()
    # a half-step re-run without an RMS (a crash, a run with no step after the fault) has
    # nothing to compare: it is not a pass
    for rms, again in ((0.1, None), (None, 0.1), (0.0, 0.0)):
        r = Recheck("h", "half step", "d", "control kept", "control kept", rms, again)
        assert r.rms_change is None and not r.ok and r.line().startswith("BAD")


def test_the_worst_spin_rows_are_the_fastest_spinning_ones_that_ran():
    import pandas as pd

    from quadftc_pyomo.studies.campaign.checks import worst_spin

    rows = pd.DataFrame({"hash": ["a", "b", "c", "d", "e"],
                         "outcome": ["completed", "completed", "error", "diverged", "completed"],
                         "yaw_rate_settled_rad_s": [12.0, -80.0, 500.0, None, 3.0],
                         "max_yaw_rate_rad_s": [20.0, 90.0, 600.0, 150.0, 4.0]})  # fmt: skip
    # |settled| rate first, else the largest; the error row is left out
    assert worst_spin(rows, 2) == ["d", "b"]
    assert worst_spin(rows, 10) == ["d", "b", "a", "e"]
    assert worst_spin(rows, 0) == [] and worst_spin(rows.iloc[:0], 3) == []


def test_the_checks_command_refuses_a_campaign_without_a_settle_rule(tmp_path, capsys):
    from quadftc_pyomo.studies.campaign.checks import main

    f = tmp_path / "c.yaml"
    f.write_text(json.dumps({"name": "t", "base": BASE, "axes": AXES, "duration_after_fault": 1}))
    assert main([str(f), "--out", str(tmp_path / "o")]) == 2
    assert "settle: the campaign has no settle rule" in capsys.readouterr().err


def test_a_plant_axis_naming_the_realistic_preset_switches_its_terms_and_gyro_range_on():
    # the case's base is a resolved scenario (every preset key written, off): the axis's
    # vehicle.physics must still switch the preset's keys, and a key beside it wins
    spec = _campaign({**AXES, "plant": {
        "paper": {}, "realistic": {"vehicle.physics": "realistic"},
        "nodrag": {"vehicle.physics": "realistic", "vehicle.rotor_drag": False}}},
        duration_after_fault=0.5)
    by = {c.describe().rpartition("plant=")[2].rstrip(")"): c.scenario for c in expand(spec)}
    assert not by["paper"]["vehicle"]["rotor_drag"] and by["paper"]["noise"]["gyro_range"] == "none"
    real = by["realistic"]
    assert real["vehicle"]["rotor_drag"] and real["vehicle"]["induced_inflow"]
    assert real["vehicle"]["rotor_gyro"] and abs(real["noise"]["gyro_range"] - 34.9066) < 1e-3
    assert not by["nodrag"]["vehicle"]["rotor_drag"] and by["nodrag"]["vehicle"]["rotor_gyro"]


def test_the_edge_rows_are_where_the_verdict_or_class_changes_in_alpha_per_plant():
    from quadftc_pyomo.studies.campaign.checks import _per_plant, edges, worst_spin

    rows = []
    for plant, verdicts in (("paper", "LLLKKK"), ("realistic", "BBBBBB")):
        for i, v in enumerate(verdicts):
            rows.append({"hash": f"{plant}{i}", "case.plant": plant, "rotor": 1, "t_fault": 1.1,
                         "baseline": "paper", "alpha": 0.1 * i, "outcome": "ok", "verdict": v,
                         "fault_class": "recoverable" if i < 5 else "beyond range",
                         "max_yaw_rate_rad_s": float(i if plant == "paper" else 100 + i)})
    df = pd.DataFrame(rows)
    # paper: L|K between alpha 0.2 and 0.3; realistic: class edge between 0.4 and 0.5
    assert edges(df, 10) == ["paper2", "paper3", "paper4", "paper5", "realistic4", "realistic5"]
    assert edges(df[df["case.plant"] == "paper"].assign(fault_class="r"), 10) == \
        ["paper2", "paper3"]
    assert len(edges(df, 3)) == 3 and edges(df, 0) == []
    # per plant: the worst spin of each plant, not the two fastest of the realistic one
    assert _per_plant(df, worst_spin, 1) == ["paper5", "realistic5"]
