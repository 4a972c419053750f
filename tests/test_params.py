"""Analytic identities of the parameters and the configuration matrix (6)."""

import numpy as np
import pytest

from quadftc_pyomo.physics.params import FaultAllocation, QuadParams

P = QuadParams()


def test_M_times_inverse_is_identity():
    np.testing.assert_allclose(P.M @ P.M_inv, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(P.M_inv @ P.M, np.eye(4), atol=1e-12)


def test_hover_speeds_give_weight_and_zero_torque():
    u = P.M @ np.full(4, P.Omega_hover**2)
    assert u[0] == pytest.approx(P.m * P.g, rel=1e-12)
    np.testing.assert_allclose(u[1:], 0.0, atol=1e-15)


def test_hover_is_about_two_thirds_of_max_speed():
    # docs/paper_reading.md: Omega_hover ~ 14.7e3 rpm ~ 0.67 Omega_max (D1, rpm units)
    assert P.Omega_hover == pytest.approx(14741.4, abs=0.5)
    assert P.Omega_hover / P.Omega_max == pytest.approx(0.670, abs=1e-3)


def test_torque_scale_is_fdi_normalisation_over_omega_max_sq():
    # D3: (L K_T, L K_T, b) Omega_max^2
    expected = np.array([P.L * P.K_T, P.L * P.K_T, P.b]) * P.Omega_max**2
    np.testing.assert_allclose(P.torque_scale, expected)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_notation_12_13(i):
    """Notation (12)-(13): M-hat_i and M-hat_!i."""
    fa = FaultAllocation.for_rotor(P, i)
    np.testing.assert_array_equal(fa.M_hat_i, P.M[:3, i - 1])
    others = [j for j in range(4) if j != i - 1]
    np.testing.assert_array_equal(fa.M_hat_not_i, P.M[:3, others])
    np.testing.assert_allclose(fa.M_hat_not_i @ fa.M_hat_not_i_inv, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_yaw_coefficient_of_26_is_four_M4i(i):
    # docs/paper_reading.md: M_{4,i} - M_{4,!i} Mhat_!i^-1 Mhat_i = 4 M_{4,i} for every i
    fa = FaultAllocation.for_rotor(P, i)
    lhs = fa.M4_i - fa.M4_not_i @ fa.M_hat_not_i_inv @ fa.M_hat_i
    assert lhs == pytest.approx(4.0 * fa.M4_i, rel=1e-12)


@pytest.mark.parametrize("bad", [0, 5, -1])
def test_rotor_index_out_of_range(bad):
    with pytest.raises(ValueError, match="rotor index"):
        FaultAllocation.for_rotor(P, bad)


def test_non_positive_parameter_rejected():
    with pytest.raises(ValueError, match="QuadParams.m"):
        QuadParams(m=0.0)
