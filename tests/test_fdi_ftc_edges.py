"""Edges of the FDI, the mode switch and the public controller that no flight reaches.

Table 1 on the exact columns of (30), residuals given as a row or a column, the
messages of refused inputs (they name the input), the oracle-only entry point,
the last FDI period of a run, and the ``omega0`` a caller passes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control.fdi import FDI, W_FDI, estimate_stuck_speed_sq, isolate
from quadftc_pyomo.control.ftc import FaultTolerantController
from quadftc_pyomo.control.modes import ModeManager
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.sensors import Measurement
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()


@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_table_1_on_the_unit_columns_of_30(i):
    col = W_FDI[:, i - 1]  # entries 0 and +-1: the largest |d| is exactly 1
    assert np.max(np.abs(col)) == 1.0
    assert isolate(col) == i and isolate(-col) == i  # a stuck-low and a stuck-high rotor
    assert isolate(col.reshape(1, 3)) == i and isolate(col.reshape(3, 1)) == i
    assert isolate(col.tolist()) == i


def test_estimate_refuses_a_rotor_outside_1_to_4():
    for bad in (0, 5):
        msg = rf"^rotor index must be one of 1, 2, 3, 4, got {bad}$"
        with pytest.raises(ValueError, match=msg):
            estimate_stuck_speed_sq(bad, np.zeros(3), 1.0, P.Omega_max_sq)


def test_fdi_rate_sq_message_names_it():
    fdi = FDI(P, 1e-3, omega0=np.zeros(3), tau_m=0.02)
    with pytest.raises(ValueError, match=r"^rate_sq must be 4 finite numbers, got "):
        fdi.update(1e-3, np.zeros(3), np.full(4, P.Omega_hover**2), rate_sq=[1.0, 2.0])


def test_oracle_inform_refuses_a_rotor_outside_1_to_4():
    modes = ModeManager(P)
    with pytest.raises(ValueError, match=r"^rotor must be one of 1, 2, 3, 4, got 0$"):
        modes.inform(1.0, 0, 1.0)


def _controller(**kw):
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    return FaultTolerantController.from_scenario(sc, P, **kw)


def test_inform_fault_is_only_for_the_oracle():
    ctrl = _controller()
    with pytest.raises(RuntimeError,
                       match=r"^inform_fault\(\) is for the oracle baseline \(oracle=True\)$"):
        ctrl.inform_fault(0.5, 4, 0.66 * P.Omega_max)


def test_finish_closes_only_a_period_that_ends_at_the_last_measurement():
    from dataclasses import replace

    from quadftc_pyomo.spec.config import Rates

    sc = replace(load_scenario(ROOT / "scenarios" / "nominal.yaml"), rates=Rates(fdi_hz=200.0))
    x = None
    for steps, due in ((3, False), (5, True), (7, False), (10, True)):
        ctrl = FaultTolerantController.from_scenario(sc, P)
        x = ctrl.trajectory.initial_state() if x is None else x
        for n in range(steps):
            ctrl.step(Measurement.exact(n * 1e-3, x))
        out = ctrl.finish(Measurement.exact(steps * 1e-3, x))
        assert (out is not None) == due, steps


def test_from_scenario_passes_omega0_to_the_observer():
    """omega0 is the rate before the first measurement: a wrong one shows as a large
    observed torque (32) in the first FDI sample, the default (the first measurement) not."""
    outs = []
    for omega0 in (None, np.array([0.5, 0.0, 0.0])):
        ctrl = _controller(omega0=omega0)
        x = ctrl.trajectory.initial_state()
        out = None
        n = 0
        while out is None:
            out = ctrl.step(Measurement.exact(n * 1e-3, x)).fdi
            n += 1
        outs.append(out)
    default, wrong = outs
    assert abs(wrong.tau_p[0]) > 1.0e3 * max(abs(default.tau_p[0]), 1e-9)
    assert wrong.norm_d > 100.0 * default.norm_d
