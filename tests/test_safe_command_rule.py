"""The rule of D6 that picks where the safe command retracts to, at its edges.

Zero torque is the retraction target only when it is strictly inside the set, by
more than ``ZERO_MARGIN Omega_max^2`` on every face; at or within the margin the
target is the Chebyshev centre, taken in the controller's torque scale. The sets
are squares and a triangle worked out by hand, in rpm^2 as (20) and (25) are.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.controller import ZERO_MARGIN, AttitudeController
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import ControllerSettings, IpoptSettings

P = QuadParams()
MARGIN = ZERO_MARGIN * P.Omega_max_sq  # [rpm^2]
A_BOX = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
PREV = np.array([1.0e5, 5.0e4])  # outside every set below, beyond the face x = c_0


@pytest.fixture(scope="module")
def ctrl():
    return AttitudeController(P, ControllerSettings(solver="persistent",
                                                    ipopt=IpoptSettings(max_iter=1)))


def _square(c0):
    """The square [-1e5, c0] x [-h, h], h = (1e5 + c0) / 2: its centre (c0 - h, 0) is unique."""
    h = (1.0e5 + c0) / 2.0
    return np.array([c0, 1.0e5, h, h])


def _towards_square_centre(c0):
    """Retraction of PREV onto :func:`_square` towards its centre: it meets x = c0 first."""
    cx = (c0 - 1.0e5) / 2.0
    lam = (c0 - cx) / (PREV[0] - cx)
    return np.array([c0, lam * PREV[1]])


def test_zero_well_inside_is_the_target(ctrl):
    out = ctrl._safe(A_BOX, _square(4.0 * MARGIN), PREV, np.ones(2))
    np.testing.assert_allclose(out, PREV * (4.0 * MARGIN / PREV[0]), rtol=1e-12)  # along 0 -> PREV


@pytest.mark.parametrize("share", [0.5, 1.0])
def test_zero_within_or_at_the_margin_is_on_the_boundary(ctrl, share):
    c0 = share * MARGIN  # zero feasible, but by no more than the margin
    out = ctrl._safe(A_BOX, _square(c0), PREV, np.ones(2))
    np.testing.assert_allclose(out, _towards_square_centre(c0), rtol=1e-9)
    assert out[1] > 1.0e4  # towards zero it would have been about c0 / 2


def test_the_centre_is_taken_in_the_torque_scale(ctrl):
    # triangle x >= 0, y >= 0, x + y <= 1 (zero on its boundary): the unscaled centre is
    # (r, r) with r = 1 / (2 + sqrt 2); scaled by (1, 4), the centre moves along y
    A = np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]])
    c = np.array([0.0, 0.0, 1.0])
    prev = np.array([2.0, 2.0])
    scale = np.array([1.0, 4.0])
    scaled = al.chebyshev_centre(A, c, scale).x
    plain = al.chebyshev_centre(A, c).x
    r = 1.0 / (2.0 + np.sqrt(2.0))
    np.testing.assert_allclose(plain, [r, r], atol=1e-9)
    assert np.linalg.norm(scaled - plain) > 0.05  # the two rules differ on this set
    out = ctrl._safe(A, c, prev, scale)
    np.testing.assert_allclose(out, al.retract(A, c, prev, scaled), atol=1e-12)
    assert out.sum() == pytest.approx(1.0)  # on the face x + y = 1


def test_a_fallback_says_why_in_its_status(ctrl):
    ctrl.reset()
    T = P.m * P.g
    fa = FaultAllocation.for_rotor(P, 4)
    Oa = (0.66 * P.Omega_max) ** 2
    fault = ctrl.fault_step(4, Oa, np.array([0.3, -0.2, 0.0]), np.zeros(3), np.zeros(2), T)
    healthy = ctrl.healthy_step(np.array([0.3, -0.2, 0.0]), np.zeros(3), np.zeros(3), T)
    for cmd in (fault, healthy):
        assert cmd.fallback and isinstance(cmd.status, str) and cmd.status
        assert "iter" in cmd.status.lower() or "maximum" in cmd.status.lower(), cmd.status
    A, c = al.fault_feasible_set(P, fa, T, Oa)
    assert np.all(A @ fault.tau[:2] <= c + 1e-9 * P.Omega_max_sq)
