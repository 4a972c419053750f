"""Times and steps against the settings and the paper: FDI sample stamps (D8), Delta_FDI in
the observer (32) inside the loop, and the NMPC's prediction step and horizons (Table 2).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pyomo.environ as pyo
import pytest

from quadftc_pyomo.control.ftc import FaultTolerantController
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model
from quadftc_pyomo.loop.simulation import Outcome, simulate
from quadftc_pyomo.paper import ATTITUDE_PERIOD_S
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.sensors import Measurement
from quadftc_pyomo.spec.config import FaultEvent, Rates
from quadftc_pyomo.spec.scenario import load_scenario

from .support import paper_model as pm

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()
N_P, N_F = 5, 8  # Table 2: prediction horizons healthy and under fault


def _nominal():
    return load_scenario(ROOT / "scenarios" / "nominal.yaml")


# ------------------------------------------------------------------ FDI stamps (D8)
@pytest.mark.parametrize("fdi_hz, k", [(1000.0, 1), (100.0, 10)])
def test_fdi_sample_is_stamped_at_the_end_of_its_period(fdi_hz, k):
    sc = replace(_nominal(), rates=Rates(fdi_hz=fdi_hz))
    ctrl = FaultTolerantController.from_scenario(sc, P)
    x = ctrl.trajectory.initial_state()
    stamps = []
    for n in range(35):
        out = ctrl.step(Measurement.exact(n * 1e-3, x))
        if out.fdi is not None:
            stamps.append((n, out.fdi.t))
    assert [n for n, _ in stamps] == list(range(k, 35, k))
    for n, t in stamps:
        assert t == pytest.approx(n * 1e-3, abs=1e-12)  # the measurement closing the period


@pytest.mark.parametrize("fdi_hz", [1000.0, 100.0])
def test_detection_is_stamped_at_the_first_period_end_after_the_fault(fdi_hz):
    # the fault at 0.3 s is in the period (0.3 - Delta, 0.3 + Delta]: its sample closes at
    # 0.3 s + Delta_FDI, the residual over the references sent on [0.3, 0.3 + Delta)
    sc = replace(_nominal(), rates=Rates(fdi_hz=fdi_hz),
                 faults=(FaultEvent(t=0.3, rotor=3, alpha=0.5),))  # fmt: skip
    res = simulate(sc, duration=0.38)
    assert res.outcome is Outcome.COMPLETED
    (ev,) = res.events
    assert ev.t_detect == pytest.approx(0.3 + 1.0 / fdi_hz, abs=1e-9)
    assert ev.rotor == 3 and ev.case == "2a"
    assert ev.alpha_estimated == pytest.approx(0.5, abs=0.01)  # (43), observer at this Delta
    fdi = res.fdi_log
    assert fdi["t"].iloc[0] == pytest.approx(1.0 / fdi_hz)  # first period ends, not starts
    # before the fault the observer (32), divided by this Delta_FDI, sees no residual
    before = fdi.loc[fdi["t"] <= 0.3, "norm_d"]
    assert before.max() < 0.2 * np.sqrt(2.0) * sc.fdi.beta * P.Omega_max_sq


# ------------------------------------------------------------------ NMPC steps (Table 2)
def test_scenario_settings_are_table_2():
    ctl = _nominal().controller
    assert (ctl.healthy.horizon, ctl.fault.horizon) == (N_P, N_F)
    assert ctl.healthy.dt == ctl.fault.dt == ATTITUDE_PERIOD_S == 0.01


def test_controller_models_have_the_paper_horizons_and_step():
    ctrl = FaultTolerantController.from_scenario(_nominal(), P)
    # the models the attitude controller solves (its solver cache, by key)
    for key, n in (("healthy", N_P), (1, N_F), (4, N_F)):
        m = ctrl.attitude._solver(key).model
        assert (len(m.Kin), len(m.K), m.dt) == (n, n + 1, 0.01)
        assert len(m.eta_dyn) == len(m.omega_dyn) == 3 * n  # one Euler step per stage
        assert len(m.torque_set) == n * (4 if key == "healthy" else 3)


@pytest.mark.parametrize("kind", ["healthy", "fault"])
def test_every_stage_is_one_euler_step_of_the_papers_dt(kind):
    sc = _nominal().controller
    m = (build_healthy_model(P, sc.healthy) if kind == "healthy"
         else build_fault_model(P, sc.fault, 2))  # fmt: skip
    n = N_P if kind == "healthy" else N_F
    rng = np.random.default_rng(5)
    eta = np.array([0.1, -0.2, 0.3])
    omega = np.array([1.0, -0.5, 2.0])
    for s in range(n + 1):
        for a in range(3):
            m.eta[s, a].set_value(float(eta[a]))
            m.omega[s, a].set_value(float(omega[a]))
        if s == n:
            break
        tau = rng.normal(size=3) * 0.2 * P.torque_scale
        for a in m.C:
            m.u[s, a].set_value(float(tau[a] / P.torque_scale[a]))
        if kind == "fault":
            m.u_psi[s].set_value(float(tau[2] / P.torque_scale[2]))
        eta_n = eta + 0.01 * pm.euler_rates(eta, omega)  # (18a), Delta t = 0.01 s
        omega_n = omega + 0.01 * pm.body_accel(P, omega, tau)  # (18b)
        for a in range(3):
            m.eta[s + 1, a].set_value(float(eta_n[a]))
            m.omega[s + 1, a].set_value(float(omega_n[a]))
            assert pyo.value(m.eta_dyn[s, a].body) == pytest.approx(0.0, abs=1e-12)
            assert pyo.value(m.omega_dyn[s, a].body) == pytest.approx(0.0, abs=1e-9)
        eta, omega = eta_n, omega_n
