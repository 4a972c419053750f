"""AttitudeController: safe command on failures (D6), mode switch, closed-loop steps."""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.controller import AttitudeCommand, AttitudeController
from quadftc_pyomo.control.nmpc.model import PITCH_BOUND
from quadftc_pyomo.control.nmpc.solvers import SolveTiming
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import ControllerSettings, IpoptSettings

from .support.attitude_loop import simulate_attitude

P = QuadParams()
HOVER = P.m * P.g
OA = (0.66 * P.Omega_max) ** 2  # paper: rotor 4 stuck at 0.66 Omega_max


def _speeds_ok(cmd: AttitudeCommand):
    assert cmd.speeds_ref.shape == (4,) and cmd.speeds_ref_sq.shape == (4,)
    assert np.all(cmd.speeds_ref >= 0.0) and np.all(cmd.speeds_ref <= P.Omega_max)
    np.testing.assert_allclose(cmd.speeds_ref_sq, cmd.speeds_ref**2)
    assert isinstance(cmd.timing, SolveTiming) and cmd.timing.total_s > 0.0


@pytest.fixture(scope="module")
def ctrl():
    return AttitudeController(P, ControllerSettings(solver="persistent"))


@pytest.mark.parametrize("path", ["persistent", "rebuild"])
def test_max_iter_1_falls_back(path):
    c = AttitudeController(P, ControllerSettings(solver=path, ipopt=IpoptSettings(max_iter=1)))
    eta, omega = np.array([0.3, -0.2, 0.1]), np.array([2.0, -1.0, 4.0])
    cmds = [c.healthy_step(eta, omega, np.zeros(3), HOVER),
            c.fault_step(4, OA, eta, omega, np.zeros(2), HOVER)]  # fmt: skip
    for cmd in cmds:
        assert cmd.fallback and not cmd.ok
        _speeds_ok(cmd)
    assert cmds[1].mode == "fault" and cmds[0].mode == "healthy"
    assert c.counts["fallbacks"] == 2 and c.counts["fallbacks_fault"] == 1
    # D6: previous torque (zero here) retracted onto the feasible set: zero is feasible
    np.testing.assert_allclose(cmds[0].tau, 0.0, atol=1e-15)


@pytest.mark.parametrize("path", ["persistent", "rebuild"])
def test_empty_fault_set_falls_back(path):
    c = AttitudeController(P, ControllerSettings(solver=path))
    T_big = 1.5 * P.T_max  # S_4(T_r) of (25) is empty
    fa = FaultAllocation.for_rotor(P, 4)
    A, b = al.fault_feasible_set(P, fa, T_big, OA)
    assert al.chebyshev_centre(A, b, scale=P.torque_scale[:2]).radius <= 0.0
    cmd = c.fault_step(4, OA, np.zeros(3), np.zeros(3), np.array([0.1, 0.0]), T_big)
    assert cmd.fallback and not cmd.ok
    _speeds_ok(cmd)
    assert cmd.speeds_ref[3] == pytest.approx(0.66 * P.Omega_max)  # stuck rotor (24)
    assert c.counts["fallbacks"] == 1
    cmd = c.healthy_step(np.zeros(3), np.zeros(3), np.zeros(3), T_big)
    assert cmd.fallback
    _speeds_ok(cmd)


def test_safe_command_retracts_previous_torque(ctrl):
    ctrl.reset()
    cmd = ctrl.healthy_step(np.zeros(3), np.zeros(3), np.array([0.3, 0.0, 0.0]), HOVER)
    assert cmd.ok and cmd.tau[0] > 0.0
    # low thrust: zero is still strictly feasible but the previous torque is not
    T_low = 0.05 * HOVER
    A, b = al.healthy_feasible_set(P, T_low)
    assert np.any(A @ cmd.tau > b)
    bad = ctrl.healthy_step(np.array([0.0, PITCH_BOUND, 0.0]), np.zeros(3), np.zeros(3), T_low)
    assert bad.fallback and "theta" in bad.status
    assert np.all(A @ bad.tau <= b + 1e-9 * P.Omega_max_sq)  # inside S(T_r) (20)
    assert bad.tau[0] > 0.0  # on the segment from 0 to the previous torque
    np.testing.assert_allclose(np.cross(bad.tau, cmd.tau), 0.0, atol=1e-12)
    _speeds_ok(bad)


def test_nonfinite_measurement_falls_back(ctrl):
    ctrl.reset()
    cmd = ctrl.healthy_step(np.array([np.nan, 0, 0]), np.zeros(3), np.zeros(3), HOVER)
    assert cmd.fallback and cmd.iterations == -1
    _speeds_ok(cmd)


def test_switch_to_fault_starts_from_previous_roll_pitch(ctrl):
    ctrl.reset()
    h = ctrl.healthy_step(np.zeros(3), np.zeros(3), np.array([0.2, -0.1, 0.0]), HOVER)
    np.testing.assert_allclose(ctrl.previous_torque, h.tau)
    f = ctrl.fault_step(4, OA, np.zeros(3), np.zeros(3), np.array([0.2, -0.1]), HOVER)
    assert f.ok and f.mode == "fault"
    s = ctrl._solver(4)
    u_prev = s._p[s.compiled.p_index["u_prev"]]
    np.testing.assert_allclose(u_prev, h.tau[:2] / P.torque_scale[:2])  # u(-1), D4
    fa = FaultAllocation.for_rotor(P, 4)
    assert f.tau[2] == pytest.approx(al.uncontrolled_yaw_torque(fa, HOVER, f.tau[:2], OA))
    np.testing.assert_allclose(f.speeds_ref_sq, al.fault_speeds_sq(fa, HOVER, f.tau[:2], OA),
                               rtol=1e-9)  # fmt: skip
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.previous_torque, 0.0)


def test_healthy_roll_step_converges(ctrl):
    """0.1 rad roll step, 0.5 s of (3) at 1 kHz under the NMPC at 100 Hz."""
    ctrl.reset()
    refs = np.tile([0.1, 0.0, 0.0], (50, 1))
    run = simulate_attitude(ctrl, refs, HOVER)
    eta, cmds = run.eta, run.commands
    assert all(c.ok for c in cmds)
    assert eta[10, 0] > 0.08  # 80 % of the step within 0.1 s
    assert np.max(np.abs(eta[-10:, 0] - 0.1)) < 1e-3  # settled over the last 0.1 s
    assert np.max(np.abs(eta[:, 1:])) < 0.01
    assert np.max(eta[:, 0]) < 0.13  # overshoot below 30 %
    for c in cmds:
        _speeds_ok(c)


def test_fault_roll_pitch_step_converges(ctrl):
    """Rotor 4 stuck at 0.66 Omega_max: roll/pitch still track, yaw is left free."""
    ctrl.reset()
    refs = np.tile([0.1, -0.05], (50, 1))
    run = simulate_attitude(ctrl, refs, HOVER, rotor=4, Omega_alpha_sq=OA)
    eta, cmds = run.eta, run.commands
    assert all(c.ok for c in cmds)
    assert np.max(np.abs(eta[-10:, :2] - [0.1, -0.05])) < 1e-3
    assert all(c.speeds_ref[3] == pytest.approx(0.66 * P.Omega_max) for c in cmds)
