"""Edges of the safe-command geometry of D6 (``chebyshev_centre``, ``retract``).

Small sets worked out by hand: a box of half-width 0.1 (so slacks and rates are
below 1), a half-plane (unbounded, so some directions never leave it), and moves
along an axis (rows the move does not approach at all).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al

BOX = (np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]), np.full(4, 0.1))
HALF_PLANE = (np.array([[1.0, 1.0]]), np.array([1.0]))  # x + y <= 1


def test_retract_stops_on_the_face_it_crosses_first():
    A, c = BOX
    # from the centre towards (0.5, 0.2): x reaches 0.1 at a fifth of the way (y at a half)
    x = al.retract(A, c, np.array([0.5, 0.2]), np.zeros(2))
    np.testing.assert_allclose(x, [0.1, 0.04], rtol=1e-12)
    # from an off-centre interior point: slacks 0.15 and 0.05 along x, 0.1 along y
    x = al.retract(A, c, np.array([0.45, 0.0]), np.array([-0.05, 0.0]))
    np.testing.assert_allclose(x, [0.1, 0.0], rtol=1e-12)


def test_retract_keeps_a_feasible_point_and_needs_no_division_by_zero():
    A, c = BOX
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a zero rate on the y rows must not be divided by
        np.testing.assert_array_equal(al.retract(A, c, np.array([0.05, 0.0]), np.zeros(2)),
                                      [0.05, 0.0])  # fmt: skip
        np.testing.assert_allclose(al.retract(A, c, np.array([0.3, 0.0]), np.zeros(2)),
                                   [0.1, 0.0], rtol=1e-12)  # fmt: skip
        np.testing.assert_array_equal(al.retract(A, c, np.zeros(2), np.zeros(2)), [0.0, 0.0])


def test_retract_in_an_unbounded_set_leaves_a_point_moving_away_where_it_is():
    A, c = HALF_PLANE
    centre = np.array([0.0, 0.0])
    far = np.array([-7.0, 2.0])  # feasible, moving away from the only face
    np.testing.assert_array_equal(al.retract(A, c, far, centre), far)
    np.testing.assert_allclose(al.retract(A, c, np.array([2.0, 2.0]), centre), [0.5, 0.5])


def test_retract_of_integer_input():
    A, c = BOX
    np.testing.assert_allclose(al.retract(A, c, np.array([1, 0]), np.zeros(2)), [0.1, 0.0])


def test_chebyshev_centre_of_a_small_box():
    A, c = BOX
    ctr = al.chebyshev_centre(A, c)
    np.testing.assert_allclose(ctr.x, [0.0, 0.0], atol=1e-12)
    assert ctr.radius == pytest.approx(0.1, abs=1e-12)
    shifted = al.chebyshev_centre(A, np.array([0.3, -0.1, 0.1, 0.1]))  # x in [0.1, 0.3]
    np.testing.assert_allclose(shifted.x, [0.2, 0.0], atol=1e-12)
    assert shifted.radius == pytest.approx(0.1, abs=1e-12)


def test_chebyshev_centre_of_an_empty_set_has_a_negative_radius():
    A, c = BOX
    ctr = al.chebyshev_centre(A, np.array([-0.2, -0.2, 0.1, 0.1]))  # x <= -0.2 and x >= 0.2
    assert ctr.radius == pytest.approx(-0.2, abs=1e-12)  # the least worst violation
    assert ctr.x[0] == pytest.approx(0.0, abs=1e-12)


def test_chebyshev_centre_when_the_lp_has_no_solution():
    """An unbounded set has no largest ball: the LP fails, and the answer is marked unusable
    (radius -inf) at the origin, never None."""
    A, c = HALF_PLANE
    ctr = al.chebyshev_centre(A, c)
    assert ctr.radius == -np.inf
    assert isinstance(ctr.x, np.ndarray) and ctr.x.shape == (2,)
    np.testing.assert_array_equal(ctr.x, [0.0, 0.0])
    three = al.chebyshev_centre(np.array([[0.0, 0.0, 1.0]]), np.array([2.0]))
    assert three.radius == -np.inf and three.x.shape == (3,)
