"""Closed loop of Fig. 1 on shortened scenarios.

The thresholds below guard the behaviour the paper claims (detection,
isolation, estimation, tracking); they are not copied from a previous run.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.loop.simulation import Outcome, simulate
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import FaultEvent
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
P = QuadParams()


def _squared_speeds_before_the_clip(log, params=P):
    """(21) of the logged healthy-mode torques: what the NMPC's set (20) must keep in range."""
    rows = log[log["mode_rotor"] == 0]
    tau = rows[["tau_phi_r", "tau_theta_r", "tau_psi_r"]].to_numpy()
    return np.array([al.healthy_speeds_sq(params, T, t) for T, t in
                     zip(rows["T_r"].to_numpy(), tau, strict=True)])


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_scenario_runs_on_a_short_horizon(path):
    res = simulate(load_scenario(path), duration=0.2)
    assert res.outcome is Outcome.COMPLETED
    assert len(res.log) == 20
    # the torques themselves respect (20): the final clip of the references had nothing to do
    sq = _squared_speeds_before_the_clip(res.log)
    tol = 1e-6 * P.Omega_max_sq
    assert sq.min() >= -tol and sq.max() <= P.Omega_max_sq + tol


def test_nominal_run_tracks_without_false_alarm():
    res = simulate(load_scenario(ROOT / "scenarios" / "nominal.yaml"), duration=2.0)
    s = res.summary
    assert res.outcome is Outcome.COMPLETED
    assert s["detections"] == [] and s["false_alarms"] == 0
    assert s["tracking"]["rms_m"] < 0.05
    assert s["nmpc"]["healthy"]["solver_failures"] == 0


def test_stuck_rotor_is_detected_isolated_and_estimated():
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    sc = replace(sc, faults=(FaultEvent(t=0.5, rotor=2, alpha=0.62),))
    res = simulate(sc, duration=1.2)
    assert res.outcome is Outcome.COMPLETED
    (f,) = res.summary["faults"]
    assert f["detected"] and f["rotor_isolated"] == 2
    assert f["delay_s"] <= 0.02  # the paper's "two sampling periods"
    assert abs(f["alpha_estimated"] - 0.62) < 0.01
    assert res.summary["false_alarms"] == 0
    # after reconfiguration the fault NMPC runs and the yaw is given up
    assert res.summary["nmpc"]["fault"]["n"] > 0
    assert np.all(res.log.loc[res.log["t"] > 0.6, "mode_rotor"] == 2)


def test_fdi_disabled_never_reconfigures():
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    sc = replace(sc, faults=(FaultEvent(t=0.3, rotor=1, alpha=0.6),),
                 fdi=replace(sc.fdi, mode="observe"))
    res = simulate(sc, duration=0.6)
    assert res.summary["detections"] == []
    assert np.all(res.log["mode_rotor"] == 0)


def test_attitude_rate_inversion_helps_under_fast_yaw():
    # D14: rotor 1 stuck low spins the yaw fast; redoing the inversion at the
    # attitude rate must track better than the paper's 10 Hz inversion
    sc = load_scenario(ROOT / "scenarios" / "low_stuck.yaml")
    paper_run = simulate(sc)
    pos = replace(sc.controller.position, inversion="attitude")
    better_run = simulate(replace(sc, controller=replace(sc.controller, position=pos)))
    assert paper_run.outcome is Outcome.COMPLETED and better_run.outcome is Outcome.COMPLETED
    paper = paper_run.summary["tracking"]["rms_m"]
    better = better_run.summary["tracking"]["rms_m"]
    assert better < 0.5 * paper


def test_failing_solver_is_survived_and_counted():
    # IPOPT limited to one iteration: every solve fails, the safe command (D6) is
    # sent, the failures are counted, and no reference leaves [0, Omega_max]
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    ctrl = replace(sc.controller, ipopt=replace(sc.controller.ipopt, max_iter=1))
    res = simulate(replace(sc, controller=ctrl), duration=0.3)
    # every step fell back: the run reached its end but is not a run of the NMPC
    assert res.outcome is Outcome.DEGRADED
    assert "NMPC fell back on 100.0 % of the steps" in res.detail
    assert res.summary["outcome"] == "degraded"
    assert len(res.log) > 0
    assert res.summary["nmpc"]["healthy"]["solver_failures"] == len(res.log)
    assert res.log["nmpc_fallback"].all() and not res.log["nmpc_ok"].any()
    # the safe command (D6) lies in (20): no squared speed out of range before the final clip
    sq = _squared_speeds_before_the_clip(res.log)
    tol = 1e-6 * P.Omega_max_sq
    assert sq.min() >= -tol and sq.max() <= P.Omega_max_sq + tol


def test_interrupted_run_keeps_what_it_computed():
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")

    def stop_halfway(frac):
        if frac >= 0.5:
            raise KeyboardInterrupt

    res = simulate(sc, duration=0.4, progress=stop_halfway)
    assert res.outcome is Outcome.INTERRUPTED
    assert res.summary["outcome"] == "interrupted"
    assert 0 < len(res.log) < 40
