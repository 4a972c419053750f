"""The analysis's fault classes with the gyro's range, and the report's per-variant table.

``beyond range`` (studies/campaign/analysis.py) is a class of its own between recoverable
and unrecoverable: the stuck value is inside the flyable band, but the equilibrium yaw
rate of the torque balance (S1) lies beyond the gyro's range. The checks here fail if the
class ignored the range, the drag, or the balance's sign.
"""

from __future__ import annotations

import math

import pandas as pd
import pytest

from quadftc_pyomo.loop.settle import BEYOND, KEPT, LOST, UNSETTLED
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.presets import GYRO_RANGE
from quadftc_pyomo.studies.campaign import analysis as an
from quadftc_pyomo.studies.campaign.report import label_plants, per_case, per_value, plants
from quadftc_pyomo.studies.spin import drag_vehicle, equilibrium


def test_the_range_check_follows_the_equilibrium_yaw_rate():
    drag = drag_vehicle(gyro=True)
    # rotor 1 at 0: r* ~ 365 rad/s, ten times the BMI088's 34.9 rad/s
    assert an.spin_beyond_range(drag, 1, 0.0, GYRO_RANGE)
    # r* changes sign between alpha 0.65 and 0.7 (docs/rotor_drag.md): inside the range there
    assert abs(equilibrium(drag, 1, 0.68).r_star) < GYRO_RANGE
    assert not an.spin_beyond_range(drag, 1, 0.68, GYRO_RANGE)
    # a range wider than r* admits it; an exact gyro has no range to leave
    assert not an.spin_beyond_range(drag, 1, 0.0, 1.0e4)
    assert not an.spin_beyond_range(drag, 1, 0.0, "none")
    assert not an.spin_beyond_range(drag, 1, 0.0, math.inf)
    # no drag: nothing bounds the spin, so any finite range is left behind
    assert an.spin_beyond_range(QuadParams(), 1, 0.68, GYRO_RANGE)


@pytest.fixture(scope="module")
def realistic_cases():
    from quadftc_pyomo.studies.campaign.cases import expand
    from quadftc_pyomo.studies.campaign.spec import load_campaign
    from tests.conftest import ROOT

    cases = expand(load_campaign(ROOT / "campaigns/drag_sensitivity.yaml"))
    return [c for c in cases if c.key["variant"] == "base" and c.key["rotor"] == 1
            and c.key["fault_time"] == 3.6 and c.key["alpha"] in (0.0, 0.7)]


def _rows(cases) -> pd.DataFrame:
    return pd.DataFrame([{"hash": c.hash, "rotor": c.key["rotor"], "alpha_true": c.key["alpha"],
                          "t_fault": c.key["fault_time"]} for c in cases])


def test_classify_puts_a_fast_spin_beyond_range_only_where_the_gyro_has_one(realistic_cases):
    scen = {c.hash: c.scenario for c in realistic_cases}
    got = an.classify(_rows(realistic_cases), scen).set_index("hash")["fault_class"]
    by_alpha = {c.key["alpha"]: got[c.hash] for c in realistic_cases}
    assert by_alpha == {0.0: "beyond range", 0.7: "recoverable"}
    exact = {h: {**s, "noise": {**s["noise"], "gyro_range": "none"}} for h, s in scen.items()}
    got = an.classify(_rows(realistic_cases), exact)["fault_class"]
    assert set(got) == {"recoverable"}  # the same band; no range to leave


def _row(**kw) -> dict:
    base = {"hash": "h", "baseline": "paper", "rotor": 1, "alpha": 0.3, "alpha_true": 0.3,
            "t_fault": 1.1, "fault_class": "recoverable", "outcome": "ok", "detected": True,
            "rotor_isolated": 1, "loss_of_control": False, "verdict": KEPT, "t_end_s": 4.0,
            "max_yaw_rate_rad_s": 50.0, "yaw_rate_settled_rad_s": 48.0, "delay_s": 0.01,
            "alpha_error": 0.001, "solver_failures": 0, "t_loss_s": None, "max_m": 0.1,
            "max_tilt_deg": 10.0, "alpha_lo": 0.0, "alpha_hi": 0.9}
    return {**base, **kw}


def test_disagreements_count_verdicts_not_only_loss_of_control():
    rows = pd.DataFrame([
        _row(hash="kept"),                                            # agrees
        _row(hash="clipped", verdict=BEYOND),                         # recoverable, not kept
        _row(hash="spun_but_kept", fault_class="beyond range"),       # analysis says beyond
        _row(hash="beyond_and_beyond", fault_class="beyond range", verdict=BEYOND),  # agrees
        _row(hash="lost", verdict=LOST, loss_of_control=True, t_loss_s=2.0),
        _row(hash="unrec_kept", fault_class="unrecoverable"),          # analysis says lost
        _row(hash="unrec_beyond", fault_class="unrecoverable", verdict=BEYOND),  # not kept
        _row(hash="unrec_unsettled", fault_class="unrecoverable", verdict=UNSETTLED),
    ])
    dis = an.disagreements(rows, beta=0.01).set_index("hash")
    assert set(dis.index) == {"clipped", "spun_but_kept", "lost", "unrec_kept"}
    assert dis.loc["unrec_kept", "cause"].startswith("saturated but within the bounds")
    assert dis.loc["clipped", "cause"].startswith("beyond the sensor's range")
    assert dis.loc["spun_but_kept", "cause"].startswith("kept control although")


def test_per_value_counts_verdicts_and_changes_against_the_first_value():
    rows = []
    for i, (variant, verdicts) in enumerate((("base", (KEPT, LOST, BEYOND)),
                                             ("k_d_x2", (KEPT, KEPT, BEYOND)),
                                             ("k_d_x0.5", (LOST, LOST, LOST)))):
        for alpha, v in zip((0.0, 0.5, 1.0), verdicts, strict=True):
            rows.append({"index": 3 * i + int(2 * alpha), "case.variant": variant,
                         "rotor": 1, "alpha": alpha, "t_fault": 1.1, "baseline": "paper",
                         "verdict": v})
    table = per_value(pd.DataFrame(rows), "variant").set_index("variant")
    assert list(table.index) == ["base", "k_d_x2", "k_d_x0.5"]
    assert table["verdict differs from base"].tolist() == [0, 1, 2]
    assert table.loc["k_d_x0.5", LOST] == 3 and table.loc["base", KEPT] == 1
    assert per_value(pd.DataFrame(rows).drop(columns="case.variant"), "variant") is None
    crashed = pd.DataFrame(rows).assign(verdict=lambda d: d["verdict"].where(d["alpha"] != 1.0))
    table = per_value(crashed, "variant").set_index("variant")  # a crash in every variant
    assert table["verdict differs from base"].tolist() == [0, 1, 1]


def test_per_value_and_per_case_match_on_dotted_key_axes_too():
    rows = [{"index": i, "case.variant": var, "case.controller.position.inversion": inv,
             "rotor": 1, "alpha": 0.5, "t_fault": 1.1, "baseline": "paper", "verdict": v}
            for i, (var, inv, v) in enumerate((("base", "position", KEPT),
                                               ("base", "attitude", LOST),
                                               ("x2", "position", KEPT),
                                               ("x2", "attitude", LOST)))]
    table = per_value(pd.DataFrame(rows), "variant").set_index("variant")
    assert table["matched"].tolist() == [2, 2]
    assert table["verdict differs from base"].tolist() == [0, 0]
    cases = per_case(pd.DataFrame(rows), "variant").set_index(
        "case.controller.position.inversion")
    assert cases.loc["attitude", "x2"] == "L" and cases.loc["position", "x2"] == "K"


def test_row_verdict_reads_numpy_bools_of_an_old_store():
    old = pd.DataFrame({"loss_of_control": [False], "beyond_range": [True], "settled": [True]})
    assert an.row_verdict(old.iloc[0]) == BEYOND  # all-bool frame: numpy.bool_ values
    assert an.row_verdict(old.assign(beyond_range=False, settled=False).iloc[0]) == UNSETTLED



def test_the_feasibility_demand_with_drag_is_a_fixed_point_of_its_speeds():
    """The terms are evaluated at the squared speeds the demand itself asks for (21)."""
    import numpy as np

    from quadftc_pyomo.control.trajectory import make_trajectory
    from quadftc_pyomo.physics.dynamics import NUMPY, Context, added_wrench
    from quadftc_pyomo.spec.scenario import scenario_from_dict
    from quadftc_pyomo.studies import feasibility as F

    traj = make_trajectory(scenario_from_dict({"name": "d", "duration": 5.0,
                                               "trajectory": {"kind": "paper"}}).trajectory, 5.0)
    drag = drag_vehicle(gyro=True)
    t = np.linspace(0.8, 2.0, 7)  # the manoeuvre: the reference moves
    dem = F.demand(drag, traj, t)
    rigid = F.demand(QuadParams(), traj, t)
    assert np.abs(dem.u[:, 0] - rigid.u[:, 0]).max() > 1e-5  # [N]: the drag changes T
    sq = np.clip(dem.u @ drag.M_inv.T, 0.0, drag.Omega_max_sq)
    refs = [traj(float(tk)) for tk in t]
    w = F._body_rates(dem.eta, *[(F.demand(drag, traj, t + s).eta - F.demand(drag, traj, t - s).eta)
                                 / (2 * s) for s in (F.DIFF_STEP,)], np.zeros_like(dem.eta))[0]
    ctx = Context(eta=tuple(dem.eta.T), omega=tuple(w.T),
                  vel=tuple(np.array([r.vel for r in refs]).T), sq_speeds=tuple(sq.T))
    force, _ = added_wrench(NUMPY, drag, ctx, drag.terms)
    need = np.array([[r.acc[0], r.acc[1], r.acc[2] + drag.g] for r in refs]) * drag.m
    T = np.linalg.norm(need - np.column_stack(force), axis=1)
    np.testing.assert_allclose(dem.u[:, 0], T, rtol=1e-8)  # converged to its own speeds


def test_the_headline_warns_of_rows_run_over_a_fixed_window():
    from quadftc_pyomo.studies.campaign.report import _headline_lines

    base = {"rotor": 1, "alpha": 0.3, "alpha_true": 0.3, "t_fault": 1.1, "baseline": "paper",
            "loss_of_control": False, "beyond_range": False, "hash": "a"}
    fixed = pd.DataFrame([{**base, "settled": None}, {**base, "hash": "b", "settled": True}])
    text = "\n".join(_headline_lines(fixed))
    assert "1 of 2 rows ran over a fixed window" in text
    ruled = fixed.assign(settled=[True, False])
    assert "fixed window" not in "\n".join(_headline_lines(ruled))
    crashed = fixed.assign(loss_of_control=[None, False])  # a crash has no window at all
    assert "fixed window" not in "\n".join(_headline_lines(crashed))


def test_rows_without_a_plant_axis_take_their_cases_physics_preset():
    rows = pd.DataFrame({"hash": ["a", "b", "c", "d"],
                         "case.plant": [None, None, "mine", None]})
    scen = {"a": {"vehicle": {"physics": "realistic"}}, "b": {"vehicle": {}},
            "c": {"vehicle": {"physics": "realistic"}}}
    got = plants(label_plants(rows, scen)).tolist()
    assert got == ["realistic", "paper", "mine", "paper"]  # an axis label wins; d: no case
    bare = label_plants(rows.drop(columns="case.plant"), scen)
    assert plants(bare).tolist() == ["realistic", "paper", "realistic", "paper"]


def test_per_case_lists_each_cases_verdict_per_variant():
    rows = pd.DataFrame({"index": range(6), "rotor": 1, "alpha": [0.1, 0.7] * 3,
                         "t_fault": 3.6, "baseline": "paper",
                         "case.variant": ["base", "base", "x2", "x2", "x05", "x05"],
                         "verdict": [LOST, KEPT, LOST, LOST, BEYOND, KEPT],
                         "fault_class": ["beyond range", "recoverable"] * 3})
    rows.loc[5, "fault_class"] = "beyond range"  # x05 moved the class of alpha 0.7
    t = per_case(rows, "variant")
    assert list(t.columns) == ["alpha", "base", "x2", "x05"]
    assert t.set_index("alpha").loc[0.7].tolist() == ["K (r)", "L (r)", "K (b)"]
    assert t.set_index("alpha").loc[0.1, "x05"] == "B (b)"
    assert per_case(rows.drop(columns="case.variant"), "variant") is None
    many = pd.concat([rows.assign(alpha=rows["alpha"] + k) for k in range(40)])
    assert per_case(many.assign(index=range(len(many))), "variant") is None  # 80 cases


def test_per_case_of_a_long_axis_is_one_line_per_value():
    names = [f"traj{i}" for i in range(20)]
    rows = pd.DataFrame([{"index": 2 * i + k, "rotor": 4, "alpha": "hold", "t_fault": 2.5,
                          "baseline": b, "case.trajectory": n, "verdict": KEPT if k else LOST}
                         for i, n in enumerate(names) for k, b in enumerate(("paper", "new"))])
    t = per_case(rows, "trajectory")
    assert list(t.columns)[0] == "trajectory" and set(t.columns[1:]) == {"paper", "new"}
    assert t["trajectory"].tolist() == names and set(t["new"]) == {"K"}


def test_a_family_with_hold_events_has_no_rotor_alpha_grid(tmp_path):
    from quadftc_pyomo.studies.campaign.report import HEATMAPS, grid_rows, heatmap

    rows = pd.DataFrame([{"rotor": 4, "alpha": a, "t_fault": 2.5, "baseline": "paper",
                          "loss_of_control": False, "rms_after_fault_m": 0.01}
                         for a in ("hold", 0.5, None)])
    spec = next(s for s in HEATMAPS if s[0] == "rms_after_fault_m")
    with pytest.raises(ValueError):  # what write_report no longer hands it
        heatmap(rows, *spec, tmp_path / "h.png")
    assert grid_rows(rows)["alpha"].tolist() == [0.5]
    assert heatmap(grid_rows(rows), *spec, tmp_path / "h.png").exists()
    assert grid_rows(rows.iloc[[0]]).empty  # only "hold": no heatmap at all
