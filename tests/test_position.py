"""FL position controller (17): inversion, limits, 10 Hz sampled stability, tracking."""

import numpy as np
import pytest

from quadftc_pyomo.control.position import PositionController, invert_acceleration
from quadftc_pyomo.control.trajectory import RefPoint, make_trajectory
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.state import make_state
from quadftc_pyomo.spec.config import PositionGains
from quadftc_pyomo.spec.trajectories import TrajectorySettings

P = QuadParams()
GAINS = PositionGains()
H = 0.1  # [s] position-loop period, paper Sec. 4 (10 Hz)


def _accel(T, phi, theta, psi):
    """(1b) with R3 of (2): world acceleration for thrust T and angles."""
    c, s = np.cos, np.sin
    R3 = np.array([c(phi) * s(theta) * c(psi) + s(phi) * s(psi),
                   c(phi) * s(theta) * s(psi) - s(phi) * c(psi), c(phi) * c(theta)])
    return R3 * T / P.m - np.array([0.0, 0.0, P.g])


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.0, 3.0])
@pytest.mark.parametrize("v", [[0.0, 0.0, 0.0], [1.0, -0.5, 0.3], [-2.0, 1.5, -3.0],
                               [0.2, 0.1, 4.0]])
def test_inversion_substituted_into_1b_gives_v(psi, v):
    T, phi, theta = invert_acceleration(P, np.array(v), psi)
    np.testing.assert_allclose(_accel(T, phi, theta, psi), v, atol=1e-12)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.0, 3.0])
def test_controller_without_active_limit_commands_v(psi):
    ctrl = PositionController(P, GAINS)
    x = make_state(pos=[0.1, -0.2, 0.9], vel=[0.1, 0.0, -0.1], eta=[0.05, -0.02, psi])
    ref = RefPoint(pos=np.array([0.3, 0.0, 1.0]), vel=np.zeros(3), acc=np.array([0.5, 0.2, 0.1]))
    cmd = ctrl(x, ref)
    assert not cmd.saturated
    v_expected = ref.acc + 4.0 * (ref.pos - x[:3]) + 4.0 * (ref.vel - x[3:6])
    np.testing.assert_allclose(cmd.v, v_expected)
    # the inversion uses the measured yaw x[8]
    np.testing.assert_allclose(_accel(cmd.T, cmd.phi, cmd.theta, psi), cmd.v, atol=1e-12)


def test_limits_17_are_active_when_asked_too_much():
    ctrl = PositionController(P, GAINS)
    far = RefPoint(pos=np.array([5.0, -5.0, 0.0]), vel=np.zeros(3), acc=np.zeros(3))
    cmd = ctrl(make_state(), far)
    assert cmd.saturated
    assert cmd.T == pytest.approx(0.9 * P.T_max)
    assert abs(cmd.phi) == pytest.approx(GAINS.eps_max)
    assert abs(cmd.theta) == pytest.approx(GAINS.eps_max)
    assert np.sign(cmd.theta) == 1.0 and np.sign(cmd.phi) == 1.0  # +x needs +theta, -y +phi


def test_guard_when_asked_to_fall_faster_than_gravity():
    ctrl = PositionController(P, GAINS)
    below = RefPoint(pos=np.array([0.0, 0.0, -10.0]), vel=np.zeros(3), acc=np.zeros(3))
    cmd = ctrl(make_state(), below)
    assert cmd.saturated and cmd.v[2] < -P.g
    assert cmd.T == pytest.approx(0.1 * P.m * P.g)  # guard: v3 + g raised to 0.1 g
    assert cmd.phi == 0.0 and cmd.theta == 0.0
    with pytest.raises(ValueError):
        invert_acceleration(P, np.array([0.0, 0.0, -P.g]), 0.0)


@pytest.mark.parametrize("bad", [dict(kp=(4.0, 4.0)), dict(kd=(0.0, 4.0, 4.0)),
                                 dict(eps_max=2.0), dict(T_max_ratio=1.5)])
def test_bad_gains_are_rejected(bad):
    with pytest.raises(ValueError):
        PositionController(P, PositionGains(**bad))


# ------------------------------------------------------------ 10 Hz sampling
def _sampled_loop_matrix(kp, kd, h):
    """Error dynamics of a double integrator under u = -kp e - kd e' held for h (ZOH)."""
    A = np.array([[1.0, h], [0.0, 1.0]])
    B = np.array([[0.5 * h * h], [h]])
    return A - B @ np.array([[kp, kd]])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_default_gains_stable_and_damped_at_10_hz(axis):
    Acl = _sampled_loop_matrix(GAINS.kp[axis], GAINS.kd[axis], H)
    lam = np.linalg.eigvals(Acl)
    assert np.all(np.abs(lam) < 0.9)  # inside the unit circle with margin
    # equivalent continuous poles s = log(lam)/h: damping ratio >= 0.7
    s = np.log(lam.astype(complex)) / H
    zeta = -s.real / np.abs(s)
    assert np.all(zeta >= 0.7), zeta


def test_sampling_check_can_fail():
    # guard for the test above: kp = 100, kd = 4 is unstable at 10 Hz (stable in continuous
    # time), kp = 4, kd = 25 too
    for kp, kd in ((100.0, 4.0), (4.0, 25.0)):
        assert np.max(np.abs(np.linalg.eigvals(_sampled_loop_matrix(kp, kd, H)))) > 1.0


# ------------------------------------------------------------ closed loop
def _ideal_attitude_run(traj, psi, x0=None):
    """FL at 10 Hz on (1b); attitude follows (phi_r, theta_r) at once, yaw fixed at psi.

    Over each 0.1 s hold the acceleration is constant, so position and velocity
    are integrated exactly; the tracking error is checked at a 10 ms grid.
    """
    ctrl = PositionController(P, GAINS)
    x = traj.initial_state() if x0 is None else x0.copy()
    x[8] = psi
    err, sat = [], False
    n_hold = round(traj.duration / H)
    for k in range(n_hold):
        t0 = k * H
        cmd = ctrl(x, traj(t0))
        sat |= cmd.saturated
        a = _accel(cmd.T, cmd.phi, cmd.theta, psi)
        p0, v0 = x[:3].copy(), x[3:6].copy()
        for j in range(1, 11):
            tau = j * H / 10
            err.append(np.linalg.norm(p0 + v0 * tau + 0.5 * a * tau**2 - traj(t0 + tau).pos))
        x[:3] = p0 + v0 * H + 0.5 * a * H * H
        x[3:6] = v0 + a * H
    return np.array(err), sat


@pytest.mark.parametrize("psi", [0.0, 0.7])
def test_fl_tracks_paper_trajectory_at_10_hz(psi):
    traj = make_trajectory(TrajectorySettings(), 4.0)
    err, sat = _ideal_attitude_run(traj, psi)
    assert not sat
    # tolerance 3 cm: the only error source is the 0.1 s hold of the feed-forward
    # acceleration (max 1.8 cm when this test was written, same for every yaw);
    # a wrong sign, gain or yaw in the inversion gives errors of decimetres
    assert err.max() < 3e-2, err.max()
    assert err[-10:].max() < 5e-3  # settling at the end (reference at rest from 3.4 s)


def test_fl_recovers_from_initial_offset():
    traj = make_trajectory(TrajectorySettings(), 4.0)
    x0 = traj.initial_state()
    x0[:3] += [0.3, -0.2, 0.1]
    err, _ = _ideal_attitude_run(traj, 0.0, x0)
    assert err[0] > 0.3
    assert err[-1] < 0.02  # poles at ~e^{-1.6 t}, e^{-3.2 t}: ~1 % left after 4 s


def test_invert_matches_call():
    # D14: __call__ is virtual_acceleration followed by invert at the measured yaw
    ctrl = PositionController(QuadParams(), PositionGains())
    x = np.zeros(12)
    x[:3] = (0.1, -0.2, 0.9)
    x[3:6] = (0.3, 0.0, -0.1)
    x[8] = 1.1
    ref = RefPoint(pos=np.array([0.2, 0.1, 1.0]), vel=np.zeros(3), acc=np.array([0.5, 0, 0]))
    a = ctrl(x, ref)
    b = ctrl.invert(ctrl.virtual_acceleration(x, ref), 1.1)
    assert (a.T, a.phi, a.theta) == (b.T, b.phi, b.theta)
    c = ctrl.invert(a.v, 1.1 + 0.5)  # another yaw, same v: same thrust, other angles
    assert c.T == pytest.approx(a.T)
    assert abs(c.phi - a.phi) + abs(c.theta - a.theta) > 1e-3
