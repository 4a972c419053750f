"""The two solve paths of the attitude NMPCs, on the same Pyomo models.

``persistent``
    The model is compiled once into a CasADi SX NLP (:mod:`.casadi_compile`)
    and one ``casadi.nlpsol('ipopt')`` is created. A step writes numbers into
    the parameter vector and warm-starts primal and dual values from the
    previous solution shifted by one stage. Pyomo objects are not touched.
``rebuild`` (the paper's way)
    A step writes the mutable Params and the shifted previous solution into
    the Pyomo model, writes it through Pyomo's NL writer and solves it with
    IPOPT: the ``ipopt`` executable through ``SolverFactory`` if one is found,
    otherwise casadi's IPOPT on the same NL file read by
    ``casadi.NlpBuilder.import_nl``. The solution is loaded into the Pyomo Vars.

Both return a :class:`SolveResult`; the status and the feasibility of the
returned point are checked on every solve (D6 of docs/nmpc.md). Both satisfy
:class:`NMPCSolver`; :func:`starts_cold` is the one rule for when a solver
must forget its warm start (used by the controller and the benchmark replay).
"""

from __future__ import annotations

import glob
import os
import tempfile
import time
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ..config import IpoptSettings
from ..params import QuadParams
from .casadi_compile import compile_model
from .model import rollout_guess

FEAS_TOL = 1e-6
"""Largest accepted constraint violation of a returned point (scaled units)."""

ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT return statuses whose point may be used."""


ModelKey = Literal["healthy"] | int
"""Which NMPC model a step solves: ``"healthy"`` or the stuck rotor number 1..4."""


def starts_cold(previous_key: ModelKey | None, key: ModelKey, previous_ok: bool) -> bool:
    """True if the solve of model ``key`` must start cold (``reset()`` first).

    The warm start of a model is its own solution of the step before, so it is
    stale when the previous step solved another model (a mode switch or a new
    stuck rotor), when there was no previous step (``previous_key`` None: first
    step, or after a reset) and when the previous step failed or fell back to
    the safe command of D6 (``previous_ok`` False).

    Parameters
    ----------
    previous_key : "healthy", int or None
        Model of the previous attitude step; None if there was none.
    key : "healthy" or int
        Model of this step.
    previous_ok : bool
        The previous step's solve was accepted (converged and checked feasible).
    """
    return previous_key is None or previous_key != key or not previous_ok


@dataclass(frozen=True)
class SolveTiming:
    """Wall time of one NMPC step [s], split as the two paths share it.

    ``update``: Params and warm start (and the NL file on ``rebuild``);
    ``solve``: IPOPT (and building the NLP from the NL file on ``rebuild``);
    ``load``: reading the solution back and checking it.
    """

    update_s: float
    solve_s: float
    load_s: float
    total_s: float


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one solve.

    Attributes
    ----------
    converged : bool
        IPOPT returned an accepted status (:data:`ACCEPTED`).
    status : str
        IPOPT's return status or the error met.
    iterations : int
    u : ndarray, shape (n_controlled,)
        First-stage scaled torques u(0) (meaningless unless ``converged``).
    u_psi : float or None
        First-stage scaled yaw torque of (26) (fault model only).
    violation : float
        Largest constraint or bound violation of the returned point (scaled).
    timing : SolveTiming
    """

    converged: bool
    status: str
    iterations: int
    u: np.ndarray
    u_psi: float | None
    violation: float
    timing: SolveTiming

    @property
    def ok(self) -> bool:
        """Converged and checked feasible to :data:`FEAS_TOL`."""
        return self.converged and self.violation <= FEAS_TOL


@runtime_checkable
class NMPCSolver(Protocol):
    """What the controller needs from a solve path (:func:`make_solver`).

    ``info`` has at least ``path`` and ``route``; ``solve`` takes the measured
    angles and rates, the references, T_r [N], u(-1) and Omega_alpha^2 [rpm^2]
    in the scaled torque units of D3.
    """

    info: dict

    def reset(self) -> None:
        """Forget the warm start: the next solve starts from a rollout guess."""
        ...

    def solve(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq=0.0) -> SolveResult:
        """One NMPC step; see :class:`SolveResult`."""
        ...


def ipopt_options(ipopt: IpoptSettings, warm: bool) -> dict:
    """IPOPT options shared by both paths; ``warm`` adds the warm-start ones."""
    opts = {
        "max_iter": int(ipopt.max_iter),
        "tol": float(ipopt.tol),
        "acceptable_tol": float(ipopt.acceptable_tol),
        "print_level": int(ipopt.print_level),
        "sb": "yes",
        # tiny KKT systems: MUMPS scaling and its 1000 % memory reserve only cost time
        "mumps_mem_percent": 5,
        "mumps_scaling": 0,
        "mumps_permuting_scaling": 0,
    }
    if warm:  # primal-dual warm start from the shifted previous solution
        opts.update(
            {
                "warm_start_init_point": "yes",
                "warm_start_bound_push": 1e-9,
                "warm_start_slack_bound_push": 1e-9,
                "warm_start_mult_bound_push": 1e-9,
                "mu_init": 1e-4,
                "mu_strategy": "adaptive",  # ~40 % fewer iterations than monotone here
                "mu_oracle": "loqo",
            }
        )
    return opts


def _dotted(version) -> str:
    """``(3, 14, 19, 0)`` -> ``"3.14.19"``; anything else as text."""
    if isinstance(version, tuple) and version and all(isinstance(v, int) for v in version):
        parts = list(version)
        while len(parts) > 3 and parts[-1] == 0:
            parts.pop()
        return ".".join(map(str, parts))
    return str(version)


def bind_buffers(fn: ca.Function, ins: dict, outs: dict) -> tuple:
    """Bind numpy arrays to the inputs and outputs of ``fn`` by name.

    Returns ``(buffer, run)`` of :meth:`casadi.Function.buffer`: ``run()``
    evaluates ``fn`` reading ``ins`` and writing ``outs`` in place, with no
    DM conversion per call.
    """
    buf, run = fn.buffer()
    for i, name in enumerate(fn.name_in()):
        buf.set_arg(i, memoryview(ins[name]))
    for i, name in enumerate(fn.name_out()):
        buf.set_res(i, memoryview(outs[name]))
    return buf, run


def casadi_ipopt_info() -> dict:
    """Where casadi's bundled IPOPT lives and its version (from the library name)."""
    libs = sorted(glob.glob(os.path.join(os.path.dirname(ca.__file__), "libipopt.so.*.*.*")))
    version = libs[-1].rsplit(".so.", 1)[1] if libs else "unknown"
    return {"ipopt_path": libs[-1] if libs else "", "ipopt_version": version,
            "casadi_version": ca.__version__}  # fmt: skip


def _violation(g, lbg, ubg, x, lbx, ubx) -> float:
    """Largest violation of ``lbg <= g <= ubg`` and ``lbx <= x <= ubx``."""
    v = np.concatenate((lbg - g, g - ubg, lbx - x, x - ubx))
    v = v[np.isfinite(v)]
    return float(max(0.0, v.max())) if v.size else 0.0


class _Base:
    """State shared by both paths: the model, the step values, the warm start."""

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        self.params = params
        self.model = model
        self.ipopt = ipopt
        self.fault = model.kind == "fault"
        self.n_c = len(model.C)

    def _guess(self, eta, omega, u_prev, T_r, Omega_alpha_sq) -> dict:
        return rollout_guess(self.params, self.model, eta, omega, u_prev, T_r, Omega_alpha_sq)


class PersistentSolver(_Base):
    """Compiled CasADi NLP, created once, warm-started every step.

    The solvers are called through ``casadi.Function.buffer()`` on numpy arrays
    allocated once: no DM is created per step (the DM conversions of a keyword
    call cost ~0.3 ms per step, a third of the whole step).
    """

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        c = compile_model(model)
        self.compiled = c
        base = {"print_time": False, "error_on_fail": False, "calc_lam_p": True}
        warm = ca.nlpsol(f"{model.name}_persistent", "ipopt", c.nlp,
                         {**base, "ipopt": ipopt_options(ipopt, warm=True)})  # fmt: skip
        cold = ca.nlpsol(f"{model.name}_cold", "ipopt", c.nlp,
                         {**base, "ipopt": ipopt_options(ipopt, warm=False)})  # fmt: skip
        nx, ng = len(c.vars), len(c.cons)
        # inputs x0, p, lbx, ubx, lbg, ubg, lam_x0, lam_g0 and outputs, bound once
        self._x0, self._p = np.zeros(nx), c.p_values()
        self._lam_x0, self._lam_g0 = np.zeros(nx), np.zeros(ng)
        self._x, self._f, self._g = np.zeros(nx), np.zeros(1), np.zeros(ng)
        self._lam_x, self._lam_g = np.zeros(nx), np.zeros(ng)
        self._lam_p = np.zeros(len(c.params))
        ins = {"x0": self._x0, "p": self._p, "lbx": c.lbx, "ubx": c.ubx, "lbg": c.lbg,
               "ubg": c.ubg, "lam_x0": self._lam_x0, "lam_g0": self._lam_g0}  # fmt: skip
        outs = {"x": self._x, "f": self._f, "g": self._g, "lam_x": self._lam_x,
                "lam_g": self._lam_g, "lam_p": self._lam_p}  # fmt: skip
        self._fns = [(fn, *bind_buffers(fn, ins, outs)) for fn in (cold, warm)]
        xi, pi = c.x_index, c.p_index
        self._pi = (pi["eta_meas"], pi["omega_meas"], pi["eta_ref"], pi["T_r"], pi["u_prev"])
        self._pi_alpha = pi.get("Omega_alpha_sq")
        self._x_eta0, self._x_omega0 = xi["eta"][0], xi["omega"][0]
        self._x_u0 = xi["u"][0]
        self._x_upsi0 = int(xi["u_psi"][0]) if self.fault else None
        self._lo = np.concatenate((c.lbg, c.lbx))
        self._hi = np.concatenate((c.ubg, c.ubx))
        self._gx = np.zeros(ng + nx)
        self._has_warm = False
        self.last_x: np.ndarray | None = None
        self.info = {"path": "persistent", "route": "casadi.nlpsol(ipopt) on a compiled SX NLP",
                     **casadi_ipopt_info()}  # fmt: skip

    def reset(self) -> None:
        """Forget the warm start; the next solve starts from a rollout guess."""
        self._has_warm = False

    def solve(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq=0.0) -> SolveResult:
        """One NMPC step; see :class:`SolveResult`. Arguments in scaled torque units."""
        t0 = time.perf_counter()
        p = self._p
        ie, iw, ir, iT, iu = self._pi
        p[ie] = eta
        p[iw] = omega
        p[ir] = eta_ref
        p[iT] = T_r
        p[iu] = u_prev
        if self._pi_alpha is not None:
            p[self._pi_alpha] = Omega_alpha_sq
        c = self.compiled
        x0 = self._x0
        if self._has_warm:  # shift primal and dual solution one stage (last kept)
            np.take(self._x, c.shift_x, out=x0)
            np.take(self._lam_x, c.shift_x, out=self._lam_x0)
            np.take(self._lam_g, c.shift_g, out=self._lam_g0)
            x0[self._x_eta0] = eta
            x0[self._x_omega0] = omega
            _, buf, run = self._fns[1]
        else:
            for name, val in self._guess(eta, omega, u_prev, T_r, Omega_alpha_sq).items():
                x0[c.x_index[name]] = val
            _, buf, run = self._fns[0]
        t1 = time.perf_counter()
        run()
        stats = buf.stats()
        t2 = time.perf_counter()
        status = stats["return_status"]
        converged = status in ACCEPTED
        x = self._x
        if converged:
            gx = self._gx
            ng = len(self._g)
            gx[:ng] = self._g
            gx[ng:] = x
            viol = float(max(0.0, np.max(self._lo - gx), np.max(gx - self._hi)))
        else:
            viol = np.inf
        self._has_warm = converged and viol <= FEAS_TOL
        self.last_x = x
        u_psi = float(x[self._x_upsi0]) if self.fault else None
        t3 = time.perf_counter()
        return SolveResult(converged, status, int(stats["iter_count"]), x[self._x_u0], u_psi,
                           viol, SolveTiming(t1 - t0, t2 - t1, t3 - t2, t3 - t0))  # fmt: skip

    def load_into_model(self) -> None:
        """Copy the last solution into the Pyomo Vars (optional, slow)."""
        if self.last_x is not None:
            for v, val in zip(self.compiled.vars, self.last_x.copy(), strict=True):
                v.set_value(float(val), skip_validation=True)


class RebuildSolver(_Base):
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
        viol = _violation(g, lbg, ubg, x, lbx, ubx) if converged else np.inf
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


def make_solver(
    path: str, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings
) -> NMPCSolver:
    """The solve path ``"persistent"`` or ``"rebuild"`` for ``model``."""
    if path == "persistent":
        return PersistentSolver(params, model, ipopt)
    if path == "rebuild":
        return RebuildSolver(params, model, ipopt)
    raise ValueError(f"solver path must be 'persistent' or 'rebuild', got {path!r}")
