"""Plant (1)-(5), rotor model (7)-(11), RK4 integration and the stuck fault."""

import numpy as np
import pytest

from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import Plant, dynamics, rk4_step, rotor_speeds
from quadftc_pyomo.physics.state import ETA, OMEGA, POS, VEL, make_state
from quadftc_pyomo.spec.config import FaultEvent
from quadftc_pyomo.spec.kinds import HOLD

P = QuadParams()
WMAX = P.Omega_max


# ------------------------------------------------------------ analytic identities
def test_free_fall_is_exact_parabola():
    # zero speeds: (1b) is -g e_z; RK4 integrates a quadratic exactly
    x0 = make_state(pos=[0.1, -0.2, 3.0], vel=[0.5, 0.0, 1.0])
    plant = Plant(P, x0, dt=1e-3, speeds0=np.zeros(4))
    for _ in range(1000):
        plant.step(np.zeros(4))
    t = plant.t
    assert t == pytest.approx(1.0, abs=1e-15)
    x = plant.x
    np.testing.assert_allclose(x[POS], [0.1 + 0.5 * t, -0.2, 3.0 + t - 0.5 * P.g * t**2],
                               atol=1e-12)
    np.testing.assert_allclose(x[VEL], [0.5, 0.0, 1.0 - P.g * t], atol=1e-12)
    np.testing.assert_array_equal(x[ETA], 0.0)


def test_hover_equilibrium_stays_put():
    x0 = make_state(pos=[1.0, 2.0, 3.0], eta=[0.0, 0.0, 0.8])
    assert np.allclose(dynamics(P, x0, np.full(4, P.Omega_hover)), 0.0, atol=1e-12)
    plant = Plant(P, x0)
    for _ in range(2000):
        plant.step(np.full(4, P.Omega_hover))
    np.testing.assert_allclose(plant.x, x0, atol=1e-9)


def test_dynamics_matches_matrix_form():
    # (1b)-(3b) written with matrices, at a generic state
    rng = np.random.default_rng(3)
    x = make_state(vel=rng.normal(size=3), eta=[0.3, -0.4, 2.0], omega=rng.normal(size=3))
    sp = np.array([12000.0, 15000.0, 14000.0, 17000.0])
    u = P.M @ sp**2  # (5)
    ph, th, ps = x[ETA]
    c, s = np.cos, np.sin
    R3 = np.array([c(ph) * s(th) * c(ps) + s(ph) * s(ps),
                   c(ph) * s(th) * s(ps) - s(ph) * c(ps), c(ph) * c(th)])  # (2)
    W = np.array([[1, s(ph) * np.tan(th), c(ph) * np.tan(th)],
                  [0, c(ph), -s(ph)], [0, s(ph) / c(th), c(ph) / c(th)]])  # (4)
    w = x[OMEGA]
    xd = dynamics(P, x, sp)
    np.testing.assert_allclose(xd[POS], x[VEL])
    np.testing.assert_allclose(xd[VEL], -P.g * np.array([0, 0, 1]) + R3 * u[0] / P.m)
    np.testing.assert_allclose(xd[ETA], W @ w)
    np.testing.assert_allclose(xd[OMEGA], P.J_inv @ (-np.cross(w, P.J @ w) + u[1:]))


def test_rk4_is_fourth_order_on_tumbling_motion():
    x0 = make_state(vel=[1.0, -0.5, 0.3], eta=[0.4, -0.3, 1.0], omega=[6.0, -4.0, 3.0])
    sp = np.array([13000.0, 16000.0, 15000.0, 12500.0])  # torques ~ 1e-4 N m: tumbling
    horizon = 0.16

    def run(dt):
        x = x0.copy()
        for _ in range(round(horizon / dt)):
            x = rk4_step(P, x, sp, dt)
        return x

    ref = run(1e-4)
    e1 = np.linalg.norm(run(8e-3) - ref)
    e2 = np.linalg.norm(run(4e-3) - ref)
    order = np.log2(e1 / e2)
    assert e1 > 1e-9  # the comparison is not swamped by round-off
    assert 3.7 < order < 4.3, order


# ------------------------------------------------------------ rotor model
def test_saturation_clips_to_zero_and_max():
    out = rotor_speeds(np.array([-100.0, 0.5 * WMAX, 1.2 * WMAX, WMAX]), WMAX, None, None)
    np.testing.assert_array_equal(out, [0.0, 0.5 * WMAX, WMAX, WMAX])  # (8), rotors turn one way
    plant = Plant(P, make_state())
    np.testing.assert_array_equal(plant.step(np.array([3e4, -1.0, 1e4, 2e4])),
                                  [WMAX, 0.0, 1e4, 2e4])


def test_non_finite_reference_is_an_error():
    with pytest.raises(ValueError, match="finite"):
        rotor_speeds(np.array([np.nan, 1.0, 1.0, 1.0]), WMAX, None, None)


def test_stuck_rotor_ignores_its_reference():
    plant = Plant(P, make_state())
    stuck = plant.apply_fault(FaultEvent(t=0.0, rotor=4, alpha=0.66))
    assert stuck == pytest.approx(0.66 * WMAX)  # (9)
    for ref in (0.0, 5000.0, 30000.0):
        out = plant.step(np.array([1e4, 1e4, 1e4, ref]))
        np.testing.assert_array_equal(out, [1e4, 1e4, 1e4, 0.66 * WMAX])
        np.testing.assert_array_equal(plant.speeds, out)


def test_hold_sticks_at_previous_actual_speed():
    plant = Plant(P, make_state())
    plant.step(np.array([1e4, 1.1e4, 1.2e4, 1.3e4]))
    plant.step(np.array([1e4, 1.1e4, 1.2e4, 2.5e4]))  # saturated: actual speed is WMAX
    stuck = plant.apply_fault(FaultEvent(t=plant.t, rotor=4, alpha=HOLD))
    assert stuck == WMAX
    assert plant.step(np.array([1e4, 1e4, 1e4, 1e3]))[3] == WMAX
    # before any step: the speeds0 given (default hover)
    fresh = Plant(P, make_state())
    assert fresh.apply_fault(FaultEvent(t=0.0, rotor=2, alpha=HOLD)) == P.Omega_hover


def test_new_fault_event_replaces_previous():
    plant = Plant(P, make_state())
    plant.apply_fault(FaultEvent(t=0.0, rotor=4, alpha=0.66))
    plant.step(np.full(4, 1e4))
    plant.apply_fault(FaultEvent(t=0.5, rotor=4, alpha=0.68))
    assert plant.step(np.full(4, 1e4))[3] == pytest.approx(0.68 * WMAX)
    # another rotor: rotor 4 is healthy again, rotor 1 holds its actual speed
    plant.step(np.array([1.5e4, 1e4, 1e4, 1e4]))
    plant.apply_fault(FaultEvent(t=1.0, rotor=1, alpha=HOLD))
    out = plant.step(np.array([2e3, 1e4, 1e4, 9e3]))
    np.testing.assert_array_equal(out, [1.5e4, 1e4, 1e4, 9e3])
    assert (plant.stuck_rotor, plant.stuck_speed) == (1, 1.5e4)


@pytest.mark.parametrize("event", [FaultEvent(0.0, 5, 0.5), FaultEvent(0.0, 1, 1.5),
                                   FaultEvent(0.0, 1, "stuck")])
def test_bad_fault_event_is_rejected(event):
    with pytest.raises(ValueError):
        Plant(P, make_state()).apply_fault(event)


def test_stuck_rotor_produces_its_thrust_and_torque():
    # the stuck speed enters u = M Omega^2 (11): yaw acceleration from rotor 4 alone
    plant = Plant(P, make_state())
    plant.apply_fault(FaultEvent(t=0.0, rotor=4, alpha=0.5))
    sp = plant.step(np.zeros(4))
    xd = dynamics(P, make_state(), sp)
    assert xd[11] == pytest.approx(P.b * (0.5 * WMAX) ** 2 / P.Jz)
    assert xd[9] == pytest.approx(P.L * P.K_T * (0.5 * WMAX) ** 2 / P.Jx)


def test_state_and_speeds_are_copies():
    plant = Plant(P, make_state())
    x = plant.x
    x[:] = 99.0
    s = plant.speeds
    s[:] = 0.0
    assert plant.x[0] == 0.0 and plant.speeds[0] == P.Omega_hover
