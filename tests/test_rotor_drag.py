"""Rotor drag, induced inflow and rotor gyroscopics (physics/rotor_drag.py, docs/rotor_drag.md)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from quadftc_pyomo.physics.dynamics import FLOAT, NUMPY, Context, added_wrench, mixer
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import rk4_step
from quadftc_pyomo.physics.rotor_drag import (
    FORSTER_K_D,
    FORSTER_K_Z,
    ROTOR_POSITIONS,
    RPM_TO_RAD_S,
    SPIN,
    InducedInflow,
    RotorDrag,
    RotorGyro,
    forster_terms,
    reference_wrench,
    rotation_matrix,
)

P = QuadParams()
HOVER = [P.Omega_hover**2] * 4
LEVEL = (0.0, 0.0, 0.0)
OM_SUM = 4 * P.Omega_hover * RPM_TO_RAD_S  # sum_i Omega_i at hover [rad/s]


def _ctx(eta=LEVEL, omega=LEVEL, vel=LEVEL, sq=HOVER):
    return Context(eta=tuple(eta), omega=tuple(omega), vel=tuple(vel), sq_speeds=tuple(sq))


def _random_ctx(rng):
    return _ctx(rng.uniform(-1, 1, 3), rng.uniform(-40, 40, 3), rng.uniform(-5, 5, 3),
                rng.uniform(0, P.Omega_max_sq, 4))  # fmt: skip


# ------------------------------------------------------------------ layout and units
def test_rotor_positions_and_spins_reproduce_the_mixer():
    # thrust K_T s_j at r_j gives the mixer's roll and pitch torque; the reaction of the
    # rotor's drag torque, opposite to its spin, gives its yaw torque
    for j in range(4):
        sq = [float(i == j) for i in range(4)]
        T, tp, tt, ts = mixer(P, sq)
        r = np.array(ROTOR_POSITIONS[j]) * P.L
        tau = np.cross(r, [0.0, 0.0, T])
        assert tau == pytest.approx([tp, tt, 0.0], abs=1e-30)
        assert ts == pytest.approx(-SPIN[j] * P.b)
    assert SPIN == (1.0, -1.0, 1.0, -1.0)
    assert ROTOR_POSITIONS[0] == (1.0, 0.0, 0.0) and ROTOR_POSITIONS[3] == (0.0, 1.0, 0.0)


def test_rpm_conversion_and_published_coefficients():
    assert RPM_TO_RAD_S * 60.0 / (2.0 * math.pi) == pytest.approx(1.0)
    assert (FORSTER_K_D, FORSTER_K_Z) == (10.2506e-7, 7.5530e-7)
    assert RotorDrag().k_d == FORSTER_K_D and InducedInflow().k_z == FORSTER_K_Z


def test_rotation_matrix_is_orthonormal_with_the_thrust_axis_as_third_column():
    from quadftc_pyomo.physics.dynamics import thrust_axis

    eta = (0.3, -0.7, 2.1)
    R = np.array(rotation_matrix(FLOAT, eta))
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], thrust_axis(FLOAT, eta), atol=1e-15)


# ------------------------------------------------------------------ signs and symmetry
@pytest.mark.parametrize("psi", [0.0, 0.8, -2.5])
def test_a_pure_translation_gives_a_force_opposing_the_in_plane_velocity(psi):
    vel = (1.5, -0.7, 0.0)
    f, tau = added_wrench(FLOAT, P, _ctx(eta=(0.0, 0.0, psi), vel=vel), (RotorDrag(),))
    np.testing.assert_allclose(f, -FORSTER_K_D * OM_SUM * np.array(vel), rtol=1e-12, atol=1e-18)
    assert tau == pytest.approx((0.0, 0.0, 0.0), abs=1e-18)  # equal speeds: no torque


def test_the_plants_drag_follows_its_velocity_and_not_where_it_is():
    # one RK4 step of the plant with rotor drag, level at a yaw of 0.8 rad, hover speeds:
    # the in-plane velocity decays as exp(-k_d sum Omega_i h / m) at the origin and 5 m away
    drag = replace(P, terms=(RotorDrag(),))
    speeds = np.full(4, P.Omega_hover)
    v0, h = np.array([1.5, -0.7, 0.0]), 1e-3
    decay = math.exp(-FORSTER_K_D * OM_SUM * h / P.m)
    for pos in ((0.0, 0.0, 0.0), (3.0, -2.0, 3.4)):
        x = np.concatenate([pos, v0, (0.0, 0.0, 0.8), LEVEL])
        after = rk4_step(drag, x, speeds, h)
        np.testing.assert_allclose(after[3:6], v0 * decay, rtol=1e-9, atol=1e-12)
        assert 1.0 - decay > 1e-4  # the drag is seen at this step


@pytest.mark.parametrize("r", [-120.0, -3.0, 5.0, 250.0])
def test_a_pure_yaw_rate_gives_a_yaw_torque_opposing_it(r):
    # the yaw damping -k_d L^2 r sum Omega_i, and no net force (opposite rotors equal)
    sq = [1.0e8, 3.0e8, 1.0e8, 3.0e8]
    f, tau = added_wrench(FLOAT, P, _ctx(omega=(0.0, 0.0, r), sq=sq), (RotorDrag(),))
    om_sum = sum(math.sqrt(s) for s in sq) * RPM_TO_RAD_S
    assert tau[2] == pytest.approx(-FORSTER_K_D * P.L**2 * r * om_sum, rel=1e-12)
    assert tau[2] * r < 0
    assert f == pytest.approx((0.0, 0.0, 0.0), abs=1e-18)


def test_zero_rotor_speed_gives_zero_drag_and_inflow():
    rng = np.random.default_rng(3)
    for _ in range(20):
        c = _random_ctx(rng)
        c = replace(c, sq_speeds=(0.0, 0.0, 0.0, 0.0))
        f, tau = added_wrench(FLOAT, P, c, forster_terms(gyro=True))
        assert f == (0.0, 0.0, 0.0) and tau == (0.0, 0.0, 0.0)


def test_a_climb_loses_thrust_and_a_roll_rate_is_damped():
    f, tau = added_wrench(FLOAT, P, _ctx(vel=(0.0, 0.0, 2.0)), (InducedInflow(),))
    assert f == pytest.approx((0.0, 0.0, -FORSTER_K_Z * OM_SUM * 2.0), rel=1e-12)
    for p_rate, q_rate in ((3.0, 0.0), (0.0, -4.0)):
        f, tau = added_wrench(FLOAT, P, _ctx(omega=(p_rate, q_rate, 0.0)), (InducedInflow(),))
        damping = -FORSTER_K_Z * P.L**2 * OM_SUM / 2  # rotors on the axis do not damp it
        assert tau == pytest.approx((damping * p_rate, damping * q_rate, 0.0), rel=1e-12)
        assert f == pytest.approx((0.0, 0.0, 0.0), abs=1e-18)


def test_in_plane_drag_has_no_roll_or_pitch_torque_and_inflow_no_yaw_torque():
    rng = np.random.default_rng(5)
    for _ in range(20):
        c = _random_ctx(rng)
        assert RotorDrag().torque(FLOAT, P, c)[:2] == (0.0, 0.0)
        assert InducedInflow().torque(FLOAT, P, c)[2] == 0.0


# ------------------------------------------------------------------ the written-out forms
def test_the_terms_equal_the_rotor_by_rotor_sums_at_random_states():
    rng = np.random.default_rng(0)
    for _ in range(200):
        c = _random_ctx(rng)
        for terms, kxy, kz in (((RotorDrag(),), FORSTER_K_D, 0.0),
                               ((InducedInflow(),), 0.0, FORSTER_K_Z),
                               (forster_terms(), FORSTER_K_D, FORSTER_K_Z)):  # fmt: skip
            f, tau = added_wrench(FLOAT, P, c, terms)
            fr, taur = reference_wrench(FLOAT, P, c, kxy, kz)
            np.testing.assert_allclose(f, fr, rtol=1e-12, atol=1e-17)
            np.testing.assert_allclose(tau, taur, rtol=1e-12, atol=1e-19)


def test_numpy_pyomo_and_casadi_forms_agree_with_the_float_form():
    import casadi as ca
    import pyomo.environ as pyo

    from quadftc_pyomo.physics.dynamics import casadi_ops, pyomo_ops

    rng = np.random.default_rng(1)
    ctxs = [_random_ctx(rng) for _ in range(5)]
    terms = forster_terms(gyro=True)
    want = [np.concatenate(added_wrench(FLOAT, P, c, terms)) for c in ctxs]
    # numpy: all states at once, element-wise
    cols = {k: tuple(np.array([getattr(c, k)[j] for c in ctxs]) for j in range(n))
            for k, n in (("eta", 3), ("omega", 3), ("vel", 3), ("sq_speeds", 4))}
    f, tau = added_wrench(NUMPY, P, Context(**cols), terms)
    got = np.array([np.broadcast_to(v, (len(ctxs),)) for v in (*f, *tau)]).T
    np.testing.assert_allclose(got, np.array(want), rtol=1e-12, atol=1e-18)
    # Pyomo: fixed variables, the expression's value
    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(13))
    sym = Context(eta=(m.x[0], m.x[1], m.x[2]), omega=(m.x[3], m.x[4], m.x[5]),
                  vel=(m.x[6], m.x[7], m.x[8]), sq_speeds=(m.x[9], m.x[10], m.x[11], m.x[12]))
    pf, ptau = added_wrench(pyomo_ops(), P, sym, terms)
    # CasADi: an SX function of the 13 inputs
    xs = ca.SX.sym("x", 13)
    csym = Context(eta=(xs[0], xs[1], xs[2]), omega=(xs[3], xs[4], xs[5]),
                   vel=(xs[6], xs[7], xs[8]), sq_speeds=(xs[9], xs[10], xs[11], xs[12]))
    cf, ctau = added_wrench(casadi_ops(), P, csym, terms)
    fun = ca.Function("w", [xs], [ca.vertcat(*cf, *ctau)])
    for c, w in zip(ctxs, want, strict=True):
        vals = [*c.eta, *c.omega, *c.vel, *c.sq_speeds]
        for k, v in enumerate(vals):
            m.x[k].fix(float(v))
        np.testing.assert_allclose([pyo.value(e) for e in (*pf, *ptau)], w, rtol=1e-12,
                                   atol=1e-18)  # fmt: skip
        np.testing.assert_allclose(np.array(fun(vals)).ravel(), w, rtol=1e-12, atol=1e-18)


def test_needs_are_honest():
    assert RotorDrag.needs == InducedInflow.needs == {"eta", "omega", "vel", "sq_speeds"}
    assert RotorGyro.needs == {"omega", "sq_speeds"}
    # RotorGyro evaluates without eta and vel
    assert RotorGyro().torque(FLOAT, P, Context(omega=(1.0, 0.0, 0.0), sq_speeds=HOVER)) \
        == pytest.approx((0.0, 0.0, 0.0), abs=1e-30)


# ------------------------------------------------------------------ rotor gyroscopics
def test_rotor_gyro_torque_is_minus_omega_cross_the_rotor_momentum():
    J_r = 4.0e-8
    sq = [2.0e8, 1.0e8, 3.0e8, 0.5e8]
    om = [math.sqrt(s) * RPM_TO_RAD_S for s in sq]
    h = J_r * (om[0] - om[1] + om[2] - om[3])
    omega = (2.0, -3.0, 7.0)
    tau = RotorGyro(J_r=J_r).torque(FLOAT, P, Context(omega=omega, sq_speeds=sq))
    np.testing.assert_allclose(tau, -np.cross(omega, [0.0, 0.0, h]), rtol=1e-12)
    # balanced spins (the paper's hover) and a pure yaw rate give none
    assert RotorGyro(J_r=J_r).torque(FLOAT, P, Context(omega=omega, sq_speeds=HOVER)) \
        == pytest.approx((0.0, 0.0, 0.0), abs=1e-20)
    assert RotorGyro(J_r=J_r).torque(FLOAT, P, Context(omega=(0, 0, 9.0), sq_speeds=sq)) \
        == pytest.approx((0.0, 0.0, 0.0), abs=1e-20)


# ------------------------------------------------------------------ off by default
def test_the_paper_vehicle_carries_no_term_and_zero_coefficients_change_no_bit():
    assert QuadParams().terms == ()
    x = np.array([0.1, -0.2, 1.0, 0.7, -0.3, 0.2, 0.05, -0.04, 0.3, 1.5, -2.0, 30.0])
    speeds = np.array([9000.0, 16000.0, 12000.0, 17000.0])
    zero = replace(P, terms=(RotorDrag(k_d=0.0), InducedInflow(k_z=0.0), RotorGyro(J_r=0.0)))
    a, b = x, x
    for _ in range(50):
        a, b = rk4_step(P, a, speeds, 1e-3), rk4_step(zero, b, speeds, 1e-3)
    np.testing.assert_array_equal(a, b)
    drag = replace(P, terms=forster_terms())
    assert np.max(np.abs(rk4_step(drag, x, speeds, 1e-3) - rk4_step(P, x, speeds, 1e-3))) > 1e-6
