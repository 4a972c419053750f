"""Speed calculator (21), (23)-(24), sets (20), (25) and Proposition 1 (26)."""

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams

P = QuadParams()
RNG = np.random.default_rng(20261213)


def _random_feasible_fault_input(fa, rng):
    """Random rotor speeds in the box, with rotor i at a random alpha.

    Feasible by construction (every speed in [0, Omega_max]), so its (T, tau2) lies in
    S_i(T_r) of (25): the tests check that it does.
    """
    alpha = rng.uniform(0.3, 0.95)
    sq = rng.uniform(0.05, 0.95, size=4) * P.Omega_max_sq
    sq[fa.i - 1] = (alpha * P.Omega_max) ** 2
    u = P.M @ sq
    return u[0], u[1:3], sq[fa.i - 1], sq, u[3]


def test_healthy_speed_calculator_inverts_M():
    u = np.array([0.3, 1e-3, -2e-3, 5e-4])
    sq = al.healthy_speeds_sq(P, u[0], u[1:])
    np.testing.assert_allclose(P.M @ sq, u, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_proposition_1_for_every_rotor(i):
    """Proposition 1 with the notation (12)-(16): (23)-(24) give u-hat (14); yaw is (26)."""
    fa = FaultAllocation.for_rotor(P, i)
    for _ in range(50):
        T, tau2, oa_sq, sq_true, yaw_true = _random_feasible_fault_input(fa, RNG)
        sq = al.fault_speeds_sq(fa, T, tau2, oa_sq)
        # (24): rotor i gets its stuck speed; (23) reproduces sq of the others
        np.testing.assert_allclose(sq, sq_true, rtol=1e-9)
        u = P.M @ sq
        np.testing.assert_allclose(u[0], T, rtol=1e-12)
        np.testing.assert_allclose(u[1:3], tau2, rtol=1e-9, atol=1e-15)
        # (26), including its factor 4
        yaw = al.uncontrolled_yaw_torque(fa, T, tau2, oa_sq)
        assert yaw == pytest.approx(u[3], rel=1e-9, abs=1e-16)
        assert yaw == pytest.approx(yaw_true, rel=1e-9, abs=1e-16)
        # speeds in the box: the torques lie in (25), with a margin of the drawn speeds
        A, c = al.fault_feasible_set(P, fa, T, oa_sq)
        assert np.all(A @ tau2 <= c - 0.04 * P.Omega_max_sq)


def test_yaw_formula_without_factor_4_would_fail():
    # guards the test above: the factor matters for a non-hover stuck speed
    fa = FaultAllocation.for_rotor(P, 4)
    T, tau2, oa_sq, _, yaw_true = _random_feasible_fault_input(fa, RNG)
    wrong = fa.M4_i * oa_sq + fa.yaw_gain @ np.array([T, *tau2])
    assert abs(wrong - yaw_true) > 1e-6 * P.torque_scale[2]


def _sample_box(A, c, lo, hi, n, rng):
    pts = rng.uniform(lo, hi, size=(n, len(lo)))
    inside = np.all(pts @ A.T <= c + 1e-12, axis=1)
    return pts[inside], pts[~inside]


@pytest.mark.parametrize("T", [0.05, P.m * P.g, 0.5])
def test_healthy_set_20_maps_into_the_speed_box(T):
    A, c = al.healthy_feasible_set(P, T)
    # the set shrinks with T near 0 and T_max: sample a box of matching size
    s = P.torque_scale * 2.0 * min(T, P.T_max - T) / P.T_max
    inside, outside = _sample_box(A, c, -s, s, 4000, RNG)
    assert len(inside) > 50 and len(outside) > 50
    for tau in inside:
        sq = al.healthy_speeds_sq(P, T, tau)
        assert np.all(sq >= -1e-6) and np.all(sq <= P.Omega_max_sq * (1 + 1e-12))
    for tau in outside:
        sq = al.healthy_speeds_sq(P, T, tau)
        assert np.any(sq < 0) or np.any(sq > P.Omega_max_sq)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_fault_set_25_maps_into_the_speed_box(i):
    fa = FaultAllocation.for_rotor(P, i)
    T, oa_sq = P.m * P.g, (0.66 * P.Omega_max) ** 2
    A, c = al.fault_feasible_set(P, fa, T, oa_sq)
    s = P.torque_scale[:2]
    inside, outside = _sample_box(A, c, -s, s, 4000, RNG)
    assert len(inside) > 50 and len(outside) > 50
    for tau2 in inside:
        sq = al.fault_speeds_sq(fa, T, tau2, oa_sq)
        assert np.all(sq >= -1e-6) and np.all(sq <= P.Omega_max_sq * (1 + 1e-12))
    for tau2 in outside:
        sq = al.fault_speeds_sq(fa, T, tau2, oa_sq)
        assert np.any(sq < 0) or np.any(sq > P.Omega_max_sq)


def test_speeds_from_sq_clips_to_box():
    out = al.speeds_from_sq(P, np.array([-1.0, 0.0, P.Omega_max_sq, 2 * P.Omega_max_sq]))
    np.testing.assert_allclose(out, [0.0, 0.0, P.Omega_max, P.Omega_max])


def test_retract_returns_feasible_point_on_segment():
    A, c = al.healthy_feasible_set(P, P.m * P.g)
    centre = al.chebyshev_centre(A, c, P.torque_scale)
    assert centre.radius > 0
    far = 3.0 * P.torque_scale
    x = al.retract(A, c, far, centre.x)
    assert np.all(A @ x <= c + 1e-6)
    assert np.max(A @ x - c) > -1e-3 * np.max(np.abs(c))  # on the boundary
    inside = centre.x + 0.01 * P.torque_scale
    np.testing.assert_allclose(al.retract(A, c, inside, centre.x), inside)


def test_empty_fault_set_has_non_positive_radius():
    fa = FaultAllocation.for_rotor(P, 1)
    # thrust far above what three rotors plus one stuck at zero can give
    A, c = al.fault_feasible_set(P, fa, 0.9 * P.T_max, 0.0)
    assert al.chebyshev_centre(A, c, P.torque_scale[:2]).radius <= 0
