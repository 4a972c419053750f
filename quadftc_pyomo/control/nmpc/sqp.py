"""The ``sqp`` and ``rti`` solve paths: CasADi's ``sqpmethod`` on the compiled Pyomo NLP.

Both use the NLP that :mod:`.casadi_compile` makes of the Pyomo model (as the
``persistent`` path does), the same bound arrays and the same primal-dual warm
start from the previous solution shifted one stage
(:class:`~.solvers.CompiledSolver`); only the NLP solver differs.

``sqp``
    ``sqpmethod`` with the exact Hessian of the Lagrangian, line search, and
    the QP solver :data:`QPSOL`, iterated to :data:`SQP_TOL`. The tolerance
    was chosen by measurement (docs/nmpc.md, "Solve paths sqp and rti"):
    ``tol_pr = tol_du = 1e-8`` puts the first-stage torques within 3e-10 of
    IPOPT's (``tol`` 1e-8) on every step of ``alpha_change``; 1e-6 left
    1.2e-6. Accepted when ``sqpmethod`` reports success and the point is
    feasible to FEAS_TOL.
``rti`` (real-time iteration)
    One SQP iteration per step (full step, no line search) from the shifted
    previous solution, not converged by design: its status says so. The one
    iteration solves a QP whose linear constraints -- the torque sets
    (20)/(25), the yaw torque (26), the initial conditions, the bounds (D13)
    and the linear rows of the prediction -- hold at its solution, so ``ok``
    judges the returned point on exactly those rows (to FEAS_TOL); the
    nonlinear rows of the prediction (18) (found by ``casadi.which_depends``)
    keep a defect of second order in the step, which is reported
    (:attr:`RtiSolver.last_defect`) and not checked. A cold step (first
    step, mode switch, after a failure) is solved by the converged ``sqp``
    instead, so every RTI sequence starts from an optimum.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ...physics.params import QuadParams
from ...spec.config import IpoptSettings
from .casadi_compile import CompiledNLP
from .solvers import CompiledSolver

QPSOL = "qrqp"
"""QP solver of ``sqpmethod``, chosen by measurement among those the casadi wheel ships.

Replaying alpha_change (docs/nmpc.md, "Solve paths sqp and rti"), median per
step relative to the persistent IPOPT path, healthy / fault: qrqp 0.22 / 0.19 and no failure;
piqp 0.34 / 0.33; qpOASES 0.93 / 4.0 with failures; DAQP, HiGHS, ProxQP,
OSQP and ipqp fail on most steps or are several times slower; HPIPM needs
the OCP structure and does not take the NLP as it is.
"""

QPSOL_OPTIONS = {"print_iter": False, "print_header": False, "print_info": False,
                 "error_on_fail": False}  # fmt: skip

SQP_TOL = 1e-8
"""``tol_pr`` and ``tol_du`` of ``sqpmethod`` (see the module docstring)."""

SQP_MAX_ITER = 50
"""Iteration limit of the converged SQP (about 2 iterations per step are used)."""

RTI_STATUS = "RTI: one SQP iteration, not converged by design"


def sqp_options(max_iter: int = SQP_MAX_ITER, line_search: bool = True) -> dict:
    """``nlpsol`` options of ``sqpmethod`` for both paths."""
    opts = {
        "qpsol": QPSOL, "qpsol_options": dict(QPSOL_OPTIONS),
        "hessian_approximation": "exact", "tol_pr": SQP_TOL, "tol_du": SQP_TOL,
        "max_iter": int(max_iter), "print_time": False, "print_header": False,
        "print_iteration": False, "print_status": False, "error_on_fail": False,
    }  # fmt: skip
    if not line_search:
        opts["max_iter_ls"] = 0  # RTI: the full step of the one QP
    return opts


def sqp_info(path: str, detail: str) -> dict:
    """``solver_info`` of the SQP paths (recorded in summary.json)."""
    return {"path": path, "route": f"casadi.nlpsol(sqpmethod, qpsol={QPSOL}) on a compiled "
            f"SX NLP; {detail}", "qpsol": QPSOL, "sqp_tol": SQP_TOL,
            "casadi_version": ca.__version__}  # fmt: skip


class SqpSolver(CompiledSolver):
    """Compiled NLP solved to convergence by ``sqpmethod`` (``sqp``)."""

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        self.info = sqp_info("sqp", f"exact Hessian, tol_pr = tol_du = {SQP_TOL:g}")

    def _solvers(self, c: CompiledNLP) -> tuple[ca.Function, ca.Function]:
        sqp = ca.nlpsol(f"{self.model.name}_sqp", "sqpmethod", c.nlp, sqp_options())
        return sqp, sqp  # the warm start is in the initial point and multipliers alone

    def _judge(self, stats: dict, warm: bool) -> tuple[bool, bool, str]:
        return bool(stats["success"]), False, stats["return_status"]


class RtiSolver(CompiledSolver):
    """One SQP iteration per warm step (``rti``); cold steps solved by the converged SQP.

    Attributes
    ----------
    last_defect : float
        Largest violation of the nonlinear prediction rows (18) at the point
        of the last one-iteration step (scaled; not part of ``ok``).
    """

    def __init__(self, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings):
        super().__init__(params, model, ipopt)
        c = self.compiled
        nonlinear = np.array(ca.which_depends(c.nlp["g"], c.nlp["x"], 2, True), dtype=bool)
        self._nonlinear = np.flatnonzero(nonlinear)
        lo, hi = self._lo.copy(), self._hi.copy()
        lo[self._nonlinear], hi[self._nonlinear] = -np.inf, np.inf  # not checked (defect)
        self._lo_checked, self._hi_checked = lo, hi
        self.last_defect = 0.0
        self.info = sqp_info("rti", "one SQP iteration per warm step (not converged), "
                             "cold steps converged")  # fmt: skip

    def _solvers(self, c: CompiledNLP) -> tuple[ca.Function, ca.Function]:
        name = self.model.name
        cold = ca.nlpsol(f"{name}_rti_cold", "sqpmethod", c.nlp, sqp_options())
        warm = ca.nlpsol(f"{name}_rti", "sqpmethod", c.nlp,
                         sqp_options(max_iter=1, line_search=False))  # fmt: skip
        return cold, warm

    def _judge(self, stats: dict, warm: bool) -> tuple[bool, bool, str]:
        status = stats["return_status"]
        if not warm:
            return bool(stats["success"]), False, status
        done = bool(stats["success"]) or status == "Maximum_Iterations_Exceeded"
        return False, done, RTI_STATUS if done else status

    def _violation(self, one_iteration: bool = False) -> float:
        """Converged: every row. One iteration: linear rows and bounds; the defect apart."""
        if not one_iteration:
            return super()._violation()
        gx = self._gx
        ng = len(self._g)
        gx[:ng] = self._g
        gx[ng:] = self._x
        nl = self._nonlinear  # the prediction (18): reported, not checked
        defect = np.concatenate((self._lo[nl] - gx[nl], gx[nl] - self._hi[nl]))
        self.last_defect = float(max(0.0, defect.max())) if nl.size else 0.0
        lo, hi = self._lo_checked, self._hi_checked
        return float(max(0.0, np.max(lo - gx), np.max(gx - hi)))
