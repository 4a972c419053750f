"""The plant's public inputs: what it refuses (with which message), its edges, its types.

``Plant`` and ``rotor_speeds`` are driven by other simulators too
(docs/external_simulator.md), so a wrong input must give the message that names it,
the closed ends of its ranges must be accepted, and integer inputs must not turn
speeds into integers.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import Plant, rotor_speeds
from quadftc_pyomo.spec.config import FaultEvent
from quadftc_pyomo.spec.kinds import HOLD

P = QuadParams()
X0 = np.zeros(12)


def test_rotor_speeds_messages():
    with pytest.raises(ValueError, match=r"^expected 4 rotor speed references, got shape \(3,\)$"):
        rotor_speeds([1.0, 2.0, 3.0], P.Omega_max, None, None)
    with pytest.raises(ValueError, match=r"^rotor speed references must be finite, got "):
        rotor_speeds([1.0, np.nan, 3.0, 4.0], P.Omega_max, None, None)
    with pytest.raises(ValueError, match=r"^stuck_speed is required when stuck_rotor is given$"):
        rotor_speeds([1.0, 2.0, 3.0, 4.0], P.Omega_max, 2, None)


def test_rotor_speeds_of_integer_references_are_floats():
    out = rotor_speeds(np.array([5000, -3, 9000, 20000]), 8500, 2, 1234.5)
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, [5000.0, 1234.5, 8500.0, 8500.0])


def test_plant_refuses_bad_state_step_and_time_constant():
    with pytest.raises(ValueError, match=r"^x0 must have shape \(12,\), got \(11,\)$"):
        Plant(P, np.zeros(11))
    for dt in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match=r"^dt must be > 0, got "):
            Plant(P, X0, dt=dt)
    with pytest.raises(ValueError, match=r"^Plant tau_m must be a finite number in \[0, "):
        Plant(P, X0, tau_m=-0.01)


def test_a_new_plant_is_healthy_at_hover_speed():
    plant = Plant(P, X0)
    assert plant.stuck_rotor is None and plant.stuck_speed is None
    np.testing.assert_array_equal(plant.speeds, np.full(4, P.Omega_hover))
    assert plant.t == 0.0 and plant.tau_m == 0.0


def test_plant_with_integer_state_and_speeds_keeps_stuck_speeds_exact():
    """A lagged plant started from integer speeds stores the stuck speed unrounded."""
    plant = Plant(P, np.zeros(12, dtype=int), speeds0=np.array([5000, 5000, 5000, 5000]),
                  tau_m=0.02)  # fmt: skip
    speed = plant.apply_fault(FaultEvent(t=0.0, rotor=3, alpha=0.6789))
    assert speed == pytest.approx(0.6789 * P.Omega_max, rel=1e-15)
    assert plant.speeds[2] == speed  # not truncated to an integer
    assert plant.x.dtype == np.float64


@pytest.mark.parametrize("alpha", [0.0, 1.0])
def test_fault_at_the_ends_of_alpha(alpha):
    plant = Plant(P, X0)
    assert plant.apply_fault(FaultEvent(t=0.0, rotor=1, alpha=alpha)) == alpha * P.Omega_max
    assert plant.stuck_rotor == 1


def test_fault_messages():
    plant = Plant(P, X0)
    with pytest.raises(ValueError, match=r"^FaultEvent.rotor must be one of 1, 2, 3, 4, got 5$"):
        plant.apply_fault(FaultEvent(t=0.0, rotor=5, alpha=0.5))
    with pytest.raises(ValueError,
                       match=r"^FaultEvent.alpha must be a number in \[0, 1\] or 'hold', "
                             r"got 'half'$"):  # fmt: skip
        plant.apply_fault(FaultEvent(t=0.0, rotor=1, alpha="half"))
    for bad in (1.0 + 1e-12, -1e-12):
        with pytest.raises(ValueError, match=r"^FaultEvent.alpha must be in \[0, 1\], got "):
            plant.apply_fault(FaultEvent(t=0.0, rotor=1, alpha=bad))
    assert plant.stuck_rotor is None  # a refused event changes nothing
    assert plant.apply_fault(FaultEvent(t=0.0, rotor=2, alpha=HOLD)) == P.Omega_hover
