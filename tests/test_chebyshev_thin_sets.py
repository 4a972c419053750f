"""The Chebyshev centre of the sets (20) where D6 uses it: thin ones, near T_r = 0 or T_max.

There zero torque lies within ZERO_MARGIN of a face, so the safe command retracts
towards the centre; the centre must then lie in the set (radius >= 0). Found by a
cold review: before each LP row was divided by its norm, HiGHS returned a centre
with radius -0.89 outside (20) for these sets, and a ball 11 % too small at hover.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import ControllerSettings, IpoptSettings

P = QuadParams()


@pytest.mark.parametrize("share", [0.0, 1e-7, 1.0 - 1e-7, 1.0])
def test_the_centre_of_a_thin_set_lies_in_it(share):
    A, c = al.healthy_feasible_set(P, share * P.T_max)
    ctr = al.chebyshev_centre(A, c, P.torque_scale)
    assert ctr.radius >= 0.0
    assert np.all(A @ ctr.x <= c + 1e-9 * P.Omega_max_sq)
    assert np.all(np.abs(ctr.x / P.torque_scale) < 1e-6)  # the set is within 1e-7 of zero


def test_at_half_thrust_the_set_is_symmetric_and_its_centre_is_zero():
    A, c = al.healthy_feasible_set(P, 0.5 * P.T_max)  # base = Omega_max^2 / 2: c = -c mirror
    ctr = al.chebyshev_centre(A, c, P.torque_scale)
    np.testing.assert_allclose(ctr.x / P.torque_scale, 0.0, atol=1e-12)
    As = A * P.torque_scale
    nearest = np.min(c / np.linalg.norm(As, axis=1))  # distance from 0 to the nearest face
    assert ctr.radius == pytest.approx(nearest, rel=1e-12)


def test_the_safe_command_at_full_thrust_is_zero_torque():
    """At T_r = T_max the only torque in (20) is zero (every rotor at Omega_max): the safe
    command of D6 retracts any previous torque onto it."""
    ctrl = AttitudeController(P, ControllerSettings(solver="persistent",
                                                    ipopt=IpoptSettings(max_iter=1)))
    A, c = al.healthy_feasible_set(P, P.T_max)
    prev = np.array([0.3, -0.2, 0.1]) * P.torque_scale
    tau = ctrl._safe(A, c, prev, P.torque_scale)
    np.testing.assert_allclose(tau / P.torque_scale, 0.0, atol=1e-9)


def test_a_zero_row_is_a_condition_on_c_alone():
    """0 z <= c_i: no constraint when c_i >= 0, an empty set when c_i < 0 (as before the
    rows were divided by their norms)."""
    A = np.array([[1.0, 0.0], [0.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    vacuous = al.chebyshev_centre(A, np.array([1.0, 0.0, 1.0, 2.0, 2.0]))
    np.testing.assert_allclose(vacuous.x[0], 0.0, atol=1e-12)
    assert vacuous.radius == pytest.approx(1.0, abs=1e-12)
    empty = al.chebyshev_centre(A, np.array([1.0, -1.0, 1.0, 2.0, 2.0]))
    assert empty.radius == -np.inf
