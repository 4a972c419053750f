"""The PD law of the FL controller with gains that differ by axis and between kp and kd.

The paper's gains are kp = kd = 4 on every axis, where a bug that swaps kp and kd,
or the axes of a gain, changes nothing; a scenario may set other gains
(``controller.position``), so the law is checked here with all six different, on
a vehicle other than the paper's.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control.position import PositionController
from quadftc_pyomo.control.trajectory import RefPoint
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.state import make_state
from quadftc_pyomo.spec.config import PositionGains

Q = QuadParams(m=0.4, Jx=2.3e-3, Jy=3.7e-3, Jz=5.9e-3, L=0.17, K_T=2.0e-8, b=4.3e-10,
               Omega_max=25000.0)  # fmt: skip
GAINS = PositionGains(kp=(2.0, 3.0, 5.0), kd=(1.5, 2.5, 3.5))


def test_virtual_acceleration_uses_each_gain_on_its_own_error():
    ctrl = PositionController(Q, GAINS)
    x = make_state(pos=[0.1, -0.2, 0.9], vel=[0.3, -0.1, 0.2], eta=[0.0, 0.0, 0.4])
    ref = RefPoint(pos=np.array([0.2, 0.1, 1.0]), vel=np.array([-0.1, 0.2, 0.0]),
                   acc=np.array([0.5, -0.2, 0.1]))  # fmt: skip
    # errors: position (0.1, 0.3, 0.1), velocity (-0.4, 0.3, -0.2)
    expected = [0.5 + 2.0 * 0.1 + 1.5 * -0.4, -0.2 + 3.0 * 0.3 + 2.5 * 0.3,
                0.1 + 5.0 * 0.1 + 3.5 * -0.2]  # fmt: skip
    np.testing.assert_allclose(ctrl.virtual_acceleration(x, ref), expected, rtol=1e-12)
    cmd = ctrl(x, ref)
    np.testing.assert_allclose(cmd.v, expected, rtol=1e-12)
    assert not cmd.saturated
    # hovering needs this vehicle's weight: m (g + v3) / (cos phi cos theta) >= m (g + v3)
    assert cmd.T >= Q.m * (Q.g + expected[2]) * (1.0 - 1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_position_error_alone_moves_only_its_axis_by_kp(axis):
    ctrl = PositionController(Q, GAINS)
    pos = np.array([0.0, 0.0, 1.0])
    ref_pos = pos.copy()
    ref_pos[axis] += 0.2
    ref = RefPoint(pos=ref_pos, vel=np.zeros(3), acc=np.zeros(3))
    v = ctrl.virtual_acceleration(make_state(pos=pos), ref)
    expected = np.zeros(3)
    expected[axis] = GAINS.kp[axis] * 0.2
    np.testing.assert_allclose(v, expected, atol=1e-15)
    ref = RefPoint(pos=pos, vel=np.eye(3)[axis] * 0.2, acc=np.zeros(3))
    v = ctrl.virtual_acceleration(make_state(pos=pos), ref)
    np.testing.assert_allclose(v, np.eye(3)[axis] * GAINS.kd[axis] * 0.2, atol=1e-15)
