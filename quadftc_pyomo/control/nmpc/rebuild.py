"""The ``rebuild`` solve path (the paper's way): Pyomo NL writer + IPOPT every step.

A step writes the mutable Params and the shifted previous solution into the
Pyomo model, writes it through Pyomo's NL writer and solves it with IPOPT:
the ``ipopt`` executable through ``SolverFactory`` if one is found, otherwise
casadi's IPOPT on the same NL file read by ``casadi.NlpBuilder.import_nl``.
The solution is loaded into the Pyomo Vars. Shared types and checks:
:mod:`.solvers`.
"""

from __future__ import annotations

import os
import tempfile
import time

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ...physics.params import QuadParams
from ...spec.config import IpoptSettings
from .solvers import (
    ACCEPTED,
    FEAS_TOL,
    SolverBase,
    SolveResult,
    SolveTiming,
    bound_violation,
    casadi_ipopt_info,
    ipopt_options,
)


def _dotted(version) -> str:
    """``(3, 14, 19, 0)`` -> ``"3.14.19"``; anything else as text."""
    if isinstance(version, tuple) and version and all(isinstance(v, int) for v in version):
        parts = list(version)
        while len(parts) > 3 and parts[-1] == 0:
            parts.pop()
        return ".".join(map(str, parts))
    return str(version)


class RebuildSolver(SolverBase):
    """Pyomo NL writer + IPOPT every step (the paper's way)."""

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        self._exe = pyo.SolverFactory("ipopt")
        self.use_exe = bool(self._exe.available(exception_flag=False))
        self._tmp = tempfile.TemporaryDirectory(prefix="quadftc_nl_")
        self._nl = os.path.join(self._tmp.name, "nmpc.nl")
        self._has_warm = False
        stage = {id(model.K), id(model.Kin)}
        self._stage_vars = [
            v for v in model.component_objects(pyo.Var)
            if id(next(iter(v.index_set().subsets()))) in stage
        ]  # fmt: skip
        if self.use_exe:
            exe = self._exe.executable()
            self.info = {"path": "rebuild", "route": "Pyomo SolverFactory('ipopt') executable",
                         "ipopt_path": str(exe), "ipopt_version": _dotted(self._exe.version())}
        else:
            self.info = {"path": "rebuild",
                         "route": "Pyomo NL writer + casadi.NlpBuilder.import_nl + "
                                  "casadi.nlpsol(ipopt)", **casadi_ipopt_info()}  # fmt: skip

    def reset(self) -> None:
        """Forget the warm start; the next solve starts from a rollout guess."""
        self._has_warm = False

    def _set_params(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq) -> None:
        m = self.model
        for a in m.A:
            m.eta_meas[a] = float(eta[a])
            m.omega_meas[a] = float(omega[a])
        for c in m.C:
            m.eta_ref[c] = float(eta_ref[c])
            m.u_prev[c] = float(u_prev[c])
        m.T_r = float(T_r)
        if self.fault:
            m.Omega_alpha_sq = float(Omega_alpha_sq)

    def _set_guess(self, eta, omega, u_prev, T_r, Omega_alpha_sq) -> None:
        m = self.model
        if self._has_warm:  # shift the previous solution one stage, last kept
            for comp in self._stage_vars:
                keys = sorted(comp.keys(), key=lambda k: k if isinstance(k, tuple) else (k,))
                for k in keys:
                    t = k if isinstance(k, tuple) else (k,)
                    nxt = (t[0] + 1,) + t[1:]
                    src = nxt if len(t) > 1 else nxt[0]
                    if src in comp:
                        comp[k].set_value(comp[src].value, skip_validation=True)
            for a in m.A:
                m.eta[0, a].set_value(float(eta[a]), skip_validation=True)
                m.omega[0, a].set_value(float(omega[a]), skip_validation=True)
            return
        guess = self._guess(eta, omega, u_prev, T_r, Omega_alpha_sq)
        for name, arr in guess.items():
            comp = getattr(m, name)
            for k in comp:
                comp[k].set_value(float(arr[k]), skip_validation=True)

    def solve(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq=0.0) -> SolveResult:
        """One NMPC step; see :class:`SolveResult`. Arguments in scaled torque units."""
        t0 = time.perf_counter()
        self._set_params(eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq)
        self._set_guess(eta, omega, u_prev, T_r, Omega_alpha_sq)
        if self.use_exe:
            converged, status, iters, viol, times = self._solve_exe(t0)
        else:
            converged, status, iters, viol, times = self._solve_casadi(t0)
        t1, t2 = times
        m = self.model
        self._has_warm = converged and viol <= FEAS_TOL
        u = np.array([m.u[0, c].value for c in m.C], dtype=float)
        u_psi = float(m.u_psi[0].value) if self.fault else None
        t3 = time.perf_counter()
        return SolveResult(converged, status, iters, u, u_psi, viol,
                           SolveTiming(t1 - t0, t2 - t1, t3 - t2, t3 - t0))  # fmt: skip

    def _solve_casadi(self, t0: float):
        from pyomo.repn.plugins.nl_writer import NLWriter

        with open(self._nl, "w") as ostream:
            info = NLWriter().write(
                self.model, ostream, symbolic_solver_labels=False, linear_presolve=False,
                scale_model=False, export_defined_variables=False,
                skip_trivial_constraints=False,
            )  # fmt: skip
        t1 = time.perf_counter()
        nl = ca.NlpBuilder()
        nl.import_nl(self._nl, {})
        nlp = {"x": ca.vertcat(*nl.x), "f": nl.f, "g": ca.vertcat(*nl.g)}
        opts = {"ipopt": ipopt_options(self.ipopt, warm=False), "print_time": False,
                "error_on_fail": False}  # fmt: skip
        solver = ca.nlpsol("nmpc_rebuild", "ipopt", nlp, opts)
        lbx, ubx = np.array(nl.x_lb, float), np.array(nl.x_ub, float)
        lbg, ubg = np.array(nl.g_lb, float), np.array(nl.g_ub, float)
        sol = solver(x0=nl.x_init, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = solver.stats()
        t2 = time.perf_counter()
        status = stats["return_status"]
        converged = status in ACCEPTED
        x = sol["x"].full().ravel()
        g = sol["g"].full().ravel()
        for v, val in zip(info.variables, x, strict=True):  # NL writer's column order
            v.set_value(float(val), skip_validation=True)
        viol = bound_violation(g, lbg, ubg, x, lbx, ubx) if converged else np.inf
        return converged, status, int(stats["iter_count"]), viol, (t1, t2)

    def _solve_exe(self, t0: float):
        from pyomo.opt import TerminationCondition as TC

        t1 = time.perf_counter()
        # no warmstart=: the NL file carries the Vars' values as the initial point, and
        # Pyomo's IPOPT plugin passes unknown keywords on to the NL writer, which rejects them
        res = self._exe.solve(
            self.model, load_solutions=False, tee=False,
            options=ipopt_options(self.ipopt, warm=False),
        )  # fmt: skip
        t2 = time.perf_counter()
        tc = res.solver.termination_condition
        converged = tc in (TC.optimal, TC.locallyOptimal)
        status = str(tc)
        if converged:
            self.model.solutions.load_from(res)
        viol = self._pyomo_violation() if converged else np.inf
        iters = int(getattr(res.solver, "iterations", -1) or -1)
        return converged, status, iters, viol, (t1, t2)

    def _pyomo_violation(self) -> float:
        worst = 0.0
        for c in self.model.component_data_objects(pyo.Constraint, active=True):
            body = pyo.value(c.body)
            if c.lb is not None:
                worst = max(worst, c.lb - body)
            if c.ub is not None:
                worst = max(worst, body - c.ub)
        for v in self.model.component_data_objects(pyo.Var):
            if v.lb is not None:
                worst = max(worst, v.lb - v.value)
            if v.ub is not None:
                worst = max(worst, v.value - v.ub)
        return float(worst)
