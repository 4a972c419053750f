"""Another airframe (Jx != Jy, other arm, K_T, b, Omega_max) through every physics block.

The paper's vehicle has Jx = Jy, so a swap of the two, or an L, K_T or b used in
the wrong place, cancels out on it. Here every block is checked on a vehicle
with all constants different against the formulas written a second time in
:mod:`tests.support.paper_model` (rotor geometry, not the package's M).
"""

from __future__ import annotations

import numpy as np
import pyomo.environ as pyo
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.fdi import FDI, W_FDI, normalisation
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model, euler_step
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.physics.plant import Plant, dynamics, rk4_step
from quadftc_pyomo.spec.config import NMPCSettings

from .support import paper_model as pm

# a 0.4 kg vehicle: every constant differs from the paper's and Jx, Jy, Jz all differ
Q = QuadParams(m=0.4, Jx=2.3e-3, Jy=3.7e-3, Jz=5.9e-3, L=0.17, K_T=2.0e-8, b=4.3e-10,
               Omega_max=10000.0, g=9.81)  # fmt: skip
RNG = np.random.default_rng(1313)
X = np.array([0.1, -0.2, 1.0, 0.3, -0.4, 0.2, 0.25, -0.35, 0.6, 2.0, -3.0, 4.0])
"""A tumbling state: every rate non-zero, so each gyroscopic term of (3b) matters."""
SPEEDS = np.array([6100.0, 8300.0, 5200.0, 7400.0])  # [rpm], all different


def test_vehicle_is_asymmetric_and_hovers_in_range():
    assert len({Q.Jx, Q.Jy, Q.Jz}) == 3
    assert 0.5 < Q.Omega_hover / Q.Omega_max < 0.9


# ------------------------------------------------------------------ plant (1)-(5)
def test_dynamics_is_the_paper_model():
    np.testing.assert_allclose(dynamics(Q, X, SPEEDS), pm.xdot(Q, X, SPEEDS),
                               rtol=1e-12, atol=1e-12)  # fmt: skip


def test_rk4_step_and_plant_step_follow_an_independent_rk4():
    ref = pm.rk4(Q, X, SPEEDS, 1e-3)
    np.testing.assert_allclose(rk4_step(Q, X, SPEEDS, 1e-3), ref, rtol=1e-12, atol=1e-13)
    plant = Plant(Q, X, dt=1e-3)
    x = X.copy()
    for _ in range(20):
        plant.step(SPEEDS)
        x = pm.rk4(Q, x, SPEEDS, 1e-3)
    np.testing.assert_allclose(plant.x, x, rtol=1e-10, atol=1e-11)
    # the gyroscopic coupling is large enough here to tell Jx from Jy
    swapped = QuadParams(m=Q.m, Jx=Q.Jy, Jy=Q.Jx, Jz=Q.Jz, L=Q.L, K_T=Q.K_T, b=Q.b,
                         Omega_max=Q.Omega_max)  # fmt: skip
    assert np.max(np.abs(rk4_step(swapped, X, SPEEDS, 1e-3) - ref)[9:]) > 1e-3


def test_plant_saturates_at_this_vehicles_omega_max():
    plant = Plant(Q, X, dt=1e-3)
    sp = plant.step(np.array([1.5e4, -10.0, 9999.0, 1e4]))
    np.testing.assert_array_equal(sp, [Q.Omega_max, 0.0, 9999.0, Q.Omega_max])  # (8)


# ------------------------------------------------------------------ allocation (6), (20)-(26)
def test_M_and_its_inverse_are_the_geometry():
    M = pm.config_matrix(Q)
    np.testing.assert_allclose(Q.M, M, rtol=1e-14, atol=0.0)  # (6)
    np.testing.assert_allclose(Q.M_inv @ M, np.eye(4), atol=1e-9)
    np.testing.assert_allclose(Q.torque_scale,
                               np.array([Q.L * Q.K_T, Q.L * Q.K_T, Q.b]) * Q.Omega_max**2,
                               rtol=1e-14)  # fmt: skip


def test_healthy_speed_calculator_21_gives_the_asked_wrench():
    T, tau = 4.2, np.array([0.05, -0.08, 0.003])
    sq = al.healthy_speeds_sq(Q, T, tau)  # (21)
    T_back, tau_back = pm.wrench(Q, sq)
    assert T_back == pytest.approx(T, rel=1e-12)
    np.testing.assert_allclose(tau_back, tau, rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_fault_speed_calculator_23_24_and_yaw_26(i):
    fa = FaultAllocation.for_rotor(Q, i)
    oa_sq = (0.8 * Q.Omega_max) ** 2
    T, tau2 = 4.0, np.array([0.04, -0.06])
    sq = al.fault_speeds_sq(fa, T, tau2, oa_sq)
    assert sq[i - 1] == oa_sq  # (24)
    T_back, tau_back = pm.wrench(Q, sq)  # (23): the three others give T and roll/pitch
    assert T_back == pytest.approx(T, rel=1e-12)
    np.testing.assert_allclose(tau_back[:2], tau2, rtol=1e-10)
    # (26): the yaw torque that is left, from the geometry
    assert al.uncontrolled_yaw_torque(fa, T, tau2, oa_sq) == pytest.approx(tau_back[2],
                                                                            rel=1e-9)


def _in_box(sq):
    return bool(np.all(sq >= 0.0) and np.all(sq <= Q.Omega_max_sq))


def test_healthy_set_20_is_the_speed_box():
    T = 0.9 * Q.m * Q.g
    A, c = al.healthy_feasible_set(Q, T)
    inside = 0
    for tau in RNG.uniform(-1.0, 1.0, size=(400, 3)) * Q.torque_scale * 1.5:
        sq = np.linalg.solve(pm.config_matrix(Q), np.r_[T, tau])  # (21) from the geometry
        assert bool(np.all(A @ tau <= c)) == _in_box(sq)  # (20)
        inside += _in_box(sq)
    assert 40 < inside < 360  # both sides sampled


@pytest.mark.parametrize("i", [1, 4])
def test_fault_set_25_is_the_speed_box_of_the_healthy_rotors(i):
    fa = FaultAllocation.for_rotor(Q, i)
    T, oa_sq = Q.m * Q.g, (0.7 * Q.Omega_max) ** 2
    A, c = al.fault_feasible_set(Q, fa, T, oa_sq)
    M = pm.config_matrix(Q)
    others = [j for j in range(4) if j != i - 1]
    inside = 0
    for tau2 in RNG.uniform(-1.0, 1.0, size=(400, 2)) * Q.torque_scale[:2] * 0.6:
        # three healthy rotors solve T, roll, pitch with rotor i at its stuck speed (23)
        rhs = np.r_[T, tau2] - M[:3, i - 1] * oa_sq
        sq = np.linalg.solve(M[:3, others], rhs)
        assert bool(np.all(A @ tau2 <= c)) == _in_box(sq)  # (25)
        inside += _in_box(sq)
    assert 40 < inside < 360


# ------------------------------------------------------------------ FDI (30)-(34)
def test_fdi_normalisation_33_maps_the_geometry_onto_W_30():
    norm = normalisation(Q)
    np.testing.assert_allclose(norm, [1 / (Q.L * Q.K_T), 1 / (Q.L * Q.K_T), 1 / Q.b],
                               rtol=1e-14)  # fmt: skip
    np.testing.assert_allclose(norm[:, None] * pm.config_matrix(Q)[1:], W_FDI, atol=1e-9)


def _rates_after(w0, tau, dt, n=400):
    """Body rates after ``dt`` of (3b) with constant torque, fine RK4 of the paper model."""
    h, w = dt / n, np.array(w0, dtype=float)
    for _ in range(n):
        k1 = pm.body_accel(Q, w, tau)
        k2 = pm.body_accel(Q, w + 0.5 * h * k1, tau)
        k3 = pm.body_accel(Q, w + 0.5 * h * k2, tau)
        k4 = pm.body_accel(Q, w + h * k3, tau)
        w = w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return w


@pytest.mark.parametrize("dt_fdi", [1e-3, 1e-2])
@pytest.mark.parametrize("i", [2, 3])
def test_fdi_residual_is_W_i_delta_on_this_vehicle(i, dt_fdi):
    """(38)-(39) on the other airframe: J, L, K_T, b and Delta_FDI all enter."""
    ref = np.array([0.50, 0.52, 0.48, 0.51]) * Q.Omega_max_sq
    actual = ref.copy()
    actual[i - 1] += 0.2 * Q.Omega_max_sq
    w0 = np.array([0.05, -0.04, 0.02])  # slow rates: the observer error stays small
    w1 = _rates_after(w0, pm.wrench(Q, actual)[1], dt_fdi)
    out = FDI(Q, dt_fdi, beta=1e-2, omega0=w0).update(dt_fdi, w1, ref)
    expected = W_FDI[:, i - 1] * 0.2 * Q.Omega_max_sq  # (39)
    np.testing.assert_allclose(out.d, expected, atol=0.01 * out.norm_d)
    assert out.detected and out.rotor == i
    assert out.Omega_alpha_sq == pytest.approx(actual[i - 1], rel=1e-3)  # (43)


# ------------------------------------------------------------------ NMPC models (18)-(28)
SET_H = NMPCSettings(horizon=4, Q_eta=(2.0, 3.0, 0.5), Q_dtau=(0.2, 0.3, 0.05), dt=0.004)
SET_F = NMPCSettings(horizon=6, Q_eta=(2.0, 3.0), Q_dtau=(0.2, 0.3), dt=0.004)


def _hand_euler(eta, omega, tau, dt):
    """(18) as Euler steps of the independent (3a), (3b)."""
    return eta + dt * pm.euler_rates(eta, omega), omega + dt * pm.body_accel(Q, omega, tau)


def _set(m, s, name, vals):
    for a, v in enumerate(vals):
        getattr(m, name)[s, a].set_value(float(v))


def test_healthy_model_dynamics_and_set_on_this_vehicle():
    m = build_healthy_model(Q, SET_H)
    assert (len(m.Kin), len(m.K)) == (4, 5)  # N_p input stages, N_p + 1 state stages
    eta0, omega0 = np.array([0.2, -0.3, 0.5]), np.array([1.0, -2.0, 3.0])
    tau = np.array([0.05, -0.04, 0.002])
    _set(m, 1, "u", tau / Q.torque_scale)
    eta2, omega2 = _hand_euler(eta0, omega0, tau, SET_H.dt)
    _set(m, 1, "eta", eta0)
    _set(m, 1, "omega", omega0)
    _set(m, 2, "eta", eta2)
    _set(m, 2, "omega", omega2)
    for a in range(3):
        assert pyo.value(m.eta_dyn[1, a].body) == pytest.approx(0.0, abs=1e-12)  # (18a)
        assert pyo.value(m.omega_dyn[1, a].body) == pytest.approx(0.0, abs=1e-10)  # (18b)
    np.testing.assert_allclose(np.concatenate(euler_step(Q, SET_H.dt, eta0, omega0, tau)),
                               np.concatenate((eta2, omega2)), rtol=1e-12)  # fmt: skip
    m.T_r = 0.8 * Q.m * Q.g
    sq = np.linalg.solve(pm.config_matrix(Q), np.r_[pyo.value(m.T_r), tau])
    for j in range(4):
        assert pyo.value(m.torque_set[1, j].body) == pytest.approx(sq[j] / Q.Omega_max_sq,
                                                                   rel=1e-9)  # (20)


def test_healthy_model_cost_with_unequal_weights():
    m = build_healthy_model(Q, SET_H)
    eta = RNG.normal(size=(5, 3))
    u = RNG.normal(size=(4, 3))
    ref, u_prev = RNG.normal(size=3), RNG.normal(size=3)
    for a in range(3):
        m.eta_ref[a], m.u_prev[a] = ref[a], u_prev[a]
    for s in range(5):
        _set(m, s, "eta", eta[s])
    for s in range(4):
        _set(m, s, "u", u[s])
    du = np.diff(np.vstack((u_prev, u)), axis=0)
    expected = np.sum(np.array(SET_H.Q_eta) * (eta[1:] - ref) ** 2) + np.sum(
        np.array(SET_H.Q_dtau) * du**2)  # (19), D4: s = 1..N, u(-1) the previous torque
    assert pyo.value(m.cost) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_fault_model_yaw_26_and_set_25_on_this_vehicle(i):
    m = build_fault_model(Q, SET_F, i)
    assert (len(m.Kin), len(m.K)) == (6, 7)
    T, oa_sq, tau2 = 1.1 * Q.m * Q.g, (0.75 * Q.Omega_max) ** 2, np.array([0.03, -0.02])
    m.T_r, m.Omega_alpha_sq = T, oa_sq
    _set(m, 0, "u", tau2 / Q.torque_scale[:2])
    M = pm.config_matrix(Q)
    others = [j for j in range(4) if j != i - 1]
    sq = np.empty(4)
    sq[i - 1] = oa_sq
    sq[others] = np.linalg.solve(M[:3, others], np.r_[T, tau2] - M[:3, i - 1] * oa_sq)
    yaw = pm.wrench(Q, sq)[1][2]  # the yaw torque the four rotors give, (26)-(27)
    m.u_psi[0].set_value(yaw / Q.torque_scale[2])
    assert pyo.value(m.yaw_torque[0].body) == pytest.approx(0.0, abs=1e-9)
    for j, rot in enumerate(others):
        assert pyo.value(m.torque_set[0, j].body) == pytest.approx(sq[rot] / Q.Omega_max_sq,
                                                                   rel=1e-9)  # (25)
    # the yaw torque drives (18b) about z with this vehicle's Jz
    eta0, omega0 = np.array([0.1, 0.2, -0.4]), np.array([0.5, 1.5, -2.5])
    _set(m, 0, "eta", eta0)
    _set(m, 0, "omega", omega0)
    eta1, omega1 = _hand_euler(eta0, omega0, np.r_[tau2, yaw], SET_F.dt)
    _set(m, 1, "eta", eta1)
    _set(m, 1, "omega", omega1)
    for a in range(3):
        assert pyo.value(m.eta_dyn[0, a].body) == pytest.approx(0.0, abs=1e-12)
        assert pyo.value(m.omega_dyn[0, a].body) == pytest.approx(0.0, abs=1e-9)
