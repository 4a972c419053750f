"""The IPOPT solve paths (persistent, rebuild) give the same, feasible answers; every path's
info, timing split and failure report (sqp and rti in detail: tests/test_nmpc_sqp.py)."""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.factory import SOLVERS, make_solver
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model
from quadftc_pyomo.control.nmpc.registry import PATHS
from quadftc_pyomo.control.nmpc.solvers import (
    FEAS_TOL,
    NMPCSolver,
    SolveTiming,
    starts_cold,
)
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import IpoptSettings, fault_nmpc_defaults, healthy_nmpc_defaults

P = QuadParams()
IP = IpoptSettings()
TOL = 1e-6  # relative, scaled torque units (IPOPT tol is 1e-8)


def _case(rng, n_c):
    eta = rng.uniform(-0.3, 0.3, 3)
    omega = rng.uniform(-1.0, 1.0, 3)
    ref = rng.uniform(-0.2, 0.2, n_c)
    T_r = P.m * P.g * rng.uniform(0.85, 1.15)
    alpha = rng.uniform(0.6, 0.72)
    return eta, omega, ref, T_r, (alpha * P.Omega_max) ** 2


def _pair(build):
    return [make_solver(path, P, build(), IP) for path in ("persistent", "rebuild")]


def _check_feasible(m, u, T_r, Oa):
    ts = P.torque_scale
    if m.kind == "healthy":
        A, c = al.healthy_feasible_set(P, T_r)  # (20)
        tau = u * ts
    else:
        A, c = al.fault_feasible_set(P, FaultAllocation.for_rotor(P, m.rotor), T_r, Oa)  # (25)
        tau = u * ts[:2]
    assert np.all(A @ tau <= c + FEAS_TOL * P.Omega_max_sq)


def _agree(solvers, rng, n_cases):
    for _ in range(n_cases):
        n_c = len(solvers[0].model.C)
        eta, omega, ref, T_r, Oa = _case(rng, n_c)
        u_prev = np.zeros(n_c)
        res = []
        for s in solvers:
            s.reset()
            r = s.solve(eta, omega, ref, T_r, u_prev, Oa)
            assert r.ok, r.status  # converged and checked feasible
            res.append(r)
            _check_feasible(s.model, r.u, T_r, Oa)
        a, b = res[0].u, res[1].u
        assert np.all(np.abs(a - b) <= TOL * np.maximum(1.0, np.abs(a))), (a, b)
        if solvers[0].fault:
            assert res[0].u_psi == pytest.approx(res[1].u_psi, rel=TOL, abs=TOL)
        # a second, warm-started step from a slightly moved state still agrees
        eta2 = eta + 0.01
        r2 = [s.solve(eta2, omega, ref, T_r, res[0].u, Oa) for s in solvers]
        assert all(r.ok for r in r2)
        assert np.all(np.abs(r2[0].u - r2[1].u) <= 1e-5 * np.maximum(1.0, np.abs(r2[0].u)))


def test_paths_agree_healthy():
    _agree(_pair(lambda: build_healthy_model(P, healthy_nmpc_defaults())),
           np.random.default_rng(10), 3)  # fmt: skip


@pytest.mark.parametrize("rotor", [1, 2, 3, 4])
def test_paths_agree_fault(rotor):
    _agree(_pair(lambda: build_fault_model(P, fault_nmpc_defaults(), rotor)),
           np.random.default_rng(20 + rotor), 2)  # fmt: skip


@pytest.mark.parametrize(
    ("previous_key", "key", "previous_ok", "cold"),
    [
        (None, "healthy", True, True),  # first step, or after reset()
        ("healthy", "healthy", True, False),  # same model, accepted: warm
        ("healthy", 4, True, True),  # mode switch
        (4, "healthy", True, True),  # back to healthy
        (4, 2, True, True),  # another stuck rotor
        (4, 4, True, False),
        (4, 4, False, True),  # previous step failed or fell back (D6)
        ("healthy", "healthy", False, True),
    ],
)
def test_starts_cold_rule(previous_key, key, previous_ok, cold):
    assert starts_cold(previous_key, key, previous_ok) is cold


@pytest.mark.parametrize("path", PATHS)
def test_solver_info_and_timing(path):
    s = make_solver(path, P, build_healthy_model(P, healthy_nmpc_defaults()), IP)
    assert isinstance(s, NMPCSolver)
    assert s.info["path"] == path
    if path in ("sqp", "rti"):  # the QP solver is recorded in summary.json
        assert "sqpmethod" in s.info["route"] and s.info["qpsol"] in s.info["route"]
    else:
        assert "ipopt" in s.info["route"].lower() and s.info["ipopt_version"]
    r = s.solve(np.zeros(3), np.zeros(3), np.array([0.1, 0.0, 0.0]), P.m * P.g, np.zeros(3))
    assert r.ok
    t = r.timing
    assert isinstance(t, SolveTiming)
    assert min(t.update_s, t.solve_s, t.load_s) >= 0.0
    assert t.total_s == pytest.approx(t.update_s + t.solve_s + t.load_s, rel=1e-9)


def test_unconverged_solve_is_reported():
    ip1 = IpoptSettings(max_iter=1)
    for path in ("persistent", "rebuild"):
        s = make_solver(path, P, build_fault_model(P, fault_nmpc_defaults(), 4), ip1)
        r = s.solve(np.array([0.3, -0.3, 0.0]), np.array([2.0, -2.0, 5.0]), np.zeros(2),
                    P.m * P.g, np.zeros(2), (0.66 * P.Omega_max) ** 2)  # fmt: skip
        assert not r.converged and not r.ok
        assert r.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def test_unknown_path_is_refused():
    with pytest.raises(ValueError, match="solver path must be one of persistent, rebuild"):
        make_solver("ipopt", P, build_healthy_model(P, healthy_nmpc_defaults()), IP)


def test_infeasible_request_is_not_ok():
    for path in PATHS:
        s = make_solver(path, P, build_healthy_model(P, healthy_nmpc_defaults()), IP)
        r = s.solve(np.zeros(3), np.zeros(3), np.zeros(3), 1.5 * P.T_max, np.zeros(3))
        assert not r.ok


def test_every_registered_solve_path_has_a_solver_class():
    from typing import get_args

    from quadftc_pyomo.spec.config import SolverPath

    assert tuple(SOLVERS) == PATHS == get_args(SolverPath)
    with pytest.raises(ValueError, match="one of persistent, rebuild, sqp, rti"):
        make_solver("nope", P, None, IP)
