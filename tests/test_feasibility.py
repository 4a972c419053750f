"""Feasibility: demand of a reference, (21) and (23) ranges, refusal.

Analytic layer, no solver: hover identities, hand computations of (23) written
out here from M of (6) (not through FaultAllocation), and the FL inversion
substituted back into the plant (1)-(3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadftc_pyomo.control.trajectory import make_trajectory
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import dynamics
from quadftc_pyomo.physics.state import make_state
from quadftc_pyomo.spec.trajectories import StepMove, TrajectorySettings
from quadftc_pyomo.studies import feasibility as fe

P = QuadParams()
HOVER = make_trajectory(TrajectorySettings("hover", {"position": (0.0, 0.0, 1.0)}), 4.0)
PAPER = make_trajectory(TrajectorySettings(), 4.0)
CIRCLE = make_trajectory(TrajectorySettings("circle", {"centre": (0.0, 0.0), "radius": 0.5,
                                                       "period": 4.0}), 6.0)
HOVER_SQ = P.m * P.g / (4 * P.K_T * P.Omega_max**2)  # (Omega_hover / Omega_max)^2 = 0.4490


def test_hover_demand_is_the_weight_and_no_torque():
    dem = fe.demand(P, HOVER, fe.time_grid(0.0, 4.0))
    np.testing.assert_allclose(dem.T, P.m * P.g, rtol=1e-15)
    np.testing.assert_array_equal(dem.u[:, 1:], 0.0)
    np.testing.assert_allclose(fe.healthy_speeds_sq(P, dem), P.Omega_hover**2, rtol=1e-12)


def test_demand_substituted_into_the_plant_gives_the_reference():
    # speeds from (21) of the demand, at the reference state: (1b) gives acc_r, (3b) omega'
    t = 0.5  # in the ramp-in: tilting up
    dem = fe.demand(P, CIRCLE, [t - fe.DIFF_STEP, t, t + fe.DIFF_STEP])
    ref = CIRCLE(t)
    eta = dem.eta[1]
    deta = (dem.eta[2] - dem.eta[0]) / (2 * fe.DIFF_STEP)
    omega = np.array([deta[0] - math.sin(eta[1]) * deta[2],  # (3a) inverted, by hand
                      math.cos(eta[0]) * deta[1], -math.sin(eta[0]) * deta[1]])
    x = make_state(pos=ref.pos, vel=ref.vel, eta=eta, omega=omega)
    speeds = np.sqrt(fe.healthy_speeds_sq(P, dem)[1])
    xdot = dynamics(P, x, speeds)
    np.testing.assert_allclose(xdot[3:6], ref.acc, atol=1e-9)  # (1b): the inversion is exact
    # omega' of the plant against a central difference of omega from the angle references
    dem2 = fe.demand(P, CIRCLE, [t - 2 * fe.DIFF_STEP, t, t + 2 * fe.DIFF_STEP])
    w_m, w_p = (np.array([d[0], math.cos(e[0]) * d[1], -math.sin(e[0]) * d[1]]) for e, d in (
        (dem.eta[0], (dem.eta[1] - dem2.eta[0]) / (2 * fe.DIFF_STEP)),
        (dem.eta[2], (dem2.eta[2] - dem.eta[1]) / (2 * fe.DIFF_STEP))))
    np.testing.assert_allclose(xdot[9:12], (w_p - w_m) / (2 * fe.DIFF_STEP), rtol=1e-3, atol=1e-4)
    assert np.max(np.abs(dem.u[:, 1:3])) > 3e-5  # [N m] the circle does ask for torques


def _stuck_speeds_by_hand(rotor: int, alpha: float, u_hat: np.ndarray,
                          p: QuadParams = P) -> np.ndarray:
    """(23) from the columns of M (6): the three healthy squared ratios (Omega / Omega_max)^2."""
    M3 = p.M[:3]
    others = [j for j in range(4) if j != rotor - 1]
    rhs = u_hat - M3[:, rotor - 1] * (alpha * p.Omega_max) ** 2
    return np.linalg.solve(M3[:, others], rhs) / p.Omega_max**2


@pytest.mark.parametrize("rotor", [1, 2, 3, 4])
def test_alpha_range_of_hover_contains_hover_and_matches_23(rotor):
    lo, hi = fe.alpha_range(P, HOVER, rotor, 0.0, 4.0)
    assert lo <= 0.670 <= hi  # the hover ratio (D1)
    # by hand: opposite rotor at alpha^2, the two others at 2 h^2 - alpha^2, h^2 = 0.4490
    assert lo == pytest.approx(0.0, abs=1e-7)  # sqrt of a rounding error of M^-1 at most
    assert hi == pytest.approx(math.sqrt(2 * HOVER_SQ), rel=1e-9)  # 0.9477
    u_hover = np.array([P.m * P.g, 0.0, 0.0])
    for alpha in (0.0, 0.3, 0.67, 0.9, 0.95, 0.97, 1.0):
        q = _stuck_speeds_by_hand(rotor, alpha, u_hover)
        inside = bool(np.all(q >= -1e-12) and np.all(q <= 1.0 + 1e-12))
        assert inside == (lo <= alpha <= hi), (alpha, q)
    assert not np.all(_stuck_speeds_by_hand(rotor, 0.97, u_hover) >= 0.0)  # excluded by (23)


def test_alpha_range_of_a_manoeuvre_is_inside_the_hover_range_and_any_yaw_is_tighter():
    hover = fe.alpha_range(P, HOVER, 4, 0.0, 4.0)
    ref_yaw = fe.alpha_range(P, CIRCLE, 4, 0.0, 6.0, yaw="reference")
    any_yaw = fe.alpha_range(P, CIRCLE, 4, 0.0, 6.0)
    assert hover[0] <= ref_yaw[0] <= any_yaw[0] and any_yaw[1] <= ref_yaw[1] <= hover[1]
    assert any_yaw[1] < hover[1]  # the circle's thrust and torques cost range
    # every point of the grid, checked by hand at the range's end and just outside it
    dem = fe.demand(P, CIRCLE, fe.time_grid(0.0, 6.0))
    q_in = [_stuck_speeds_by_hand(4, ref_yaw[1], u) for u in dem.u[:, :3]]
    assert np.min(q_in) >= -1e-9
    q_out = [_stuck_speeds_by_hand(4, ref_yaw[1] + 1e-3, u) for u in dem.u[:, :3]]
    assert np.min(q_out) < 0.0
    with pytest.raises(ValueError, match="yaw"):
        fe.alpha_range(P, CIRCLE, 4, 0.0, 6.0, yaw="measured")


def test_alpha_range_is_none_when_no_stuck_value_works():
    # a 1 m dash in 0.6 s on a vehicle with more thrust: flyable healthy, but the pitch
    # torque asks rotor 1's partner (rotor 3) for both extremes, whatever rotor 1 is stuck at
    strong = QuadParams(Omega_max=26000.0)
    dash = make_trajectory(TrajectorySettings("steps", {
        "start": (0.0, 0.0, 1.0), "moves": (StepMove("x", 0.5, 0.6, 1.0),)}), 3.0)
    assert fe.check_flyable(strong, dash, fe.time_grid(0.0, 3.0)) is None
    assert fe.alpha_range(strong, dash, 1, 0.0, 3.0, yaw="reference") is None
    assert fe.alpha_range(strong, dash, 1, 0.0, 3.0) is None  # "any" is tighter still
    # by hand, over every alpha: some point of the grid leaves [0, 1] under (23)
    dem = fe.demand(strong, dash, fe.time_grid(0.0, 3.0))
    for alpha in np.linspace(0.0, 1.0, 201):
        q = np.array([_stuck_speeds_by_hand(1, alpha, u, strong) for u in dem.u[:, :3]])
        assert q.min() < 0.0 or q.max() > 1.0, alpha


def test_harmless_is_the_fdi_threshold_around_the_speed_it_would_have_had():
    h = math.sqrt(HOVER_SQ)  # rotor speed in hover / Omega_max
    beta = 1e-2
    assert fe.harmless(P, HOVER, 3, h, 1.0)
    assert fe.harmless(P, HOVER, 3, math.sqrt(HOVER_SQ + 0.99 * beta), 1.0)  # (36) < (42)
    assert not fe.harmless(P, HOVER, 3, math.sqrt(HOVER_SQ + 1.01 * beta), 1.0)
    assert not fe.harmless(P, HOVER, 3, 0.60, [0.5, 1.0], beta=beta)
    assert fe.harmless(P, HOVER, 3, 0.60, 1.0, beta=0.1)  # a coarser threshold
    # paper trajectory: the design point of docs/trajectory.md, rotor 4 at 0.66 at 2.5 s
    assert fe.harmless(P, PAPER, 4, 0.660, 2.5)
    assert not fe.harmless(P, PAPER, 4, 0.660, fe.time_grid(2.5, 4.0))  # the climb goes on


def test_paper_trajectory_is_flyable_and_an_aggressive_one_is_refused():
    assert fe.check_flyable(P, PAPER, fe.time_grid(0.0, 4.0)) is None
    fast = make_trajectory(TrajectorySettings("steps", {
        "start": (0.0, 0.0, 1.0), "moves": (StepMove("x", 0.5, 0.6, 1.0),)}), 4.0)
    msg = fe.check_flyable(P, fast, fe.time_grid(0.0, 4.0))
    assert msg.startswith("not flyable by this vehicle: at t = 0.630 s rotor 1 ")
    assert "outside [0, Omega_max]" in msg and "\n" not in msg
    # the same move on a vehicle with more thrust is flyable
    strong = QuadParams(Omega_max=40000.0)
    assert fe.check_flyable(strong, fast, fe.time_grid(0.0, 4.0)) is None


def test_free_fall_reference_is_refused_with_its_time():
    drop = make_trajectory(TrajectorySettings("steps", {
        "start": (0.0, 0.0, 5.0), "moves": (StepMove("z", 1.0, 0.5, -4.0),)}), 3.0)
    msg = fe.check_flyable(P, drop, fe.time_grid(0.0, 3.0))
    # acc = D s''(u) / T^2 = -16 * 420 u^2 (1 - u)^2 (1 - 2 u): -9.1 at u = 0.04, -18.8 at 0.06
    assert "downwards at g or more" in msg and "t = 1.030 s" in msg


def test_time_grid_has_both_ends_and_the_step():
    g = fe.time_grid(0.5, 1.0)
    assert g[0] == 0.5 and g[-1] == 1.0 and len(g) == 51
    assert len(fe.time_grid(0.0, 0.005)) == 2
