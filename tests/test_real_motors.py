"""Rotor dynamics: the lag, the plant with it, the lag-aware NMPC model and FDI."""

from __future__ import annotations

import math

import numpy as np
import pyomo.environ as pyo
import pytest

from quadftc_pyomo.control import fdi as F
from quadftc_pyomo.control.nmpc.casadi_compile import compile_model
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model, rollout_guess
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import Plant
from quadftc_pyomo.physics.rotor_model import (
    TAU_M_MAX,
    RotorModel,
    RotorPredictor,
    lag_speeds,
    mean_sq_speeds,
    mean_weight,
)
from quadftc_pyomo.physics.state import NX
from quadftc_pyomo.spec.config import FaultEvent, healthy_nmpc_defaults
from quadftc_pyomo.spec.kinds import HOLD

P = QuadParams()


def _fine_lag(w0, s, h, tau, n=20000):
    """Reference: the lag ODE by RK4 on a fine grid, and the mean of w^2 (trapezoid)."""
    dt, w, ws = h / n, np.array(w0, float), [np.array(w0, float) ** 2]
    for _ in range(n):
        k1 = (s - w) / tau
        k2 = (s - (w + 0.5 * dt * k1)) / tau
        k3 = (s - (w + 0.5 * dt * k2)) / tau
        k4 = (s - (w + dt * k3)) / tau
        w = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ws.append(w**2)
    ws = np.array(ws)
    return w, (0.5 * (ws[0] + ws[-1]) + ws[1:-1].sum(axis=0)) / n


def test_exact_lag_and_mean_square_match_fine_integration():
    w0 = np.array([10000.0, 20000.0, 0.0, 15000.0])
    s = np.array([20000.0, 5000.0, 22000.0, 15000.0])
    for h, tau in ((1e-3, 0.072), (0.01, 0.005), (0.01, 0.1)):
        w_ref, m_ref = _fine_lag(w0, s, h, tau)
        np.testing.assert_allclose(lag_speeds(w0, s, h, tau), w_ref, rtol=1e-9)
        np.testing.assert_allclose(mean_sq_speeds(w0, s, h, tau), m_ref, rtol=1e-6)


def test_instant_limits():
    w0, s = np.array([1.0, 2.0, 3.0, 4.0]), np.array([4.0, 3.0, 2.0, 1.0])
    np.testing.assert_array_equal(lag_speeds(w0, s, 0.01, 0.0), s)
    np.testing.assert_array_equal(mean_sq_speeds(w0, s, 0.01, 0.0), s * s)
    assert mean_weight(0.01, 1e-9) == pytest.approx(1e-7)
    assert mean_weight(0.01, 1e3) == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("bad", [-1e-3, math.nan, math.inf, TAU_M_MAX * 1.01])
def test_bad_tau_m_is_one_line_error(bad):
    with pytest.raises(ValueError, match=r"tau_m must be a finite number in \[0, 0.5\] s"):
        Plant(P, np.zeros(NX), tau_m=bad)
    with pytest.raises(ValueError, match="tau_m"):
        RotorModel("lag", bad)


def test_lag_without_positive_tau_is_refused():
    with pytest.raises(ValueError, match="positive tau_m"):
        RotorModel("lag", 0.0)
    with pytest.raises(ValueError, match="'instant' or 'lag'"):
        RotorModel("slow", 0.05)


# ------------------------------------------------------------------ plant
def _hover_state():
    return np.zeros(NX)


def test_plant_lag_approaches_reference_exactly():
    tau = 0.05
    pl = Plant(P, _hover_state(), tau_m=tau)
    w0 = pl.speeds
    ref = np.full(4, 16000.0)
    for _ in range(20):
        pl.step(ref)
    np.testing.assert_allclose(pl.speeds, ref + (w0 - ref) * math.exp(-0.02 / tau), rtol=1e-12)


def test_plant_lag_thrust_is_mean_over_step():
    # from hover, all rotors stepped up: z acceleration after one step is the mean thrust / m - g
    tau, h = 0.03, 1e-3
    pl = Plant(P, _hover_state(), dt=h, tau_m=tau)
    w0, ref = pl.speeds, np.full(4, 20000.0)
    eff = pl.step(ref)
    np.testing.assert_allclose(eff**2, mean_sq_speeds(w0, ref, h, tau), rtol=1e-12)
    vz_expected = h * (P.K_T * np.sum(eff**2) / P.m - P.g)
    assert pl.x[5] == pytest.approx(vz_expected, rel=1e-6)  # RK4 on the exact rotor path


def test_stuck_rotor_not_lagged_and_hold_takes_actual_speed_now():
    pl = Plant(P, _hover_state(), tau_m=0.072)
    for _ in range(30):
        pl.step(np.full(4, 20000.0))
    now = pl.speeds[3]
    assert P.Omega_hover < now < 20000.0
    assert pl.apply_fault(FaultEvent(0.03, 4, HOLD)) == now
    pl.step(np.zeros(4))
    assert pl.speeds[3] == now  # held, not lagged towards its reference
    pl.apply_fault(FaultEvent(0.04, 4, 0.68))
    eff = pl.step(np.zeros(4))
    assert pl.speeds[3] == eff[3] == 0.68 * P.Omega_max  # set at once, not lagged
    assert pl.speeds[0] > 0.0  # the healthy ones decay towards 0, not instantly


# ------------------------------------------------------------------ NMPC model
@pytest.fixture(scope="module")
def lag_healthy():
    return build_healthy_model(P, healthy_nmpc_defaults(), tau_m=0.05)


def test_lag_model_adds_states_not_freedom(lag_healthy):
    inst = build_healthy_model(P, healthy_nmpc_defaults())
    n_var = sum(1 for v in lag_healthy.component_data_objects(pyo.Var))
    n_con = sum(1 for c in lag_healthy.component_data_objects(pyo.Constraint))
    n_var0 = sum(1 for v in inst.component_data_objects(pyo.Var))
    n_con0 = sum(1 for c in inst.component_data_objects(pyo.Constraint))
    N = lag_healthy.N
    assert n_var - n_var0 == 3 * (N + 1) and n_con - n_con0 == 3 * (N + 1)
    assert not hasattr(inst, "u_act")  # the paper's model is untouched


def test_lag_model_residuals_are_exact_discretisation(lag_healthy):
    m = lag_healthy
    a, c = math.exp(-m.dt / m.tau_m), mean_weight(m.dt, m.tau_m)
    m.u_act[0, 0].set_value(0.2)
    m.u[0, 0].set_value(-0.1)
    m.u_act[1, 0].set_value(a * 0.2 + (1 - a) * -0.1)
    assert pyo.value(m.u_act_dyn[0, 0].body) == pytest.approx(0.0, abs=1e-15)
    for k in range(3):
        m.omega[0, k].set_value(0.0)
        m.omega[1, k].set_value(0.0)
    acting = c * 0.2 + (1 - c) * -0.1  # mean torque over the stage drives (18b)
    expected = -m.dt / P.Jx * P.torque_scale[0] * acting
    assert pyo.value(m.omega_dyn[0, 0].body) == pytest.approx(expected, rel=1e-12)


def test_lag_fault_model_compiles_and_guess_is_consistent():
    from quadftc_pyomo.spec.config import fault_nmpc_defaults

    m = build_fault_model(P, fault_nmpc_defaults(), 4, tau_m=0.072)
    c = compile_model(m)
    assert "u_act0" in c.p_index and c.x_index["u_act"].shape == (m.N + 1, 3)
    for a, v in enumerate((0.1, -0.05, 0.02)):
        m.u_act0[a] = v
    g = rollout_guess(P, m, np.zeros(3), np.zeros(3), np.array([0.01, 0.0]),
                      P.m * P.g, (0.66 * P.Omega_max) ** 2)  # fmt: skip
    for name, arr in g.items():
        comp = getattr(m, name)
        for k in comp:
            comp[k].set_value(float(arr[k]))
    worst = max(abs(pyo.value(con.body)) for comp in (m.u_act_dyn, m.u_act_init, m.omega_dyn)
                for con in comp.values())  # fmt: skip
    assert worst < 1e-12


def test_the_lag_solver_turns_towards_the_reference_from_the_actual_torques_it_is_given():
    from quadftc_pyomo.control.nmpc.lag import lag_solver
    from quadftc_pyomo.spec.config import IpoptSettings

    s = lag_solver("persistent", P, healthy_nmpc_defaults(), IpoptSettings(), "healthy", 0.05)
    z, T = np.zeros(3), P.m * P.g
    roll = np.array([0.1, 0.0, 0.0])
    up = s.solve(z, z, roll, T, z, 0.0, u_act0=z)  # level, asked to roll right
    back = s.solve(roll, z, z, T, z, 0.0, u_act0=z)  # rolled, asked to level
    assert up.converged and back.converged
    assert up.u[0] > 0.05 and back.u[0] < -0.05  # towards eta_ref, not away from it
    np.testing.assert_allclose(up.u, -back.u, atol=1e-6)
    # the torque already under way (u_act0) changes what is asked for next
    ahead = s.solve(z, z, roll, T, z, 0.0, u_act0=np.array([0.5, 0.0, 0.0]))
    assert ahead.converged and abs(ahead.u[0] - up.u[0]) > 0.05


# ------------------------------------------------------------------ predictor and FDI
def test_predictor_holds_the_stuck_rotor_and_tracks_rate():
    pr = RotorPredictor(RotorModel("lag", 0.05), P.Omega_max, 1e-3, np.full(4, 15000.0))
    mean_sq = pr.advance(np.full(4, 18000.0))
    np.testing.assert_allclose(mean_sq, mean_sq_speeds(np.full(4, 15000.0), np.full(4, 18000.0),
                                                       1e-3, 0.05))  # fmt: skip
    assert np.all(pr.rate_sq > 0)
    pr.hold(2, 12000.0)
    pr.advance(np.array([18000.0, 12000.0, 18000.0, 18000.0]))
    assert pr.speeds[1] == 12000.0


def test_hold_sets_the_named_rotor_at_once_and_only_it():
    speeds0 = np.array([15000.0, 16000.0, 17000.0, 18000.0])
    for rotor in (1, 2, 3, 4):  # 1-based, every one
        pr = RotorPredictor(RotorModel("lag", 0.05), P.Omega_max, 1e-3, speeds0)
        pr.hold(rotor, 9000.0)
        want = speeds0.copy()
        want[rotor - 1] = 9000.0
        np.testing.assert_array_equal(pr.speeds, want)  # before any advance
        assert pr.stuck == rotor
    pr.hold(4, 2.0 * P.Omega_max)  # clipped to the rotor's range
    assert pr.speeds[3] == P.Omega_max
    pr.hold(None)
    assert pr.stuck is None and pr.speeds[3] == P.Omega_max  # released, speed kept


def test_lag_fdi_margin_zero_at_rest_and_follows_the_rate():
    fd = F.FDI(P, 1e-3, tau_m=0.05, omega0=np.zeros(3))
    out = fd.update(1e-3, np.zeros(3), np.full(4, P.Omega_hover**2), np.zeros(4))
    assert not out.detected and fd._envelope == 0.0
    r = np.array([1e9, -1e9, 0.0, 0.0])
    fd.update(2e-3, np.zeros(3), np.full(4, P.Omega_hover**2), r)
    e = np.linalg.norm(F.W_FDI @ r) * (1 - math.exp(-1e-3 / 0.1))  # slowest lag 2 tau_m-hat
    assert fd._envelope == pytest.approx(e)
    assert F.lag_margin(0.05, e) == pytest.approx(0.05 * e)
