"""What the public controller hands the FDI, and what it reports, checked step by step.

The controller is driven by hand with exact measurements of a made-up motion (body
rates that change every step), so each FDI input can be recomputed from the
controller's own outputs: the mean squared references of the period (D8), the first
observer difference, the block times, the lag-aware FDI of docs/real_motors.md.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control.fdi import desired_normalised_torque
from quadftc_pyomo.control.ftc import FaultTolerantController
from quadftc_pyomo.physics import state as S
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.rotor_model import RotorModel, RotorPredictor
from quadftc_pyomo.physics.sensors import Measurement
from quadftc_pyomo.spec.config import FaultEvent, Rates
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()
DT = 1e-3


def _scenario(name="nominal.yaml", **rates):
    sc = load_scenario(ROOT / "scenarios" / name)
    return replace(sc, rates=Rates(**rates)) if rates else sc


def _x(ctrl, n):
    """A state near the start with body rates that change at every step."""
    x = ctrl.trajectory.initial_state()
    x[S.INDEX["wx"]] = 0.01 * np.sin(0.7 * n)
    x[S.INDEX["wy"]] = -0.02 * np.cos(0.3 * n)
    x[S.INDEX["wz"]] = 0.005 * n
    return x


def test_each_fdi_period_gets_the_mean_squared_references_sent_over_it():
    ctrl = FaultTolerantController.from_scenario(_scenario(fdi_hz=200.0), P)
    sent, samples = [], []
    for n in range(26):
        out = ctrl.step(Measurement.exact(n * DT, _x(ctrl, n)))
        if out.fdi is not None:
            samples.append((n, out.fdi))
        sent.append(out.speeds_ref.copy())  # held over [n dt, (n + 1) dt)
    assert [n for n, _ in samples] == [5, 10, 15, 20, 25]
    for n, fdi in samples:
        mean_sq = np.mean(np.array(sent[n - 5:n]) ** 2, axis=0)  # the period (t - 5 dt, t]
        np.testing.assert_allclose(fdi.tau_d_norm, desired_normalised_torque(mean_sq),
                                   rtol=1e-13, atol=0.0)  # fmt: skip


def test_the_first_observer_difference_is_between_the_first_two_measurements():
    ctrl = FaultTolerantController.from_scenario(_scenario(), P)
    x0, x1 = _x(ctrl, 0), _x(ctrl, 1)
    assert ctrl.step(Measurement.exact(0.0, x0)).fdi is None
    out = ctrl.step(Measurement.exact(DT, x1)).fdi
    w0, w1 = S.omega(x0), S.omega(x1)
    expected = P.J @ (w1 - w0) / DT + np.cross(w1, P.J @ w1)  # (32)
    np.testing.assert_allclose(out.tau_p, expected, rtol=1e-12)


def test_a_measurement_off_the_schedule_is_refused_with_both_times():
    ctrl = FaultTolerantController.from_scenario(_scenario(), P)
    ctrl.step(Measurement.exact(0.0, _x(ctrl, 0)))
    with pytest.raises(ValueError, match=r"^measurement at t = 0\.005 s, but the controller is "
                                         r"at step 1 \(t = 0\.001 s\): call step\(\) once every "
                                         r"dt = 0\.001 s$"):  # fmt: skip
        ctrl.step(Measurement.exact(0.005, _x(ctrl, 5)))


def test_block_times_add_up_over_the_steps():
    ctrl = FaultTolerantController.from_scenario(_scenario(), P)
    seen = []
    for n in range(30):
        ctrl.step(Measurement.exact(n * DT, _x(ctrl, n)))
        seen.append(dict(ctrl.times))
    for block in ("fdi", "position", "attitude"):
        series = [s[block] for s in seen]
        assert np.all(np.diff(series) >= 0.0), block  # sums, never reset
        assert series[-1] > series[0] >= 0.0, block


def _lag_scenario(**kw):
    sc = load_scenario(ROOT / "scenarios" / "extensions" / "alpha_change_motor_lag.yaml")
    return replace(sc, **kw)


def test_the_lag_aware_fdi_assumes_the_controllers_time_constant():
    sc = _lag_scenario()
    ctrl = FaultTolerantController.from_scenario(sc, P)
    assumed = sc.controller.assumed_tau_m(sc.vehicle)
    assert assumed > 0.0 and ctrl.fdi.tau_m == assumed
    plain = FaultTolerantController.from_scenario(_scenario(), P)
    assert plain.fdi.tau_m == 0.0 and plain.rotors is None


def test_lag_aware_fdi_gets_the_mean_predicted_squared_speeds_of_its_period():
    """Lag-aware option with a 200 Hz FDI: each period's input is the mean over its 5 plant
    steps of the squared speeds a lagged rotor model predicts from the references sent."""
    sc = _lag_scenario(rates=Rates(fdi_hz=200.0), faults=())
    ctrl = FaultTolerantController.from_scenario(sc, P)
    model = RotorModel("lag", sc.controller.assumed_tau_m(sc.vehicle))
    pred = RotorPredictor(model, P.Omega_max, DT, np.full(4, P.Omega_hover))
    mean_sq, checked = [], 0
    for n in range(31):
        out = ctrl.step(Measurement.exact(n * DT, _x(ctrl, n)))
        if out.fdi is not None:
            expected = desired_normalised_torque(np.mean(mean_sq[n - 5:n], axis=0))
            np.testing.assert_allclose(out.fdi.tau_d_norm, expected, rtol=1e-12, atol=1e-6)
            checked += 1
        mean_sq.append(pred.advance(out.speeds_ref))
    assert checked == 6
    spread = np.ptp(np.array(mean_sq), axis=1)
    assert spread.max() > 1e-3 * P.Omega_max_sq  # unequal speeds: the torque is not zero


def test_lag_aware_controller_in_fault_mode_holds_the_stuck_rotor_in_its_prediction():
    sc = _lag_scenario(faults=(FaultEvent(t=0.002, rotor=3, alpha=0.6),))
    sc = replace(sc, fdi=replace(sc.fdi, mode="oracle"))
    ctrl = FaultTolerantController.from_scenario(sc, P)
    x = ctrl.trajectory.initial_state()
    for n in range(25):
        if n == 2:
            ctrl.inform_fault(n * DT, 3, 0.6 * P.Omega_max)
        out = ctrl.step(Measurement.exact(n * DT, x))
    assert ctrl.mode.rotor == 3 and out is not None
    assert ctrl.rotors.speeds[2] == pytest.approx(0.6 * P.Omega_max, rel=1e-12)


def test_an_attitude_record_holds_the_reference_and_the_latest_fdi_sample():
    ctrl = FaultTolerantController.from_scenario(_scenario(fdi_hz=500.0), P)
    latest = None
    for n in range(0, 230):
        t = n * DT
        out = ctrl.step(Measurement.exact(t, _x(ctrl, n)))
        if out.fdi is not None:
            latest = out.fdi  # the FDI runs before the attitude step of the same period
        if out.attitude is not None:
            rec = out.attitude
            t_pos = (n // 100) * 0.1  # the reference is sampled at the 10 Hz position steps
            np.testing.assert_array_equal(rec.ref.pos, ctrl.trajectory(t_pos).pos)
            assert rec.t == t and rec.fdi is latest
            assert (rec.fdi is None) == (n == 0)
