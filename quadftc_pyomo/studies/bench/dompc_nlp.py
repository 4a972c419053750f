"""The NMPC NLPs formulated in do-mpc (optional ``bench`` extra, PyPI ``do-mpc``).

do-mpc builds the NLP from a discrete-time model, so the formulation maps
one to one (docs/benchmark.md):

* model ``'discrete'``: states eta, omega; input the scaled torques u (D3);
  ``set_rhs`` is the Euler step (18) with the corrected (18b) (D2); the
  fault model's yaw torque (26) is an expression of u and the parameters;
* per-step data (eta_ref, T_r, Omega_alpha^2) are time-varying parameters,
  constant over the horizon; u(-1) is ``mpc.u0``, which do-mpc's ``rterm``
  uses as the previous input of the first increment, as D4 requires;
* cost: ``lterm`` = ``mterm`` = sum Q (eta - eta_r)^2. do-mpc sums lterm over
  x(0..N-1) and adds mterm at x(N), i.e. D4's s = 1..N plus the s = 0 term,
  which is fixed by the measurement: same minimiser, objective shifted by a
  constant;
* sets (20)/(25) as ``set_nl_cons`` at stages 0..N-1, two one-sided rows per
  rotor (do-mpc has only upper bounds) instead of one ranged row; pitch bound
  D13 as state bounds (also on x(0), like the Pyomo model).

Warm start: do-mpc passes the previous solution and multipliers unshifted
(``opt_x_num``, ``lam_x_num``, ``lam_g_num``); the IPOPT warm-start options are
those of the ``persistent`` path. The cold start is do-mpc's
``set_initial_guess`` (x0 and u(-1) at every stage).
"""

from __future__ import annotations

import time
import warnings

import casadi as ca
import numpy as np

from ...control.nmpc.model import PITCH_BOUND
from ...control.nmpc.solvers import ACCEPTED, ipopt_options
from ...spec.config import IpoptSettings
from .direct_casadi import rhs_sx, torque_set_rows, yaw_torque_sx
from .interface import PathSpec, StepOutcome
from .sequence import Problem


def dompc_version() -> str | None:
    """Installed do-mpc version, or None when the optional package is missing."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("do-mpc")
    except PackageNotFoundError:
        return None


def _import_dompc():
    with warnings.catch_warnings():  # optional-feature notices printed at import
        warnings.simplefilter("ignore")
        import do_mpc
    return do_mpc


class DompcNMPC:
    """Healthy or fault NMPC as a ``do_mpc.controller.MPC``.

    Parameters
    ----------
    spec : PathSpec
        As for :class:`~quadftc_pyomo.studies.bench.direct_casadi.DirectNMPC`.
    """

    name = "do-mpc"

    def __init__(self, spec: PathSpec) -> None:
        do_mpc = _import_dompc()
        self.kind = spec.kind
        self.horizon = spec.horizon
        model, sym = self._model(do_mpc, spec)
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = spec.horizon
        mpc.settings.t_step = float(spec.settings.dt)
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = self._opts(spec.ipopt, warm=True)
        self._controller(mpc, spec, sym)
        self._tvp = mpc.get_tvp_template()
        mpc.set_tvp_fun(lambda t_now: self._tvp)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mpc.setup()
        self.mpc = mpc
        self._warm_S = mpc.S
        self._cold_S = ca.nlpsol("S_cold", "ipopt", mpc.nlp, self._opts(spec.ipopt, warm=False))
        self._cold = True
        self.info = {"path": self.name, "route": "do_mpc.controller.MPC.make_step, casadi ipopt",
                     "do_mpc_version": dompc_version()}  # fmt: skip

    @staticmethod
    def _model(do_mpc, spec: PathSpec) -> tuple:
        """Discrete model (states, inputs, per-step parameters, dynamics (18)), its symbols."""
        n_c = spec.n_c
        model = do_mpc.model.Model("discrete", "SX")
        eta = model.set_variable("_x", "eta", (3, 1))
        omega = model.set_variable("_x", "omega", (3, 1))
        u = model.set_variable("_u", "u", (n_c, 1))
        ref = model.set_variable("_tvp", "eta_ref", (n_c, 1))
        T_r = model.set_variable("_tvp", "T_r")
        Oa = model.set_variable("_tvp", "Oa_sq")
        tau = u * ca.DM(spec.params.torque_scale[:n_c])
        if spec.fault:
            tau = ca.vertcat(tau, yaw_torque_sx(spec.allocation, Oa, T_r, tau))  # (26)
        e_next, w_next = rhs_sx(spec.params, float(spec.settings.dt), eta, omega, tau)
        model.set_rhs("eta", e_next)  # (18a)
        model.set_rhs("omega", w_next)  # (18b), D2
        model.setup()
        return model, {"eta": eta, "u": u, "eta_ref": ref, "T_r": T_r, "Oa": Oa}

    @staticmethod
    def _controller(mpc, spec: PathSpec, sym: dict) -> None:
        """Cost (D4), increments from u(-1), sets (20)/(25), pitch bound D13."""
        u, T_r, Oa = sym["u"], sym["T_r"], sym["Oa"]
        err = sym["eta"][: spec.n_c] - sym["eta_ref"]
        stage = ca.sum1(ca.DM(spec.settings.Q_eta) * err**2)
        mpc.set_objective(lterm=stage, mterm=stage)  # (19)/(28): s = 0..N, s = 0 constant
        mpc.set_rterm(u=np.asarray(spec.settings.Q_dtau, dtype=float))  # from mpc.u0 = u(-1)
        G0, g_alpha, B = (ca.DM(a) for a in torque_set_rows(spec))
        body = G0 * T_r - g_alpha * Oa + ca.mtimes(B, u)
        mpc.set_nl_cons("set_upper", body, ub=1.0)  # (20)/(25) upper
        mpc.set_nl_cons("set_lower", -body, ub=0.0)  # (20)/(25) lower
        mpc.bounds["lower", "_x", "eta"] = np.array([-np.inf, -PITCH_BOUND, -np.inf])  # D13
        mpc.bounds["upper", "_x", "eta"] = np.array([np.inf, PITCH_BOUND, np.inf])

    @staticmethod
    def _opts(ipopt: IpoptSettings, warm: bool) -> dict:
        opts = {f"ipopt.{k}": v for k, v in ipopt_options(ipopt, warm).items()}
        return {**opts, "print_time": False}

    def reset(self) -> None:
        """Next solve starts from do-mpc's initial guess, with cold IPOPT options."""
        self._cold = True

    def solve(self, problem: Problem) -> StepOutcome:
        """One ``make_step`` on ``problem``."""
        pr, mpc = problem, self.mpc
        t0 = time.perf_counter()
        tvp = self._tvp
        tvp["_tvp", :, "eta_ref"] = ca.DM(pr.eta_ref)
        tvp["_tvp", :, "T_r"] = pr.T_r
        tvp["_tvp", :, "Oa_sq"] = pr.Omega_alpha_sq
        x0 = np.concatenate((pr.eta, pr.omega))
        mpc.u0 = np.asarray(pr.u_prev, dtype=float)  # u(-1) of the first increment
        if self._cold:
            mpc.x0 = x0
            mpc.set_initial_guess()
            mpc.flags["initial_run"] = False  # no multipliers passed
            mpc.S = self._cold_S
        t1 = time.perf_counter()
        u0 = mpc.make_step(x0)
        t2 = time.perf_counter()
        stats = mpc.solver_stats
        status = stats["return_status"]
        ok = status in ACCEPTED
        if self._cold:
            mpc.S = self._warm_S
        self._cold = not ok
        t3 = time.perf_counter()
        return StepOutcome(
            ok=ok, status=status, iterations=int(stats["iter_count"]),
            u=np.asarray(u0, dtype=float).ravel(), total_ms=1e3 * (t3 - t0),
            update_ms=1e3 * (t1 - t0), solve_ms=1e3 * (t2 - t1), load_ms=1e3 * (t3 - t2),
        )  # fmt: skip
