"""Attitude controller of Fig. 1 / Fig. 2: NMPC (19) or (28) + speed calculator.

The controller owns the NMPC models (the healthy one built at start, one fault
model per stuck rotor built on first use), their solve path, the warm starts
and the previously applied torque u(-1) of the cost (D4). Every solve is
checked; a failed or infeasible one is replaced by the safe command of D6
(docs/nmpc.md) and counted, and the run goes on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ... import stops
from ...physics.params import FaultAllocation, QuadParams
from ...physics.rotor_model import INSTANT, RotorModel
from ...spec.config import ControllerSettings
from .. import allocation as al
from ..modes import Mode
from . import cache
from .model import PITCH_BOUND
from .solvers import FEAS_TOL, SolveResult, SolveTiming, starts_cold

ZERO_MARGIN = 1e-6
"""Zero torque is 'strictly feasible' (D6) if every slack exceeds this fraction of Omega_max^2."""


@dataclass(frozen=True)
class AttitudeCommand:
    """Output of one attitude-controller step.

    Attributes
    ----------
    speeds_ref : ndarray, shape (4,)
        Rotor-speed references [rpm], always in [0, Omega_max].
    speeds_ref_sq : ndarray, shape (4,)
        Their squares [rpm^2].
    tau : ndarray, shape (3,)
        Torque references [N m]; under fault ``tau[2]`` is the (26) prediction.
    mode : str
        ``"healthy"`` or ``"fault"``.
    ok : bool
        The solver converged (or made its one RTI iteration) and the point was checked feasible.
    fallback : bool
        The safe command of D6 was used.
    status : str
        Readable solver status.
    iterations : int
        IPOPT iterations (-1 when IPOPT did not run).
    timing : SolveTiming
        Wall times of the step [s]; ``load_s`` includes the speed calculator.
    """

    speeds_ref: np.ndarray
    speeds_ref_sq: np.ndarray
    tau: np.ndarray
    mode: str
    ok: bool
    fallback: bool
    status: str
    iterations: int
    timing: SolveTiming


class AttitudeController:
    """Healthy and under-fault attitude NMPCs with the speed calculator (21)-(24).

    Parameters
    ----------
    params : QuadParams
    settings : ControllerSettings
        ``solver`` (a path of :data:`~quadftc_pyomo.control.nmpc.registry.PATHS`), NMPC
        horizons and weights,
        IPOPT options.
    rotor : RotorModel, optional
        The rotors the prediction models assume: instant (7), the paper's, or
        the first-order lag (docs/real_motors.md); then every step needs the
        predicted actual torques ``tau_act``.

    Attributes
    ----------
    solver_info : dict
        Which IPOPT and route run: ``path``, ``route``, ``ipopt_path``,
        ``ipopt_version`` (and ``casadi_version`` on casadi routes).
    counts : dict
        ``steps``, ``fallbacks``, ``fallbacks_healthy``, ``fallbacks_fault``.
    """

    def __init__(self, params: QuadParams, settings: ControllerSettings,
                 rotor: RotorModel = INSTANT) -> None:  # fmt: skip
        self.params = params
        self.settings = settings
        self.rotor = rotor
        self._ts = params.torque_scale
        self._solvers: dict = {}
        self._fa = {i: FaultAllocation.for_rotor(params, i) for i in (1, 2, 3, 4)}
        self._tau_prev = np.zeros(3)
        self._last_key: object = None
        self._prev_ok = False
        # controller.model_terms: velocity and squared speeds held over the horizon
        self.model_terms = bool(getattr(settings, "model_terms", False))
        self._vel = np.zeros(3)  # [m/s] last measured world velocity
        self._sq_applied = np.full(4, params.Omega_hover**2)  # [rpm^2] last applied command
        self.counts = {"steps": 0, "fallbacks": 0, "fallbacks_healthy": 0, "fallbacks_fault": 0}
        self.solver_info: dict = dict(self._solver("healthy").info)

    # ------------------------------------------------------------------ setup
    def _solver(self, key):
        """Solver of the healthy model (``"healthy"``) or of stuck rotor ``key`` (cached)."""
        s = self._solvers.get(key)
        if s is None:
            st = self.settings
            nmpc = st.healthy if key == "healthy" else st.fault
            tau_m = self.rotor.tau_m if self.rotor.is_lag else 0.0
            s = cache.solver_for(st.solver, self.params, nmpc, st.ipopt, key, tau_m,
                                 self.model_terms)  # fmt: skip
            self._solvers[key] = s
        return s

    def prepare(self, rotors=(1, 2, 3, 4)) -> None:
        """Build the fault models of ``rotors`` now rather than on their first step.

        A fault model is otherwise built (and, on ``persistent``, compiled) lazily
        inside the first :meth:`fault_step` of its rotor, which then takes ~50 ms.
        """
        for i in rotors:
            self._solver(int(i))

    def reset(self) -> None:
        """Forget warm starts and the previous torque."""
        for s in self._solvers.values():
            s.reset()
        self._tau_prev = np.zeros(3)
        self._last_key = None
        self._prev_ok = False
        self._vel = np.zeros(3)
        self._sq_applied = np.full(4, self.params.Omega_hover**2)

    @property
    def previous_torque(self) -> np.ndarray:
        """Last applied torque [N m] (u(-1) of the next step, unscaled)."""
        return self._tau_prev.copy()

    def set_previous_torque(self, tau: np.ndarray) -> None:
        """Take ``tau`` [N m] as the last applied torque: u(-1) of the next step's cost, when
        another controller applied it (the thrust-direction fault mode taking over)."""
        self._tau_prev = np.array(tau, dtype=float).reshape(3)

    # ------------------------------------------------------------------ steps
    def step(
        self, mode: Mode, eta: np.ndarray, omega: np.ndarray, eta_ref: np.ndarray, T_r: float,
        tau_act: np.ndarray | None = None, vel: np.ndarray | None = None,
    ) -> AttitudeCommand:
        """One step of the NMPC that ``mode`` calls for.

        Healthy: (19)-(21) on roll, pitch and yaw. Fault of ``mode.rotor``: (28)
        and (23)-(24) on roll and pitch; the yaw reference is ignored (yaw is
        given up) and the yaw torque is the prediction (26).

        Parameters
        ----------
        mode : Mode
            Healthy, or the stuck rotor and its estimated squared speed.
        eta, omega : ndarray, shape (3,)
            Measured angles [rad] and body rates [rad/s].
        eta_ref : ndarray, shape (3,)
            Angle references (phi_r, theta_r, psi_r) [rad].
        T_r : float
            Thrust reference [N].
        tau_act : ndarray, shape (3,), optional
            Lag-aware models: predicted actual torques now [N m].
        vel : ndarray, shape (3,), optional
            ``controller.model_terms``: the measured world velocity [m/s], held over the
            horizon (with the squared speeds of the last applied command).
        """
        if vel is not None:
            self._vel = np.asarray(vel, dtype=float)
        if mode.is_fault:
            return self.fault_step(mode.rotor, mode.Omega_alpha_sq, eta, omega, eta_ref[:2], T_r,
                                   tau_act)  # fmt: skip
        return self.healthy_step(eta, omega, eta_ref, T_r, tau_act)

    def healthy_step(
        self, eta: np.ndarray, omega: np.ndarray, eta_ref: np.ndarray, T_r: float,
        tau_act: np.ndarray | None = None,
    ) -> AttitudeCommand:
        """One step of the healthy NMPC (19)-(20) and the speed calculator (21).

        Parameters
        ----------
        eta, omega : ndarray, shape (3,)
            Measured angles [rad] and body rates [rad/s].
        eta_ref : ndarray, shape (3,)
            Angle references (phi_r, theta_r, psi_r) [rad].
        T_r : float
            Thrust reference [N].
        tau_act : ndarray, shape (3,), optional
            Lag-aware models: predicted actual torques now [N m].
        """
        t0 = time.perf_counter()
        ts = self._ts
        res, t1, status = self._run("healthy", eta, omega, eta_ref, T_r, self._tau_prev / ts,
                                    tau_act=tau_act)  # fmt: skip
        if res is not None and res.ok:
            tau = res.u * ts
        else:
            A, c = al.healthy_feasible_set(self.params, T_r)  # (20)
            tau = self._safe(A, c, self._tau_prev, ts)  # D6
        speeds_sq = al.healthy_speeds_sq(self.params, T_r, tau)  # (21)
        return self._finish("healthy", tau, speeds_sq, res, status, t0, t1)

    def fault_step(
        self,
        rotor: int,
        Omega_alpha_sq: float,
        eta: np.ndarray,
        omega: np.ndarray,
        eta_ref2: np.ndarray,
        T_r: float,
        tau_act: np.ndarray | None = None,
    ) -> AttitudeCommand:
        """One step of the NMPC under fault (28) and the speed calculator (23)-(24).

        Parameters
        ----------
        rotor : int
            Stuck rotor i, 1..4.
        Omega_alpha_sq : float
            Estimated squared stuck speed [rpm^2].
        eta, omega : ndarray, shape (3,)
            Measured angles [rad] and body rates [rad/s].
        eta_ref2 : ndarray, shape (2,)
            Roll and pitch references [rad].
        T_r : float
            Thrust reference [N].
        tau_act : ndarray, shape (3,), optional
            Lag-aware models: predicted actual torques now [N m].
        """
        t0 = time.perf_counter()
        ts = self._ts
        fa = self._fa[int(rotor)]
        Oa = float(Omega_alpha_sq)
        u_prev = self._tau_prev[:2] / ts[:2]  # previous roll/pitch torques (also on a switch)
        res, t1, status = self._run(int(rotor), eta, omega, eta_ref2, T_r, u_prev, Oa, tau_act)
        if res is not None and res.ok:
            tau2 = res.u * ts[:2]
        else:
            A, c = al.fault_feasible_set(self.params, fa, T_r, Oa)  # (25)
            tau2 = self._safe(A, c, self._tau_prev[:2], ts[:2])  # D6
        tau = np.empty(3)
        tau[:2] = tau2
        tau[2] = al.uncontrolled_yaw_torque(fa, T_r, tau2, Oa)  # (26)
        speeds_sq = al.fault_speeds_sq(fa, T_r, tau2, Oa)  # (23)-(24)
        return self._finish("fault", tau, speeds_sq, res, status, t0, t1)

    # ------------------------------------------------------------------ internals
    def _run(self, key, eta, omega, ref, T_r, u_prev, Oa=0.0, tau_act=None):
        """Solve the NMPC ``key``; ``(result or None, time after solve, status)``."""
        solver = self._solver(key)
        # the warm start is stale after a mode change or a failure (the controller's rule,
        # shared with the benchmark), and when another controller used this cached solver last
        if cache.claim(solver, self) | starts_cold(self._last_key, key, self._prev_ok):
            solver.reset()
        self._last_key = key
        eta = np.asarray(eta, dtype=float)
        omega = np.asarray(omega, dtype=float)
        ref = np.asarray(ref, dtype=float)
        finite = np.isfinite(eta).all() and np.isfinite(omega).all() and np.isfinite(ref).all()
        if not (finite and np.isfinite(T_r) and np.isfinite(Oa)):
            solver.reset()
            return None, time.perf_counter(), "not solved: non-finite input"
        if abs(eta[1]) >= PITCH_BOUND:  # D13: the model would be infeasible or singular
            solver.reset()
            return None, time.perf_counter(), "not solved: |theta| beyond the model's bound"
        if self.model_terms:  # v and Omega^2 held over the horizon (docs/rotor_drag.md)
            solver.hold(self._vel, self._sq_applied)
        try:
            if self.rotor.is_lag:  # the lag-aware model starts from the predicted torques
                res = solver.solve(eta, omega, ref, float(T_r), u_prev, Oa, tau_act / self._ts)
            else:
                res = solver.solve(eta, omega, ref, float(T_r), u_prev, Oa)
        except Exception as exc:  # D6: a solver error must not stop the run
            stops.check()  # ... but a stop signal that cut the solve short must
            solver.reset()
            return None, time.perf_counter(), f"solver error: {type(exc).__name__}: {exc}"
        stops.check()  # a signal inside IPOPT ends its solve early: a stop, not a failure
        status = res.status
        if (res.converged or res.one_iteration) and not res.ok:
            status += f"; point rejected, constraint violation {res.violation:.2e} > {FEAS_TOL}"
        return res, time.perf_counter(), status

    def _safe(self, A: np.ndarray, c: np.ndarray, prev: np.ndarray, scale: np.ndarray):
        """Safe torque of D6: ``prev`` retracted onto ``{A tau <= c}``."""
        if np.all(c > ZERO_MARGIN * self.params.Omega_max_sq):
            centre = np.zeros(A.shape[1])  # zero torque strictly feasible
        else:
            centre = al.chebyshev_centre(A, c, scale=scale).x
        return al.retract(A, c, prev, centre)

    def _finish(self, mode, tau, speeds_sq, res: SolveResult | None, status, t0, t1):
        """Clip (last defence, D6), remember the torque, count, time."""
        ok = res is not None and res.ok
        speeds = al.speeds_from_sq(self.params, speeds_sq)
        self._tau_prev = tau
        if self.model_terms:
            self._sq_applied = speeds * speeds  # held by the next step's prediction
        self.counts["steps"] += 1
        if not ok:
            self.counts["fallbacks"] += 1
            self.counts[f"fallbacks_{mode}"] += 1
        self._prev_ok = ok  # a failed step makes the next one start cold
        t2 = time.perf_counter()
        if res is not None:
            st = res.timing
            pre = max(0.0, (t1 - t0) - st.total_s)
            timing = SolveTiming(st.update_s + pre, st.solve_s, st.load_s + (t2 - t1), t2 - t0)
        else:
            timing = SolveTiming(t1 - t0, 0.0, t2 - t1, t2 - t0)
        return AttitudeCommand(
            speeds_ref=speeds,
            speeds_ref_sq=speeds * speeds,
            tau=tau,
            mode=mode,
            ok=ok,
            fallback=not ok,
            status=status,
            iterations=res.iterations if res is not None else -1,
            timing=timing,
        )
