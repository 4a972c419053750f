"""Structure of the NMPC models (19)-(28), no solver: DOF, value() at known points.

The expected values are hand-written formulas of the paper (and the corrected
(18b) of docs/decisions.md D2), not numbers copied from a run.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pyomo.environ as pyo
import pytest
from idaes.core.util.model_statistics import degrees_of_freedom

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.casadi_compile import compile_model
from quadftc_pyomo.control.nmpc.diagnose import structural_report
from quadftc_pyomo.control.nmpc.model import (
    PITCH_BOUND,
    build_fault_model,
    build_healthy_model,
    rollout_guess,
)
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import fault_nmpc_defaults, healthy_nmpc_defaults

P = QuadParams()


@pytest.fixture(scope="module")
def healthy():
    return build_healthy_model(P, healthy_nmpc_defaults())


@pytest.fixture(scope="module", params=[1, 2, 3, 4])
def fault(request):
    return build_fault_model(P, fault_nmpc_defaults(), request.param)


def test_dof_healthy(healthy):
    assert degrees_of_freedom(healthy) == 3 * healthy.N  # torques free: 3 N_p
    healthy.u.fix()
    try:
        assert degrees_of_freedom(healthy) == 0  # square with torques fixed
    finally:
        healthy.u.unfix()


def test_dof_fault(fault):
    assert degrees_of_freedom(fault) == 2 * fault.N  # roll, pitch only: 2 N_f
    fault.u.fix()
    try:
        assert degrees_of_freedom(fault) == 0  # u_psi is fixed by (26)
    finally:
        fault.u.unfix()


def test_idaes_structure_with_torques_fixed(healthy, fault):
    for m in (healthy, fault):
        r = structural_report(m)
        assert r.dof_fixed == 0
        assert r.warnings == []  # square and structurally nonsingular
        assert r.eval_errors_bounded == []  # D13 pitch bound removes tan/cos poles
        assert len(r.eval_errors_unbounded) > 0  # ... which do exist without it
        assert not m.u[0, 0].fixed and m.eta[0, 1].ub == PITCH_BOUND  # model restored


def _hand_euler(eta, omega, tau, dt):
    """(18a) and corrected (18b), written out component by component."""
    phi, th = eta[0], eta[1]
    wx, wy, wz = omega
    Jx, Jy, Jz = P.Jx, P.Jy, P.Jz
    eta1 = np.array([
        phi + dt * (wx + np.sin(phi) * np.tan(th) * wy + np.cos(phi) * np.tan(th) * wz),
        th + dt * (np.cos(phi) * wy - np.sin(phi) * wz),
        eta[2] + dt * (np.sin(phi) * wy + np.cos(phi) * wz) / np.cos(th),
    ])  # fmt: skip
    omega1 = np.array([
        wx + dt / Jx * ((Jy - Jz) * wy * wz + tau[0]),
        wy + dt / Jy * ((Jz - Jx) * wz * wx + tau[1]),
        wz + dt / Jz * ((Jx - Jy) * wx * wy + tau[2]),
    ])  # fmt: skip
    return eta1, omega1


def _set_stage(m, s, eta, omega):
    for a in range(3):
        m.eta[s, a].set_value(float(eta[a]))
        m.omega[s, a].set_value(float(omega[a]))


def test_dynamics_residuals_are_euler_step(healthy):
    m = healthy
    eta0, omega0 = np.array([0.2, -0.3, 0.5]), np.array([1.0, -2.0, 3.0])
    u0 = np.array([0.1, -0.2, 0.3])
    for a in range(3):
        m.u[0, a].set_value(float(u0[a]))
    eta1, omega1 = _hand_euler(eta0, omega0, u0 * P.torque_scale, m.dt)
    _set_stage(m, 0, eta0, omega0)
    _set_stage(m, 1, eta1, omega1)
    for a in range(3):
        assert pyo.value(m.eta_dyn[0, a].body) == pytest.approx(0.0, abs=1e-12)  # (18a)
        assert pyo.value(m.omega_dyn[0, a].body) == pytest.approx(0.0, abs=1e-10)  # (18b)
    # the extracted (18b), omega(s+1) = J^-1(-omega x J omega + tau), is not what is built (D2)
    garbled = P.J_inv @ (-np.cross(omega0, P.J @ omega0) + u0 * P.torque_scale)
    _set_stage(m, 1, eta1, garbled)
    assert abs(pyo.value(m.omega_dyn[0, 0].body)) > 1e-3


def test_fault_yaw_torque_is_26(fault):
    m = fault
    fa = FaultAllocation.for_rotor(P, m.rotor)
    T, Oa = 0.3, (0.66 * P.Omega_max) ** 2
    tau2 = np.array([1e-3, -2e-3])
    m.T_r = T
    m.Omega_alpha_sq = Oa
    m.u[0, 0].set_value(tau2[0] / P.torque_scale[0])
    m.u[0, 1].set_value(tau2[1] / P.torque_scale[1])
    # (26) with the identity of docs/paper_reading.md: 4 M_{4,i} + M_{4,!i} Mhat_!i^-1 u_hat
    pred = 4.0 * fa.M4_i * Oa + fa.M4_not_i @ fa.M_hat_not_i_inv @ np.r_[T, tau2]
    m.u_psi[0].set_value(pred / P.torque_scale[2])
    assert pyo.value(m.yaw_torque[0].body) == pytest.approx(0.0, abs=1e-9)
    # and the yaw torque is what the four rotors of (23)-(24) really produce, (27)
    speeds_sq = al.fault_speeds_sq(fa, T, tau2, Oa)
    assert P.M[3] @ speeds_sq == pytest.approx(pred, rel=1e-9)
    # torque set (25): bodies are the healthy rotors' squared speeds / Omega_max^2
    for j, rot in enumerate(fa.healthy):
        body = pyo.value(m.torque_set[0, j].body)
        assert body == pytest.approx(speeds_sq[rot] / P.Omega_max_sq, rel=1e-9)


def test_torque_set_20_bodies(healthy):
    m = healthy
    T = P.m * P.g
    tau = np.array([2e-3, -1e-3, 5e-4])
    m.T_r = T
    for a in range(3):
        m.u[0, a].set_value(tau[a] / P.torque_scale[a])
    speeds_sq = P.M_inv @ np.r_[T, tau]  # (21)
    for j in range(4):
        lo, body, hi = m.torque_set[0, j].to_bounded_expression()
        assert (pyo.value(lo), pyo.value(hi)) == (0.0, 1.0)  # 0 <= ... <= Omega_max^2, scaled
        assert pyo.value(body) == pytest.approx(speeds_sq[j] / P.Omega_max_sq, rel=1e-9)


def test_cost_reading_D4(healthy):
    m = healthy
    N = m.N
    rng = np.random.default_rng(1)
    eta = rng.normal(size=(N + 1, 3))
    u = rng.normal(size=(N, 3))
    ref, u_prev = rng.normal(size=3), rng.normal(size=3)
    for a in range(3):
        m.eta_ref[a] = ref[a]
        m.u_prev[a] = u_prev[a]
        for s in range(N + 1):
            m.eta[s, a].set_value(eta[s, a])
        for s in range(N):
            m.u[s, a].set_value(u[s, a])
    Q, R = np.array(healthy_nmpc_defaults().Q_eta), np.array(healthy_nmpc_defaults().Q_dtau)
    du = np.diff(np.vstack((u_prev, u)), axis=0)
    expected = np.sum(Q * (eta[1:] - ref) ** 2) + np.sum(R * du**2)  # s = 1..N; u(-1) = prev
    assert pyo.value(m.cost) == pytest.approx(expected, rel=1e-12)


def test_cost_reading_literal_is_19_as_printed():
    # (19) as printed: sum_{s=0}^{N-1} state(s) + increments tau(s+1) - tau(s) in the horizon,
    # no link to the torque applied before (u_prev plays no part)
    from dataclasses import replace

    st = replace(healthy_nmpc_defaults(), cost_reading="literal")
    m = build_healthy_model(QuadParams(), st)
    N = m.N
    rng = np.random.default_rng(2)
    eta, u, ref = rng.normal(size=(N + 1, 3)), rng.normal(size=(N, 3)), rng.normal(size=3)
    for a in range(3):
        m.eta_ref[a] = ref[a]
        m.u_prev[a] = 1e3  # would dominate the cost if the first increment were kept
        for s in range(N + 1):
            m.eta[s, a].set_value(eta[s, a])
        for s in range(N):
            m.u[s, a].set_value(u[s, a])
    Q, R = np.array(st.Q_eta), np.array(st.Q_dtau)
    expected = np.sum(Q * (eta[:N] - ref) ** 2) + np.sum(R * np.diff(u, axis=0) ** 2)
    assert pyo.value(m.cost) == pytest.approx(expected, rel=1e-12)


def test_fault_cost_ignores_yaw(fault):
    m = fault
    for s in m.K:
        m.eta[s, 2].set_value(0.0)
    before = pyo.value(m.cost)
    for s in m.K:
        m.eta[s, 2].set_value(3.0)
    assert pyo.value(m.cost) == pytest.approx(before, rel=0, abs=0)


def test_compiled_nlp_matches_pyomo(healthy, fault):
    rng = np.random.default_rng(2)
    for m in (healthy, fault):
        c = compile_model(m)
        for v in c.vars:
            v.set_value(float(rng.uniform(-0.5, 0.5)))
        for q in c.params:
            q.set_value(float(rng.uniform(-0.5, 0.5)))
        F = ca.Function("F", [c.nlp["x"], c.nlp["p"]], [c.nlp["f"], c.nlp["g"]])
        f, g = F(c.x_values(), c.p_values())
        assert float(f) == pytest.approx(pyo.value(m.cost), rel=1e-12)
        body = np.array([pyo.value(k.body) for k in c.cons])
        np.testing.assert_allclose(np.array(g).ravel(), body, rtol=1e-12, atol=1e-14)
        # warm-start shift: stage s takes stage s+1, the last stage is kept
        iu = c.x_index["u"]
        np.testing.assert_array_equal(c.shift_x[iu[:-1]], iu[1:])
        np.testing.assert_array_equal(c.shift_x[iu[-1]], iu[-1])
        ie = c.g_index["eta_init"]
        np.testing.assert_array_equal(c.shift_g[ie], ie)


def test_rollout_guess_satisfies_dynamics(fault):
    m = fault
    eta0, omega0 = np.array([0.1, -0.1, 0.0]), np.array([0.5, 0.2, 3.0])
    T, Oa = P.m * P.g, (0.66 * P.Omega_max) ** 2
    m.T_r, m.Omega_alpha_sq = T, Oa
    for a in range(3):
        m.eta_meas[a], m.omega_meas[a] = eta0[a], omega0[a]
    g = rollout_guess(P, m, eta0, omega0, np.array([0.05, -0.02]), T, Oa)
    for name, arr in g.items():
        comp = getattr(m, name)
        for k in comp:
            comp[k].set_value(float(arr[k]))
    worst = max(abs(pyo.value(c.body)) for c in m.component_data_objects(pyo.Constraint)
                if c.equality)  # fmt: skip
    assert worst < 1e-9


def test_diagnose_cli_reports_ok(capsys):
    import argparse

    from quadftc_pyomo.control.nmpc.diagnose import diagnose_cli

    assert diagnose_cli(argparse.Namespace(scenario=None)) == 0
    out = capsys.readouterr().out
    assert "fault_nmpc_rotor4" in out and "PROBLEM" not in out
