"""Reference trajectory: smoothness, rest at both ends, feasibility, the 2.5 s design."""

import numpy as np
import pytest

from quadftc_pyomo.control.trajectory import (
    PAPER_START,
    PAPER_STEPS,
    RefPoint,
    hover_equivalent_speeds,
    make_trajectory,
)
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.state import NX
from quadftc_pyomo.spec.trajectories import StepMove, TrajectorySettings, Waypoint
from quadftc_pyomo.studies.feasibility import check_flyable, time_grid

P = QuadParams()
PAPER = make_trajectory(TrajectorySettings(), 4.0)


def _arrays(traj, ts):
    refs = [traj(t) for t in ts]
    return (np.array([r.pos for r in refs]), np.array([r.vel for r in refs]),
            np.array([r.acc for r in refs]))


def _assert_derivatives_match_differences(traj, ts, atol_vel, atol_acc):
    h = 1e-5
    pos, vel, acc = _arrays(traj, ts)
    pos_p, vel_p, _ = _arrays(traj, ts + h)
    pos_m, vel_m, _ = _arrays(traj, ts - h)
    np.testing.assert_allclose((pos_p - pos_m) / (2 * h), vel, atol=atol_vel)
    np.testing.assert_allclose((vel_p - vel_m) / (2 * h), acc, atol=atol_acc)


def test_derivatives_are_consistent_with_finite_differences():
    # steps of 5 ms, across every join
    _assert_derivatives_match_differences(PAPER, np.linspace(-0.2, 4.2, 881), 1e-7, 1e-6)


def test_continuous_up_to_acceleration_at_joins():
    assert len(PAPER.joins) >= 4
    eps = 1e-9
    for tj in PAPER.joins:
        for name in ("pos", "vel", "acc"):
            left, right = getattr(PAPER(tj - eps), name), getattr(PAPER(tj + eps), name)
            np.testing.assert_allclose(left, right, atol=1e-6, err_msg=f"{name} at {tj}")
    # and the jerk (finite difference of acc) is continuous too (septic steps: C3)
    for tj in PAPER.joins:
        h = 1e-4
        jl = (PAPER(tj).acc - PAPER(tj - h).acc) / h
        jr = (PAPER(tj + h).acc - PAPER(tj).acc) / h
        np.testing.assert_allclose(jl, jr, atol=1e-2)


def test_starts_and_ends_at_rest_and_moves_in_3d():
    start, end = PAPER(0.0), PAPER(PAPER.duration)
    for r in (start, end):
        np.testing.assert_array_equal(r.vel, 0.0)
        np.testing.assert_array_equal(r.acc, 0.0)
    disp = end.pos - start.pos
    assert np.all(np.abs(disp) >= 0.4) and np.all(np.abs(disp) <= 1.0)
    assert PAPER.end <= 4.0
    x0 = PAPER.initial_state()
    assert x0.shape == (NX,)
    np.testing.assert_array_equal(x0[:3], start.pos)
    np.testing.assert_array_equal(x0[3:], 0.0)


def test_yaw_reference_is_zero():
    assert all(PAPER(t).psi == 0.0 for t in np.linspace(0, 4, 41))


def test_hover_equivalent_speeds_inside_limits_along_the_path():
    ts = np.linspace(0.0, 4.0, 4001)
    w = np.array([hover_equivalent_speeds(P, PAPER(t))[0] for t in ts]) / P.Omega_max
    assert 0.60 < w.min() and w.max() < 0.75  # margin: far from 0 and from Omega_max
    acc = _arrays(PAPER, ts)[2]
    assert np.linalg.norm(acc, axis=1).max() < 1.6  # [m/s^2] tilt below ~9 deg


def test_hover_equivalent_speed_at_fault_time_is_0_66():
    # paper Sec. 4: rotor 4 "stuck at its previous speed", reported as 0.66 Omega_max
    for t in (2.4, 2.5):  # last position update before the fault, and the fault time
        w = hover_equivalent_speeds(P, PAPER(t)) / P.Omega_max
        np.testing.assert_allclose(w, 0.660, atol=0.003)
    r = PAPER(2.5)
    np.testing.assert_array_equal(r.acc[:2], 0.0)  # no horizontal motion around the fault
    # the reference acceleration varies slowly around 2.5 s (extremum at 2.46 s)
    da = [abs(PAPER(2.5 + d).acc[2] - r.acc[2]) for d in (-0.1, 0.1)]
    assert max(da) < 0.02


def test_hover_equivalent_speeds_formula():
    at_rest = RefPoint(pos=np.zeros(3), vel=np.zeros(3), acc=np.zeros(3))
    np.testing.assert_allclose(hover_equivalent_speeds(P, at_rest), P.Omega_hover, rtol=1e-12)
    up = RefPoint(pos=np.zeros(3), vel=np.zeros(3), acc=np.array([3.0, 0.0, -5.81]))
    T = P.K_T * np.sum(hover_equivalent_speeds(P, up) ** 2)
    assert T == pytest.approx(P.m * 5.0)  # ||(3, 0, 4)|| = 5


def test_longer_run_ends_in_hover_shorter_run_is_a_prefix():
    long = make_trajectory(TrajectorySettings(), 10.0)
    np.testing.assert_array_equal(long(9.0).pos, PAPER(4.0).pos)
    np.testing.assert_array_equal(long(9.0).vel, 0.0)
    short = make_trajectory(TrajectorySettings(), 0.5)
    assert short.duration == 0.5
    np.testing.assert_array_equal(short(0.3).pos, PAPER(0.3).pos)


def test_hover_kind_is_constant():
    traj = make_trajectory(TrajectorySettings("hover", {"position": [1.0, -2.0, 3.0]}), 2.0)
    for t in (0.0, 0.7, 2.0):
        r = traj(t)
        np.testing.assert_array_equal(r.pos, [1.0, -2.0, 3.0])
        np.testing.assert_array_equal(r.vel, 0.0)
        np.testing.assert_array_equal(r.acc, 0.0)
    np.testing.assert_array_equal(traj.initial_state()[:3], [1.0, -2.0, 3.0])


@pytest.mark.parametrize(
    "settings, duration, match",
    [
        (TrajectorySettings("spiral"), 4.0, "unknown trajectory kind"),
        (TrajectorySettings("paper", {"speed": 2}), 4.0, "speed"),
        (TrajectorySettings("hover"), 4.0, "position"),
        (TrajectorySettings("hover", {"position": [1.0, 2.0]}), 4.0, "3 finite numbers"),
        (TrajectorySettings("hover", {"position": [0, 0, 1], "yaw": 1}), 4.0, "yaw"),
        (TrajectorySettings(), 0.0, "duration"),
    ],
)
def test_bad_settings_are_rejected(settings, duration, match):
    with pytest.raises(ValueError, match=match):
        make_trajectory(settings, duration)


# ------------------------------------------------ the other kinds
KINDS = {
    "steps": TrajectorySettings("steps", {"start": (0.5, -0.5, 1.0), "moves": (
        StepMove("x", 0.0, 1.5, 0.4), StepMove("z", 0.5, 2.0, -0.3),
        StepMove("x", 1.2, 1.0, -0.2))}),
    "waypoints": TrajectorySettings("waypoints", {"points": (
        Waypoint(0.5, (0.0, 0.0, 1.0)), Waypoint(2.0, (0.6, 0.2, 1.3)),
        Waypoint(3.0, (0.8, 0.8, 1.2)), Waypoint(4.5, (0.0, 0.5, 1.0)))}),
    "circle": TrajectorySettings("circle", {"centre": (1.0, -1.0), "height": 1.5, "radius": 0.4,
                                            "period": 3.0, "turns": 1.5, "ramp": 1.2}),
    "lemniscate": TrajectorySettings("lemniscate", {"centre": (0.0, 0.0), "size": 0.6,
                                                    "period": 5.0}),
}


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_starts_and_ends_at_rest(kind):
    traj = make_trajectory(KINDS[kind], 8.0)
    for t in (-0.5, 0.0, traj.end, traj.end + 1.0):
        np.testing.assert_allclose(traj(t).vel, 0.0, atol=1e-12)
        np.testing.assert_allclose(traj(t).acc, 0.0, atol=1e-12)
    np.testing.assert_array_equal(traj.initial_state()[:3], traj(0.0).pos)
    np.testing.assert_array_equal(traj.initial_state()[3:], 0.0)
    assert 0.0 < traj.end <= 8.0 and traj.kind == kind


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_is_c2_with_consistent_derivatives(kind):
    traj = make_trajectory(KINDS[kind], 8.0)
    _assert_derivatives_match_differences(traj, np.linspace(-0.2, 8.0, 821), 1e-6, 1e-5)
    assert traj.joins
    for tj in traj.joins:  # position, velocity, acceleration and jerk continuous at the joins
        for name in ("pos", "vel", "acc"):
            left, right = getattr(traj(tj - 1e-9), name), getattr(traj(tj + 1e-9), name)
            np.testing.assert_allclose(left, right, atol=1e-6, err_msg=f"{name} at {tj}")
        jl = (traj(tj).acc - traj(tj - 1e-4).acc) / 1e-4
        jr = (traj(tj + 1e-4).acc - traj(tj).acc) / 1e-4
        np.testing.assert_allclose(jl, jr, atol=0.05, err_msg=f"jerk at {tj}")


def test_steps_with_the_paper_moves_is_the_paper_trajectory_bit_for_bit():
    moves = tuple(StepMove("xyz"[a], t0, T, D) for a, t0, T, D in PAPER_STEPS)
    steps = make_trajectory(TrajectorySettings("steps", {"start": PAPER_START, "moves": moves}),
                            4.0)
    for t in np.linspace(0.0, 4.0, 401):
        a, b = steps(t), PAPER(t)
        for name in ("pos", "vel", "acc"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_waypoints_pass_through_their_points_without_stopping_inside():
    traj = make_trajectory(KINDS["waypoints"], 6.0)
    for w in KINDS["waypoints"].params["points"]:
        np.testing.assert_allclose(traj(w.t).pos, w.position, atol=1e-12)
    # Catmull-Rom velocity at the second point: (p3 - p1) / (t3 - t1)
    np.testing.assert_allclose(traj(2.0).vel, np.array([0.8, 0.8, 0.2]) / 2.5, atol=1e-12)
    np.testing.assert_allclose(traj(3.0).acc, 0.0, atol=1e-9)  # zero at every waypoint


def test_circle_and_lemniscate_follow_their_shape_and_close():
    circle = make_trajectory(KINDS["circle"], 8.0)
    for t in np.linspace(0.0, 8.0, 81):
        r = circle(t)
        assert np.hypot(r.pos[0] - 1.0, r.pos[1] + 1.0) == pytest.approx(0.4, abs=1e-12)
        assert r.pos[2] == 1.5 and r.vel[2] == 0.0 and r.acc[2] == 0.0
    np.testing.assert_allclose(circle(0.0).pos, [1.4, -1.0, 1.5])
    np.testing.assert_allclose(circle(circle.end).pos, [0.6, -1.0, 1.5], atol=1e-12)  # 1.5 laps
    th, dth, _ = circle.phase(2.5)  # full speed between the ramps: 2 pi / period
    assert dth == pytest.approx(2 * np.pi / 3.0) and circle.end == pytest.approx(5.7)
    lem = make_trajectory(KINDS["lemniscate"], 8.0)
    for t in np.linspace(0.0, 8.0, 81):
        x, y = lem(t).pos[:2]
        assert y == pytest.approx(x * np.sqrt(max(0.0, 1 - (x / 0.6) ** 2)), abs=1e-12) or \
            y == pytest.approx(-x * np.sqrt(max(0.0, 1 - (x / 0.6) ** 2)), abs=1e-12)
    np.testing.assert_allclose(lem(lem.end).pos, [0.0, 0.0, 1.0], atol=1e-12)


def test_default_kinds_are_flyable_by_the_papers_vehicle():
    for settings in KINDS.values():
        traj = make_trajectory(settings, 8.0)
        assert check_flyable(P, traj, time_grid(0.0, 8.0)) is None, settings.kind
