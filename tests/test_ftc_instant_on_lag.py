"""The paper's scheme on a lagged vehicle: instant rotor model, so the paper's FDI (D15 off).

``controller.rotor_model: instant`` on a vehicle with ``tau_m > 0`` gives a rotor model
that carries the vehicle's time constant; the FDI must still be the paper's (no lag
margin, ``tau_m`` 0) and the controller must not predict rotor speeds.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from quadftc_pyomo.control.ftc import FaultTolerantController
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def test_instant_model_on_a_lagged_vehicle_keeps_the_papers_fdi():
    sc = load_scenario(ROOT / "scenarios" / "extensions" / "alpha_change_motor_lag.yaml")
    sc = replace(sc, controller=replace(sc.controller, rotor_model="instant"))
    assert sc.vehicle.tau_m > 0.0
    ctrl = FaultTolerantController.from_scenario(sc, QuadParams())
    assert ctrl.fdi.tau_m == 0.0 and ctrl.rotors is None
