"""The safe command of D6 on its Chebyshev-centre branch: a non-empty set (25) without zero.

With rotor 4 stuck at 0.95 Omega_max and the hover thrust, zero roll/pitch torque
asks rotors 1 and 3 for a negative squared speed: zero lies outside (25) while
the set is not empty. IPOPT limited to one iteration forces the fallback, so
the torque sent is the previous one (zero) retracted towards the centre. The
checks read the squared speeds *before* the final clip of ``speeds_from_sq``,
which would otherwise hide a command outside the set.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import ControllerSettings, IpoptSettings

P = QuadParams()
T_HOVER = P.m * P.g
OA = (0.95 * P.Omega_max) ** 2  # rotor 4 stuck near full speed
FA = FaultAllocation.for_rotor(P, 4)
TOL = 1e-9 * P.Omega_max_sq  # [rpm^2]


@pytest.fixture(scope="module")
def failing():
    """A controller whose every solve fails (one IPOPT iteration)."""
    return AttitudeController(P, ControllerSettings(solver="persistent",
                                                    ipopt=IpoptSettings(max_iter=1)))


def test_the_set_is_not_empty_and_excludes_zero():
    A, c = al.fault_feasible_set(P, FA, T_HOVER, OA)
    assert al.chebyshev_centre(A, c, scale=P.torque_scale[:2]).radius > 0.0  # not empty
    assert np.any(c < 0.0)  # A @ 0 <= c fails: zero is outside (25)
    sq0 = al.fault_speeds_sq(FA, T_HOVER, np.zeros(2), OA)
    assert sq0[0] < -1e-3 * P.Omega_max_sq and sq0[2] < 0.0  # rotors 1, 3 below zero


def _check_sent(cmd, T=T_HOVER):
    A, c = al.fault_feasible_set(P, FA, T, OA)
    tau2 = cmd.tau[:2]
    assert np.all(A @ tau2 <= c + TOL)  # the torque sent lies in (25)
    sq = al.fault_speeds_sq(FA, T, tau2, OA)  # (23)-(24), before the final clip
    assert np.all(sq >= -TOL) and np.all(sq <= P.Omega_max_sq + TOL)
    # so the clip changes nothing: the rotors really produce the torque the NMPC assumed
    np.testing.assert_allclose(cmd.speeds_ref_sq, np.clip(sq, 0.0, P.Omega_max_sq),
                               rtol=1e-9, atol=TOL)  # fmt: skip
    np.testing.assert_allclose(cmd.speeds_ref_sq, sq, rtol=1e-6, atol=1e-6 * P.Omega_max_sq)
    return A, c, tau2


def test_fallback_from_zero_goes_into_the_set(failing):
    failing.reset()
    cmd = failing.fault_step(4, OA, np.zeros(3), np.zeros(3), np.zeros(2), T_HOVER)
    assert cmd.fallback and not cmd.ok and cmd.mode == "fault"
    A, c, tau2 = _check_sent(cmd)
    # retracted from 0 towards the centre: on the boundary of (25), the closest point of the
    # segment to the previous torque, not the centre itself
    assert np.max(A @ tau2 - c) > -1e-6 * P.Omega_max_sq
    centre = al.chebyshev_centre(A, c, scale=P.torque_scale[:2]).x
    assert np.linalg.norm(tau2) < np.linalg.norm(centre)
    # on the segment [0, centre]: collinear with the centre
    assert abs(tau2[0] * centre[1] - tau2[1] * centre[0]) <= 1e-9 * np.dot(centre, centre)
    assert cmd.speeds_ref[3] == pytest.approx(0.95 * P.Omega_max, rel=1e-12)  # (24)


def test_fallback_keeps_a_feasible_previous_torque(failing):
    failing.reset()
    first = failing.fault_step(4, OA, np.zeros(3), np.zeros(3), np.zeros(2), T_HOVER)
    # the previous torque is now feasible: the next fallback sends it unchanged
    again = failing.fault_step(4, OA, np.zeros(3), np.zeros(3), np.zeros(2), T_HOVER)
    assert again.fallback
    np.testing.assert_allclose(again.tau[:2], first.tau[:2], rtol=1e-12)
    _check_sent(again)


def test_fallback_from_an_infeasible_previous_torque_on_the_other_side(failing):
    # a previous torque far outside on the other side of the set, after a lower thrust
    failing.reset()
    failing._tau_prev = np.array([-0.5, 0.4, 0.0]) * P.torque_scale  # set directly: u(-1)
    cmd = failing.fault_step(4, OA, np.zeros(3), np.zeros(3), np.zeros(2), T_HOVER)
    A, c, tau2 = _check_sent(cmd)
    centre = al.chebyshev_centre(A, c, scale=P.torque_scale[:2]).x
    prev = np.array([-0.5, 0.4]) * P.torque_scale[:2]
    # on the segment [centre, prev], at the boundary
    d, e = prev - centre, tau2 - centre
    assert abs(d[0] * e[1] - d[1] * e[0]) <= 1e-9 * np.dot(d, d)
    assert 0.0 < np.dot(e, d) / np.dot(d, d) < 1.0
    assert np.max(A @ tau2 - c) > -1e-6 * P.Omega_max_sq


def test_chebyshev_centre_of_a_set_away_from_the_origin():
    # the box [-3, -1] x [-5, -1]: centre (-2, -3) in coordinates scaled by (1, 2), radius 1;
    # the centre's coordinates are free (not the LP's default x >= 0)
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    c = np.array([-1.0, 3.0, -1.0, 5.0])
    ctr = al.chebyshev_centre(A, c, scale=np.array([1.0, 2.0]))
    np.testing.assert_allclose(ctr.x, [-2.0, -3.0], atol=1e-9)
    assert ctr.radius == pytest.approx(1.0, abs=1e-9)
    plain = al.chebyshev_centre(A, c)  # unscaled: the ball of radius 1 fits, along x
    assert plain.radius == pytest.approx(1.0, abs=1e-9) and plain.x[0] == pytest.approx(-2.0)
