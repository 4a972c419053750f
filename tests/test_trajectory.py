"""Reference trajectory: smoothness, rest at both ends, feasibility, the 2.5 s design."""

import numpy as np
import pytest

from quadftc_pyomo.config import TrajectorySettings
from quadftc_pyomo.params import QuadParams
from quadftc_pyomo.state import NX
from quadftc_pyomo.trajectory import (
    RefPoint,
    hover_equivalent_speeds,
    make_trajectory,
)

P = QuadParams()
PAPER = make_trajectory(TrajectorySettings(), 4.0)


def _arrays(traj, ts):
    refs = [traj(t) for t in ts]
    return (np.array([r.pos for r in refs]), np.array([r.vel for r in refs]),
            np.array([r.acc for r in refs]))


def test_derivatives_are_consistent_with_finite_differences():
    ts = np.linspace(-0.2, 4.2, 881)  # steps of 5 ms, across every join
    h = 1e-5
    pos, vel, acc = _arrays(PAPER, ts)
    pos_p, vel_p, _ = _arrays(PAPER, ts + h)
    pos_m, vel_m, _ = _arrays(PAPER, ts - h)
    np.testing.assert_allclose((pos_p - pos_m) / (2 * h), vel, atol=1e-7)
    np.testing.assert_allclose((vel_p - vel_m) / (2 * h), acc, atol=1e-6)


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
