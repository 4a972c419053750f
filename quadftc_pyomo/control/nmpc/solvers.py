"""The solve paths of the attitude NMPCs, on the same Pyomo models.

``persistent``
    The model is compiled once into a CasADi SX NLP (:mod:`.casadi_compile`)
    and one ``casadi.nlpsol('ipopt')`` is created. A step writes numbers into
    the parameter vector and warm-starts primal and dual values from the
    previous solution shifted by one stage. Pyomo objects are not touched.
``sqp``, ``rti`` (:mod:`.sqp`)
    The same compiled NLP and warm start, solved by CasADi's ``sqpmethod``:
    to convergence (``sqp``) or by one SQP iteration per step (``rti``).
``rebuild`` (the paper's way, :mod:`.rebuild`)
    Pyomo NL writer + IPOPT every step.

All return a :class:`SolveResult`; the status and the feasibility of the
returned point are checked on every solve (D6 of docs/nmpc.md). All satisfy
:class:`NMPCSolver`; :func:`starts_cold` is the one rule for when a solver
must forget its warm start (used by the controller and the benchmark replay).
"""

from __future__ import annotations

import glob
import os
import time
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ...physics.params import QuadParams
from ...spec.config import IpoptSettings
from .casadi_compile import CompiledNLP, compile_model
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


def accepted(converged: bool, one_iteration: bool, violation: float) -> bool:
    """The rule of :attr:`SolveResult.ok`: a finished solve whose point is feasible (D6)."""
    return (converged or one_iteration) and violation <= FEAS_TOL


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
        The solver reached its own stopping test (IPOPT: :data:`ACCEPTED`;
        ``sqp``: ``sqpmethod`` succeeded).
    status : str
        The solver's return status or the error met.
    iterations : int
    u : ndarray, shape (n_controlled,)
        First-stage scaled torques u(0) (meaningless unless ``converged``).
    u_psi : float or None
        First-stage scaled yaw torque of (26) (fault model only).
    violation : float
        Largest constraint or bound violation of the returned point (scaled).
    timing : SolveTiming
    one_iteration : bool
        ``rti`` only: the one SQP iteration of the step was done (not converged,
        by design); ``ok`` then judges the feasibility of the returned point.
    """

    converged: bool
    status: str
    iterations: int
    u: np.ndarray
    u_psi: float | None
    violation: float
    timing: SolveTiming
    one_iteration: bool = False

    @property
    def ok(self) -> bool:
        """Converged (``rti``: iteration done) and checked feasible to :data:`FEAS_TOL`."""
        return accepted(self.converged, self.one_iteration, self.violation)


@runtime_checkable
class NMPCSolver(Protocol):
    """What the controller needs from a solve path (:func:`~.factory.make_solver`).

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


def bound_violation(g, lbg, ubg, x, lbx, ubx) -> float:
    """Largest violation of ``lbg <= g <= ubg`` and ``lbx <= x <= ubx``."""
    v = np.concatenate((lbg - g, g - ubg, lbx - x, x - ubx))
    v = v[np.isfinite(v)]
    return float(max(0.0, v.max())) if v.size else 0.0


class SolverBase:
    """State shared by both paths: the model, the step values, the warm start."""

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        self.params = params
        self.model = model
        self.ipopt = ipopt
        self.fault = model.kind == "fault"
        self.n_c = len(model.C)

    def _guess(self, eta, omega, u_prev, T_r, Omega_alpha_sq) -> dict:
        return rollout_guess(self.params, self.model, eta, omega, u_prev, T_r, Omega_alpha_sq)


class CompiledSolver(SolverBase):
    """A compiled CasADi NLP solved by a cold and a warm ``nlpsol``, called on bound arrays.

    The solvers are called through ``casadi.Function.buffer()`` on numpy arrays
    allocated once: no DM is created per step (the DM conversions of a keyword
    call cost ~0.3 ms per step, a third of the whole step). A warm step starts
    from the previous primal-dual solution shifted one stage (last kept), a
    cold one from the rollout guess with zero multipliers. Subclasses give the
    two solvers (:meth:`_solvers`) and read their statistics (:meth:`_judge`).
    """

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        c = compile_model(model)
        self.compiled = c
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
        self._fns = [bind_buffers(fn, ins, outs) for fn in self._solvers(c)]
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

    def _solvers(self, c: CompiledNLP) -> tuple[ca.Function, ca.Function]:
        """The cold and the warm solver of the compiled NLP ``c``."""
        raise NotImplementedError

    def _judge(self, stats: dict, warm: bool) -> tuple[bool, bool, str]:
        """``(converged, one_iteration, status)`` from the solver's statistics."""
        raise NotImplementedError

    def reset(self) -> None:
        """Forget the warm start; the next solve starts from a rollout guess."""
        self._has_warm = False

    def set_param(self, name: str, values) -> None:
        """Set the model parameter ``name`` (a mutable Param of the Pyomo model) for the
        next solves, e.g. ``u_act0`` of a lag-aware model; the step's own parameters
        (measurements, references) are written by :meth:`solve`."""
        self._p[self.compiled.p_index[name]] = values

    def _prepare(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq) -> bool:
        """Write the step's parameters and initial point; True if warm-started."""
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
            return True
        for name, val in self._guess(eta, omega, u_prev, T_r, Omega_alpha_sq).items():
            x0[c.x_index[name]] = val
        self._lam_x0[:] = 0.0
        self._lam_g0[:] = 0.0
        return False

    def _violation(self, one_iteration: bool = False) -> float:
        """Largest violation of the returned point's constraints and bounds (scaled).

        ``one_iteration``: the point of an unconverged ``rti`` step (:mod:`.sqp`).
        """
        gx = self._gx
        ng = len(self._g)
        gx[:ng] = self._g
        gx[ng:] = self._x
        return float(max(0.0, np.max(self._lo - gx), np.max(gx - self._hi)))

    def solve(self, eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq=0.0) -> SolveResult:
        """One NMPC step; see :class:`SolveResult`. Arguments in scaled torque units."""
        t0 = time.perf_counter()
        warm = self._prepare(eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq)
        buf, run = self._fns[1 if warm else 0]
        t1 = time.perf_counter()
        run()
        stats = buf.stats()
        t2 = time.perf_counter()
        converged, one_iteration, status = self._judge(stats, warm)
        viol = self._violation(one_iteration) if converged or one_iteration else np.inf
        self._has_warm = accepted(converged, one_iteration, viol)
        x = self.last_x = self._x
        u_psi = float(x[self._x_upsi0]) if self.fault else None
        t3 = time.perf_counter()
        return SolveResult(converged, status, int(stats["iter_count"]), x[self._x_u0], u_psi, viol,
                           SolveTiming(t1 - t0, t2 - t1, t3 - t2, t3 - t0),
                           one_iteration)  # fmt: skip

    def call_stats(self) -> list[dict]:
        """Statistics of the cold and the warm solver, accumulated over their calls.

        A ``Function.buffer()`` keeps its memory, so ``n_call_*`` and ``t_wall_*``
        add up over every call since it was bound (profiling, :mod:`..bench`).
        A solver not called yet is left out.
        """
        out = []
        for buf, _ in self._fns:
            try:
                out.append(dict(buf.stats()))
            except RuntimeError:  # "No stats available": never called
                continue
        return out

    def load_into_model(self) -> None:
        """Copy the last solution into the Pyomo Vars (optional, slow)."""
        if self.last_x is not None:
            for v, val in zip(self.compiled.vars, self.last_x.copy(), strict=True):
                v.set_value(float(val), skip_validation=True)


class PersistentSolver(CompiledSolver):
    """Compiled CasADi NLP solved by IPOPT (``persistent``), warm-started every step."""

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        self.info = {"path": "persistent", "route": "casadi.nlpsol(ipopt) on a compiled SX NLP",
                     **casadi_ipopt_info()}  # fmt: skip

    def _solvers(self, c: CompiledNLP) -> tuple[ca.Function, ca.Function]:
        base = {"print_time": False, "error_on_fail": False, "calc_lam_p": True}
        name, ip = self.model.name, self.ipopt
        return tuple(ca.nlpsol(f"{name}_{tag}", "ipopt", c.nlp,
                               {**base, "ipopt": ipopt_options(ip, warm=tag == "persistent")})
                     for tag in ("cold", "persistent"))  # fmt: skip

    def _judge(self, stats: dict, warm: bool) -> tuple[bool, bool, str]:
        status = stats["return_status"]
        return status in ACCEPTED, False, status
