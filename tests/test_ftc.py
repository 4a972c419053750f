"""The public controller object, its schedule, the sensor, the exit check and the loop."""

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control.ftc import FaultTolerantController, Schedule
from quadftc_pyomo.control.modes import Mode
from quadftc_pyomo.loop.outcome import MAX_POS_ERROR, MAX_TILT, Outcome, exit_check
from quadftc_pyomo.loop.simulation import simulate
from quadftc_pyomo.physics import state as S
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.physics.plant import Plant
from quadftc_pyomo.physics.sensors import Measurement, Sensor
from quadftc_pyomo.spec.config import FaultEvent, NoiseSettings, Rates
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()


def _nominal():
    return load_scenario(ROOT / "scenarios" / "nominal.yaml")


def test_schedule_runs_each_block_on_its_own_integer_period():
    sch = Schedule.from_rates(Rates(plant_hz=1000.0, attitude_hz=100.0, position_hz=10.0,
                                    fdi_hz=500.0))
    n = np.arange(1000)
    assert sum(map(sch.attitude_due, n)) == 100 and sch.attitude_due(0)
    assert sum(map(sch.position_due, n)) == 10 and not sch.position_due(50)
    assert sum(map(sch.fdi_due, n)) == 499 and not sch.fdi_due(0) and sch.fdi_due(2)
    # each block at the first step of its period, from step 0 on (the attitude loop at 0
    # flies the position loop's command of that step)
    assert [k for k in n if sch.position_due(k)] == list(range(0, 1000, 100))
    assert [k for k in n if sch.attitude_due(k)] == list(range(0, 1000, 10))
    with pytest.raises(ValueError, match="not a multiple"):
        Schedule.from_rates(Rates(plant_hz=1000.0, attitude_hz=300.0))


def test_controller_outputs_follow_the_schedule():
    sc = replace(_nominal(), rates=Rates(fdi_hz=200.0))
    ctrl = FaultTolerantController.from_scenario(sc, P)
    x = ctrl.trajectory.initial_state()
    att, fdi = [], []
    for n in range(40):
        out = ctrl.step(Measurement.exact(n * 1e-3, x))
        att.append(out.attitude is not None)
        fdi.append(out.fdi is not None)
        assert out.speeds_ref.shape == (4,)
        assert np.all((out.speeds_ref >= 0) & (out.speeds_ref <= P.Omega_max))
    assert [n for n, a in enumerate(att) if a] == [0, 10, 20, 30]
    assert [n for n, f in enumerate(fdi) if f] == [5, 10, 15, 20, 25, 30, 35]
    assert ctrl.finish(Measurement.exact(0.040, x)) is not None  # the period ending at 40 ms
    assert ctrl.steps == 40


def test_controller_refuses_a_measurement_off_its_schedule():
    ctrl = FaultTolerantController.from_scenario(_nominal(), P)
    x = ctrl.trajectory.initial_state()
    ctrl.step(Measurement.exact(0.0, x))
    with pytest.raises(ValueError, match="call step\\(\\) once every dt"):
        ctrl.step(Measurement.exact(0.005, x))


def test_first_fdi_period_starts_from_the_first_measurement_by_default():
    ctrl = FaultTolerantController.from_scenario(_nominal(), P)
    x = ctrl.trajectory.initial_state()
    ctrl.step(Measurement.exact(0.0, x))
    out = ctrl.step(Measurement.exact(0.001, x)).fdi
    assert out is not None and np.all(np.isfinite(out.d))


def test_driving_the_controller_by_hand_gives_the_package_run():
    # an external loop (here over the package's own plant) reproduces simulate() exactly
    sc = replace(_nominal(), faults=(FaultEvent(t=0.3, rotor=3, alpha=0.62),))
    ref = simulate(sc, duration=0.5)
    ctrl = FaultTolerantController.from_scenario(replace(sc, duration=0.5), P)
    plant = Plant(P, ctrl.trajectory.initial_state(), dt=1e-3)
    taus = []
    for n in range(500):
        if n == 300:
            plant.apply_fault(sc.faults[0])
        out = ctrl.step(Measurement.exact(n * 1e-3, plant.x))
        if out.attitude is not None:
            taus.append(out.attitude.command.tau)
        plant.step(out.speeds_ref)
    np.testing.assert_array_equal(np.array(taus),
                                  ref.log[["tau_phi_r", "tau_theta_r", "tau_psi_r"]].to_numpy())
    assert [(e.t_detect, e.rotor) for e in ctrl.events] == [
        (e.t_detect, e.rotor) for e in ref.events]
    assert ctrl.mode.rotor == 3


def test_attitude_controller_takes_the_mode():
    ctrl = FaultTolerantController.from_scenario(_nominal(), P)
    att = ctrl.attitude
    eta, w, ref, T = np.zeros(3), np.zeros(3), np.array([0.02, -0.01, 0.3]), P.m * P.g
    healthy = att.step(Mode(), eta, w, ref, T)
    assert healthy.mode == "healthy" and healthy.ok
    oa = (0.7 * P.Omega_max) ** 2
    fault = att.step(Mode(2, oa), eta, w, ref, T)
    assert fault.mode == "fault" and fault.ok
    # yaw given up: its torque is the prediction (26) of the stuck rotor, whatever psi_r
    from quadftc_pyomo.control.allocation import uncontrolled_yaw_torque

    fa = FaultAllocation.for_rotor(P, 2)
    assert fault.tau[2] == pytest.approx(uncontrolled_yaw_torque(fa, T, fault.tau[:2], oa),
                                         rel=1e-12)
    assert fault.speeds_ref[1] == pytest.approx(0.7 * P.Omega_max, rel=1e-9)


def test_example_with_an_own_simulator_flies_the_fault():
    spec = importlib.util.spec_from_file_location("own_simulator",
                                                  ROOT / "examples" / "own_simulator.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    t, pos, ctrl = mod.fly(duration=1.6, t_fault=1.0, rotor=4, alpha=0.68)
    (ev,) = ctrl.events
    assert ev.rotor == 4 and ev.t_detect - 1.0 <= 0.02
    assert abs(ev.alpha_estimated - 0.68) < 0.01
    ref = np.array([ctrl.trajectory(ti).pos for ti in t])
    assert np.sqrt(np.mean(np.sum((pos - ref) ** 2, axis=1))) < 0.05


def test_sensor_draws_the_fdi_reading_first_and_only_what_is_due():
    x = S.make_state(omega=np.array([0.1, -0.2, 0.3]))
    m = Sensor(NoiseSettings(gyro_std=0.01, seed=7)).measure(0.0, x, fdi=True, attitude=True)
    rng = np.random.default_rng(7)
    first, second = rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3)
    np.testing.assert_array_equal(m.omega_fdi, S.omega(x) + first)
    np.testing.assert_array_equal(m.omega, S.omega(x) + second)
    quiet = Sensor(NoiseSettings(gyro_std=0.01, seed=7)).measure(0.0, x, fdi=False,
                                                                 attitude=False)
    np.testing.assert_array_equal(quiet.omega, S.omega(x))
    assert quiet.omega_fdi is None and np.array_equal(quiet.fdi_rates, quiet.omega)


@pytest.mark.parametrize("name, value", [("phi", 1.1 * MAX_TILT), ("theta", -1.1 * MAX_TILT),
                                         ("x", MAX_POS_ERROR + 0.1), ("wz", np.nan)])
def test_exit_check_stops_on_each_axis(name, value):
    x = np.zeros(12)
    assert exit_check(x, np.zeros(3)) is None
    x[S.INDEX[name]] = value
    assert exit_check(x, np.zeros(3)) is Outcome.DIVERGED
    if name != "x":  # finiteness and tilt are checked even where the position is not
        assert exit_check(x, None) is Outcome.DIVERGED
    else:
        assert exit_check(x, None) is None


def test_a_diverging_run_stops_and_keeps_its_log():
    # rotor 1 stopped and no FDI: the healthy NMPC cannot hold the attitude, the run must end
    sc = replace(_nominal(), faults=(FaultEvent(t=0.2, rotor=1, alpha=0.0),))
    sc = replace(sc, fdi=replace(sc.fdi, mode="observe"))
    res = simulate(sc, duration=3.0)
    assert res.outcome is Outcome.DIVERGED
    assert 20 < len(res.log) < 300 and res.summary["outcome"] == "diverged"
    assert res.log["t"].iloc[-1] < 3.0


def test_cached_solvers_give_the_same_run_and_are_reset_between_users():
    from quadftc_pyomo.control.nmpc import cache

    sc = replace(_nominal(), faults=(FaultEvent(t=0.3, rotor=2, alpha=0.62),))
    cache.clear()
    first = simulate(sc, duration=0.6)
    n = cache.size()
    assert n == 5  # healthy + one fault model per rotor, built once
    second = simulate(sc, duration=0.6)
    assert cache.size() == n
    cols = ["tau_phi_r", "tau_theta_r", "tau_psi_r", "Omega1_r", "Omega2_r", "d1", "norm_d"]
    np.testing.assert_array_equal(first.log[cols].to_numpy(), second.log[cols].to_numpy())
    # two live controllers interleaving on one cached solver: each use after the other's
    # starts cold (without the claim, a would warm-start from b's solution)
    a = FaultTolerantController.from_scenario(sc, P)
    b = FaultTolerantController.from_scenario(sc, P)
    solver = a.attitude._solver("healthy")
    assert solver is b.attitude._solver("healthy")
    resets = []
    real_reset = solver.reset
    solver.reset = lambda: (resets.append(1), real_reset())
    eta, w, ref = np.zeros(3), np.zeros(3), np.array([0.01, 0.0, 0.0])
    a.attitude.step(Mode(), eta, w, ref, P.m * P.g)  # first use: cold
    a.attitude.step(Mode(), eta, w, ref, P.m * P.g)  # same user, same model: warm
    b.attitude.step(Mode(), eta, w, ref, P.m * P.g)  # another user's first: cold
    a.attitude.step(Mode(), eta, w, ref, P.m * P.g)  # back to a, b used it last: cold
    assert len(resets) == 3
    del solver.reset


def test_oracle_knows_the_fault_at_its_onset():
    ctrl = FaultTolerantController.from_scenario(_nominal(), P)
    with pytest.raises(RuntimeError, match="oracle"):
        ctrl.inform_fault(0.1, 2, 0.6 * P.Omega_max)
    sc = _nominal()
    oracle = FaultTolerantController(P, sc.controller, sc.fdi, sc.rates,
                                     FaultTolerantController.from_scenario(sc, P).trajectory,
                                     oracle=True)
    x = oracle.trajectory.initial_state()
    for n in range(25):
        if n == 10:
            oracle.inform_fault(0.010, 3, 0.6 * P.Omega_max)
        out = oracle.step(Measurement.exact(n * 1e-3, x))
        if n == 10:  # an attitude step: the fault mode applies at once
            assert out.attitude.mode == Mode(3, (0.6 * P.Omega_max) ** 2)
    (ev,) = oracle.events
    assert ev.t_detect == 0.010 and ev.rotor == 3 and ev.alpha_estimated == pytest.approx(0.6)


def test_time_split_covers_the_run():
    res = simulate(_nominal(), duration=0.3)
    split = res.time_split
    assert set(split) == {"setup", "sensor", "fdi", "position", "attitude", "logging", "plant",
                          "exit"}
    assert all(v >= 0 for v in split.values())
    inside = sum(v for k, v in split.items() if k != "setup")
    assert inside <= res.wall_s and split["attitude"] >= res.log["nmpc_ms"].sum() / 1e3
