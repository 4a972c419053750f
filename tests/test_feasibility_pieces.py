"""The feasibility check samples every piece of a reference on its own time scale: a move
far shorter than the 10 ms grid is seen, in a scenario, a waypoint leg and a campaign axis."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadftc_pyomo.control.trajectory import make_trajectory
from quadftc_pyomo.errors import ScenarioError
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.scenario import scenario_from_dict
from quadftc_pyomo.spec.trajectories import TrajectorySettings
from quadftc_pyomo.studies import feasibility as F
from quadftc_pyomo.studies.campaign.cases import expand
from quadftc_pyomo.studies.campaign.spec import CampaignError, campaign_from_dict, load_campaign

ROOT = Path(__file__).resolve().parent.parent


def _steps(*moves, start=(0.0, 0.0, 1.0)):
    return {"kind": "steps", "params": {"start": list(start), "moves": [
        {"axis": a, "t0": t0, "T": T, "D": D} for a, t0, T, D in moves]}}


@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("t0", [0.5, 0.503, 0.5071])  # on, between and off the 10 ms grid
def test_a_half_metre_step_in_8_ms_is_refused(axis, t0):
    with pytest.raises(ScenarioError, match="trajectory: not flyable"):
        scenario_from_dict({"name": "s", "duration": 2.0,
                            "trajectory": _steps((axis, t0, 0.008, 0.5))})


def test_a_waypoint_leg_of_8_ms_is_refused():
    with pytest.raises(ScenarioError, match="trajectory: not flyable"):
        scenario_from_dict({"name": "s", "duration": 2.0, "trajectory": {
            "kind": "waypoints", "params": {"points": [
                {"t": 0.503, "position": [0, 0, 1]}, {"t": 0.511, "position": [0.5, 0, 1]}]}}})


def test_a_last_waypoint_leg_of_8_ms_is_refused_too():
    # the short leg after a slow one, and the slow one alone is flyable: every leg is sampled
    slow = [{"t": 0.5, "position": [0, 0, 1]}, {"t": 1.503, "position": [0.1, 0, 1]}]
    scenario_from_dict({"name": "s", "duration": 2.0, "trajectory": {
        "kind": "waypoints", "params": {"points": slow}}})
    with pytest.raises(ScenarioError, match="trajectory: not flyable"):
        scenario_from_dict({"name": "s", "duration": 2.0, "trajectory": {
            "kind": "waypoints", "params": {"points": [
                *slow, {"t": 1.511, "position": [0.6, 0, 1]}]}}})
    legs = make_trajectory(TrajectorySettings("waypoints", {"points": [
        *slow, {"t": 1.511, "position": [0.6, 0, 1]}]}), 2.0).pieces
    assert [(a, b) for a, b, _ in legs] == [(0.5, 1.503), (1.503, 1.511)]


def test_the_body_rates_of_the_demand_invert_the_euler_rates_of_the_physics_source():
    # (3a) inverted by the feasibility demand: omega from eta and eta', omega' from eta''
    from quadftc_pyomo.physics.dynamics import NUMPY, euler_rates

    rng = np.random.default_rng(3)
    eta = rng.uniform(-0.6, 0.6, (50, 3))
    omega = rng.uniform(-3.0, 3.0, (50, 3))
    deta = np.column_stack(euler_rates(NUMPY, eta.T, omega.T))
    w, _ = F._body_rates(eta, deta, np.zeros_like(eta))
    np.testing.assert_allclose(w, omega, rtol=1e-12, atol=1e-12)
    # omega' is the time derivative of omega along a path eta(t) (central differences)
    h, ts = 1e-5, np.linspace(0.0, 1.0, 7)

    def path(t):
        t = np.asarray(t)[:, None]
        return np.hstack([0.4 * np.sin(2 * t), 0.3 * np.cos(3 * t), 0.5 * t**2]), \
            np.hstack([0.8 * np.cos(2 * t), -0.9 * np.sin(3 * t), t]), \
            np.hstack([-1.6 * np.sin(2 * t), -2.7 * np.cos(3 * t), np.ones_like(t)])

    _, dw = F._body_rates(*path(ts))
    wp, _ = F._body_rates(*path(ts + h))
    wm, _ = F._body_rates(*path(ts - h))
    np.testing.assert_allclose(dw, (wp - wm) / (2 * h), atol=1e-6)


def test_a_campaign_trajectory_axis_is_checked_per_case_before_any_case_runs():
    c = campaign_from_dict({"name": "t", "base": {"name": "t", "duration": 2.0},
                            "axes": {"trajectory": {"slow": _steps(("x", 0.5, 1.5, 0.5)),
                                                    "dash": _steps(("x", 0.503, 0.008, 0.5))}}},
                           "c.yaml")  # fmt: skip
    with pytest.raises(CampaignError) as info:
        expand(c)
    msg = str(info.value)
    assert "axes.trajectory" in msg and "case 1 (trajectory=dash)" in msg
    assert "not flyable" in msg


def test_the_grid_holds_every_piece_with_its_own_samples_and_step():
    traj = make_trajectory(TrajectorySettings(kind="steps", params=_steps(
        ("x", 0.5034, 0.008, 0.5), ("z", 0.0, 1.5, 0.2))["params"]), 2.0)
    t, h = F.flyable_grid(traj, 2.0)
    assert np.all(np.diff(t) > 0) and t[0] == 0.0 and t[-1] == 2.0
    inside = (t >= 0.5034) & (t <= 0.5114)
    assert inside.sum() >= F.PIECE_SAMPLES + 1
    assert np.all(h[inside] <= 0.008 / F.PIECE_SAMPLES + 1e-15)
    away = (t > 0.6) & (np.abs(t - 1.5) > 1e-3)  # the long move, away from its end
    assert np.all(h[away] == F.DIFF_STEP)  # keeps the 1 ms step
    assert set(np.round(np.arange(0.0, 2.0001, 0.01), 9)) <= set(np.round(t, 9))  # 10 ms kept
    # only the run flown: a piece after the end adds nothing
    t2, _ = F.flyable_grid(traj, 0.4)
    assert t2[-1] == 0.4 and len(t2) < len(t)


def test_closed_paths_sample_their_ramps_and_a_lap():
    params = {"centre": [0, 0], "radius": 0.5, "period": 0.02, "turns": 100, "ramp": 0.5}
    traj = make_trajectory(TrajectorySettings(kind="circle", params=params), 8.0)
    ramp_up, ramp_down, lap = traj.pieces  # ramps on the scale of a lap, the shorter
    assert ramp_up == (0.0, 0.5, pytest.approx(0.02)) and ramp_down[0] == pytest.approx(2.0)
    assert lap == (0.5, pytest.approx(0.52), pytest.approx(0.02))
    with pytest.raises(ScenarioError, match="not flyable"):
        scenario_from_dict({"name": "s", "duration": 8.0,
                            "trajectory": {"kind": "circle", "params": params}})
    ok = {**params, "period": 6.0, "turns": 1, "ramp": 1.0}
    scenario_from_dict({"name": "s", "duration": 8.0,
                        "trajectory": {"kind": "lemniscate", "params": {
                            **{k: v for k, v in ok.items() if k != "radius"}, "size": 0.5}}})


def test_committed_scenarios_and_campaigns_still_pass():
    from quadftc_pyomo.spec.scenario import load_scenario

    for f in sorted((ROOT / "scenarios").rglob("*.yaml")):
        load_scenario(f)
    for f in sorted((ROOT / "campaigns").glob("*.yaml")):
        assert expand(load_campaign(f))


def test_the_check_is_made_once_per_reference_vehicle_and_duration(monkeypatch):
    calls = []
    real = F.check_flyable
    monkeypatch.setattr(F, "check_flyable", lambda *a: calls.append(1) or real(*a))
    monkeypatch.setattr(F, "_checked", {})
    cases = expand(load_campaign(ROOT / "campaigns" / "stuck_grid.yaml"))
    assert len(cases) == 756 and len(calls) == 3  # one per fault time (three durations)


def test_too_many_moves_is_one_line():
    moves = [("x", 0.01 * k, 1.0, 0.0001) for k in range(1001)]
    with pytest.raises(ScenarioError, match="at most 1000"):
        scenario_from_dict({"name": "s", "duration": 20.0, "trajectory": _steps(*moves)})


_MOVE = st.tuples(st.sampled_from("xyz"), st.floats(0.0, 3.0), st.floats(1e-3, 2.0),
                  st.floats(-1.0, 1.0))


@settings(max_examples=40, deadline=None)
@given(moves=st.lists(_MOVE, min_size=0, max_size=6),
       legs=st.lists(st.tuples(st.floats(1e-3, 1.0), st.floats(-1, 1), st.floats(-1, 1)),
                     min_size=1, max_size=5))
def test_the_array_path_gives_the_formulas_of_the_point_path(moves, legs):
    t = np.concatenate([np.linspace(-0.5, 6.0, 301), np.array([m[1] for m in moves])])
    steps = make_trajectory(TrajectorySettings(kind="steps", params=_steps(*moves)["params"]),
                            6.0)
    times = np.cumsum([0.0] + [d for d, _, _ in legs])
    points = [[0.0, 0.0, 1.0]] + [[x, y, 1.0] for _, x, y in legs]
    way = make_trajectory(TrajectorySettings(kind="waypoints", params={"points": [
        {"t": float(tk), "position": p} for tk, p in zip(times, points, strict=True)]}),
        float(times[-1]) + 1.0)
    for traj in (steps, way):
        acc, psi = traj.sample(t)
        ref = np.array([traj(float(tk)).acc for tk in t])
        scale = max(1.0, float(np.abs(ref).max()))
        assert np.allclose(acc, ref, rtol=1e-9, atol=1e-9 * scale) and not psi.any()


def test_the_demand_of_the_check_matches_the_point_by_point_demand():
    p = QuadParams()
    traj = make_trajectory(TrajectorySettings(kind="paper"), 4.0)
    t, h = F.flyable_grid(traj, 4.0)
    a, b = F.demand(p, traj, t, h), F.demand(p, traj, t, h, arrays=True)
    assert np.allclose(a.u, b.u, rtol=1e-9, atol=1e-9)
    # the 10 ms demand of the campaign analysis is the scalar one, unchanged
    grid = F.time_grid(0.0, 4.0)
    assert np.array_equal(F.demand(p, traj, grid).u, F.demand(p, traj, grid, F.DIFF_STEP).u)
    assert math.isclose(F.DIFF_STEP, 1e-3)


def test_the_demand_that_jumps_where_a_leg_starts_is_sampled_at_the_join():
    # C3 legs: the snap, hence the torque, jumps at a waypoint; the largest demand of this
    # leg is right after its start (2 % beyond a rotor's range), gone 2 ms later
    params = {"points": [{"t": 0.8523, "position": [-0.2708, 0.4579, 1.0068]},
                         {"t": 1.3165, "position": [-0.1391, 0.0283, 0.9245]},
                         {"t": 1.8383, "position": [-0.3691, 0.1246, 0.8846]}]}
    with pytest.raises(ScenarioError, match=r"at t = 0\.852 s rotor 2 would need Omega\^2 = "
                                            r"-0\.021"):
        scenario_from_dict({"name": "s", "duration": 2.0,
                            "trajectory": {"kind": "waypoints", "params": params}})
    traj = make_trajectory(TrajectorySettings(kind="waypoints", params=params), 2.0)
    t, h = F.flyable_grid(traj, 2.0)
    k = np.searchsorted(t, 0.8523, side="right")  # the first point after the join
    assert 0.0 < t[k] - 0.8523 < 1e-4 and h[k] <= (t[k] - 0.8523) / 2 + 1e-15
