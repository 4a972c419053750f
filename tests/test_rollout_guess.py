"""The cold-start guess at its edges: the pitch guard of D13 and the default stuck speed.

The guess rolls (18) out with a constant torque; a rollout that would take the pitch
past 0.95 of the model's bound (or to a non-finite value) stops growing there, so the
start point stays inside the bounds. Below the guard it follows (18) exactly.
"""

from __future__ import annotations

import numpy as np

from quadftc_pyomo.control.nmpc.model import (
    PITCH_BOUND,
    build_fault_model,
    build_healthy_model,
    euler_step,
    rollout_guess,
)
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import fault_nmpc_defaults, healthy_nmpc_defaults

P = QuadParams()
T = P.m * P.g
GUARD = 0.95 * PITCH_BOUND


def _pitch_run(theta0, wy):
    m = build_healthy_model(P, healthy_nmpc_defaults())
    g = rollout_guess(P, m, np.array([0.0, theta0, 0.0]), np.array([0.0, wy, 0.0]),
                      np.zeros(3), T)  # fmt: skip
    return m, g


def test_a_rollout_that_would_pass_the_guard_stops_growing_there():
    m, g = _pitch_run(1.0, 40.0)  # 0.4 rad per 10 ms step: 1.0, 1.4 > guard
    theta = g["eta"][:, 1]
    assert theta[0] == 1.0 and np.all(np.abs(theta) <= GUARD)
    np.testing.assert_array_equal(theta, np.full(m.N + 1, 1.0))  # held from the first step
    np.testing.assert_array_equal(g["omega"][1:], g["omega"][:-1])


def test_below_the_guard_the_rollout_is_18():
    m, g = _pitch_run(0.5, 30.0)  # 0.5, 0.8, 1.1 (past 0.95 / PITCH_BOUND = 0.68), 1.4 held
    eta, omega = np.array([0.0, 0.5, 0.0]), np.array([0.0, 30.0, 0.0])
    for s in range(2):
        eta, omega = euler_step(P, m.dt, eta, omega, np.zeros(3))
        np.testing.assert_allclose(g["eta"][s + 1], eta, rtol=1e-12)
    assert g["eta"][2, 1] > 1.0  # beyond 0.68 rad, still below the guard
    assert g["eta"][3, 1] == g["eta"][2, 1]  # 1.4 rad would pass the guard: held
    assert np.all(np.abs(g["eta"][:, 0]) < 1e-12)  # the yaw and roll stay put here


def test_a_non_finite_step_is_held_too():
    with np.errstate(invalid="ignore", over="ignore"):
        m, g = _pitch_run(0.2, np.inf)
    np.testing.assert_array_equal(g["eta"][:, 1], np.full(m.N + 1, 0.2))


def test_the_default_stuck_speed_is_zero():
    m = build_fault_model(P, fault_nmpc_defaults(), 2)
    args = (P, m, np.zeros(3), np.zeros(3), np.array([0.01, -0.02]), T)
    a, b = rollout_guess(*args), rollout_guess(*args, 0.0)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    c = rollout_guess(*args, (0.5 * P.Omega_max) ** 2)
    assert not np.array_equal(a["u_psi"], c["u_psi"])  # it matters to the yaw torque (26)
