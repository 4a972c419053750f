"""Pyomo models of the two attitude NMPCs: healthy (19)-(20), under fault (23)-(28).

Each model is built once; everything that changes from one control step to the
next is a mutable Param (see :data:`STEP_PARAMS`). Torques are scaled by
:attr:`QuadParams.torque_scale` (docs/decisions.md, D3); the cost reading is D4
and the pitch bound D13 of docs/nmpc.md.

Component names shared by both models (the solve paths rely on them):

========== ============================ =====================================
name       index                        meaning
========== ============================ =====================================
``u``      (s, a), s < N, a controlled  scaled torque tau_a(s) / torque_scale_a
``u_psi``  s < N (fault only)           scaled yaw torque of (26)
``eta``    (s, 0..2), s <= N            predicted angles [rad]
``omega``  (s, 0..2), s <= N            predicted body rates [rad/s]
``u_act``  (s, 0..2), s <= N (lag only) scaled actual (lagged) torques
========== ============================ =====================================

With ``tau_m > 0`` (the lag-aware option, docs/real_motors.md) the torques
``u``/``u_psi`` are the *commands*, the feasible sets (20), (25) bind them, and
the torques acting in (18b) follow them through the first-order rotor lag of
:mod:`quadftc_pyomo.physics.rotor_model`, from ``u_act0`` (the controller's predicted
actual torques, a mutable Param). ``tau_m = 0`` builds the paper's models.

Stage-indexed components have the stage as their first index, over ``m.K``
(states, 0..N) or ``m.Kin`` (inputs, 0..N-1); the warm start shifts them.
"""

from __future__ import annotations

import numpy as np
import pyomo.environ as pyo

from ...physics.consumers import ATTITUDE_PREDICTION, declare
from ...physics.dynamics import (
    NEEDS,
    NUMPY,
    Context,
    body_torque,
    euler_rates,
    invert_translation,
    pyomo_ops,
    rotation,
    thrust_axis,
)
from ...physics.params import FaultAllocation, QuadParams
from ...physics.rotor_model import decay, mean_weight
from ...spec.config import NMPCSettings

PITCH_BOUND = float(np.deg2rad(80.0))
"""[rad] bound on every predicted pitch angle, keeps tan and 1/cos of (4) finite (D13)."""

STEP_PARAMS = ("eta_meas", "omega_meas", "eta_ref", "T_r", "u_prev", "Omega_alpha_sq", "u_act0",
               "vel_hold", "sq_hold")
"""Mutable Params updated at every step (``Omega_alpha_sq`` only in the fault model,
``u_act0`` only in the lag-aware ones, ``vel_hold`` and ``sq_hold`` only in the models
built with ``held=True``, the option ``controller.model_terms``)."""


HEALTHY_NMPC = declare("healthy NMPC", "(18)-(20)", __name__, **ATTITUDE_PREDICTION)
"""The healthy model's prediction (18) (as the SQP/persistent NLP compiled from it,
:data:`.casadi_compile.SQP_NLP`): body torques of the terms it can evaluate at the
predicted eta(s), omega(s) enter (18b)."""
FAULT_NMPC = declare("fault NMPC", "(18), (23)-(28)", __name__, **ATTITUDE_PREDICTION)
"""The fault model's prediction (18) with the yaw torque (26); terms as the healthy one."""
_HELD = {**ATTITUDE_PREDICTION, "provides": NEEDS,
         "note": "option `controller.model_terms`: v and Omega^2 held over the horizon at the "
                 "measured velocity and the last applied command's squared speeds"}
HEALTHY_NMPC_HELD = declare("healthy NMPC, controller.model_terms", "(18)-(20)", __name__,
                            **_HELD)
"""The healthy model built with ``held=True``: the terms that need the velocity and the rotor
speeds (rotor drag, induced inflow) evaluated at the held ``vel_hold``, ``sq_hold``."""
FAULT_NMPC_HELD = declare("fault NMPC, controller.model_terms", "(18), (23)-(28)", __name__,
                          **_HELD)
"""The fault model built with ``held=True``: the yaw prediction (26)/(28) with the rotor
drag's yaw damping -k_d L^2 r sum Omega_i at the predicted yaw rate r(s)."""
ROLLOUT = declare("numpy rollout", "(18)", __name__, **ATTITUDE_PREDICTION,
                  note="the cold-start guess of both models (rollout_guess)")
"""The numpy Euler step (18) of the cold-start guess, with the models' terms."""


# ------------------------------------------------------------------ numpy helpers
def W_matrix(eta: np.ndarray) -> np.ndarray:
    """Angular-rate matrix W(eta) of (4): column j is :func:`~.dynamics.euler_rates` of e_j."""
    return np.array([euler_rates(NUMPY, eta, np.eye(3)[j]) for j in range(3)]).T  # (4)


def euler_step(
    params: QuadParams, dt: float, eta: np.ndarray, omega: np.ndarray, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One step of the prediction model (18), with the corrected (18b) (D2).

    Parameters
    ----------
    params : QuadParams
    dt : float
        Prediction step [s].
    eta, omega : ndarray, shape (3,)
        Angles [rad] and body rates [rad/s] at stage s.
    tau : ndarray, shape (3,)
        Torques [N m] at stage s.

    Returns
    -------
    eta_next, omega_next : ndarray, shape (3,)
    """
    ctx = Context(eta=tuple(eta), omega=tuple(omega))
    tau = body_torque(NUMPY, params, tuple(tau), ctx, ROLLOUT.terms(params))  # + modelled terms
    eta_next = eta + dt * np.array(euler_rates(NUMPY, eta, omega))  # (18a), W of (4)
    omega_next = omega + dt * np.array(rotation(params, omega, tau))  # (18b), D2
    return eta_next, omega_next


# ------------------------------------------------------------------ model parts
def _declare_states(m: pyo.ConcreteModel, N: int, n_ctrl: int) -> None:
    """Sets, step Params and state Vars common to both models."""
    m.N = N
    m.K = pyo.RangeSet(0, N)  # state stages
    m.Kin = pyo.RangeSet(0, N - 1)  # input stages
    m.A = pyo.RangeSet(0, 2)  # axes phi/theta/psi, x/y/z
    m.C = pyo.RangeSet(0, n_ctrl - 1)  # controlled axes
    m.eta_meas = pyo.Param(m.A, mutable=True, initialize=0.0)  # eta(k) [rad]
    m.omega_meas = pyo.Param(m.A, mutable=True, initialize=0.0)  # omega(k) [rad/s]
    m.eta_ref = pyo.Param(m.C, mutable=True, initialize=0.0)  # eta_r(k) [rad]
    m.T_r = pyo.Param(mutable=True, initialize=0.0)  # thrust reference T_r(k) [N]
    m.u_prev = pyo.Param(m.C, mutable=True, initialize=0.0)  # u(-1), scaled (D4)

    def _eta_bounds(m, s, a):
        return (-PITCH_BOUND, PITCH_BOUND) if a == 1 else (None, None)  # D13

    m.eta = pyo.Var(m.K, m.A, bounds=_eta_bounds, initialize=0.0)
    m.omega = pyo.Var(m.K, m.A, initialize=0.0)


def _declare_dynamics(m: pyo.ConcreteModel, params: QuadParams, dt: float, tau) -> None:
    """Prediction model (18) and initial condition, ``tau(m, s, a)`` in N m.

    Written with :mod:`~quadftc_pyomo.physics.dynamics` in its Pyomo form; the body
    torques of the added terms the model evaluates (:data:`HEALTHY_NMPC`,
    :data:`FAULT_NMPC`) join ``tau`` at the predicted eta(s), omega(s).
    """
    m.dt = dt  # [s] Delta t of (18)
    ops = pyomo_ops()
    held = getattr(m, "held", False)
    if held:  # controller.model_terms: the consumers that are given v and Omega^2, held
        terms = (HEALTHY_NMPC_HELD if m.kind == "healthy" else FAULT_NMPC_HELD).terms(params)
        vel, sq = _declare_held(m, params)
    else:
        terms = (HEALTHY_NMPC if m.kind == "healthy" else FAULT_NMPC).terms(params)
        vel = sq = None
    rates, accel = {}, {}
    for s in m.Kin:
        eta = (m.eta[s, 0], m.eta[s, 1], m.eta[s, 2])
        omega = (m.omega[s, 0], m.omega[s, 1], m.omega[s, 2])
        torque = body_torque(ops, params, tuple(tau(m, s, a) for a in m.A),
                             Context(eta=eta, omega=omega, vel=vel, sq_speeds=sq),
                             terms)  # fmt: skip
        rates[s] = euler_rates(ops, eta, omega)  # W(eta(s)) omega(s) of (4)
        accel[s] = rotation(params, omega, torque)  # (18b) corrected (D2)

    def _eta_dyn(m, s, a):  # (18a): eta(s+1) = eta(s) + dt W(eta(s)) omega(s)
        return m.eta[s + 1, a] - m.eta[s, a] - dt * rates[s][a] == 0  # (18a), W of (4)

    def _omega_dyn(m, s, a):  # (18b) corrected (D2)
        return m.omega[s + 1, a] - m.omega[s, a] - dt * accel[s][a] == 0

    m.eta_dyn = pyo.Constraint(m.Kin, m.A, rule=_eta_dyn)  # (18a)
    m.omega_dyn = pyo.Constraint(m.Kin, m.A, rule=_omega_dyn)  # (18b)
    m.eta_init = pyo.Constraint(m.A, rule=lambda m, a: m.eta[0, a] - m.eta_meas[a] == 0)  # eta(0)
    m.omega_init = pyo.Constraint(
        m.A, rule=lambda m, a: m.omega[0, a] - m.omega_meas[a] == 0
    )  # omega(0) = omega(k), (19)


def _declare_held(m: pyo.ConcreteModel, params: QuadParams) -> tuple[tuple, tuple]:
    """The held velocity and squared speeds of ``controller.model_terms`` (mutable Params).

    The attitude model predicts neither: the world velocity [m/s] is held at its
    measurement and the squared rotor speeds [rpm^2] at the last applied command over the
    whole horizon (a documented approximation, docs/rotor_drag.md). Initialised to rest at
    hover (a positive speed: sqrt of (R1) is not differentiable at 0).
    """
    m.R4 = pyo.RangeSet(0, 3)
    m.vel_hold = pyo.Param(m.A, mutable=True, initialize=0.0)  # v(k) [m/s]
    m.sq_hold = pyo.Param(m.R4, mutable=True, initialize=params.Omega_hover**2)  # [rpm^2]
    return (tuple(m.vel_hold[a] for a in m.A), tuple(m.sq_hold[j] for j in m.R4))


def _declare_torque_path(m: pyo.ConcreteModel, params: QuadParams, dt: float, tau_m: float,
                         cmd) -> None:  # fmt: skip
    """Dynamics (18) driven by the scaled commands ``cmd(m, s, a)``: directly (the
    paper's instant rotors, ``tau_m = 0``) or through the rotor lag."""
    ts = params.torque_scale
    if tau_m > 0.0:
        acting = _declare_rotor_lag(m, dt, tau_m, cmd)
        _declare_dynamics(m, params, dt, lambda m, s, a: ts[a] * acting(m, s, a))
    else:
        _declare_dynamics(m, params, dt, lambda m, s, a: ts[a] * cmd(m, s, a))


def _declare_rotor_lag(m: pyo.ConcreteModel, dt: float, tau_m: float, cmd):
    """Lagged actual torques (lag-aware option); returns the torque acting over stage s.

    Exact discretisation of the lag on squared speeds, hence on the torques
    M[1:] Omega^2 (a stuck rotor's constant share is a fixed point of it):
    u_act(s+1) = a u_act(s) + (1 - a) cmd(s), a = exp(-dt / tau_m), and the
    mean over the stage, c u_act(s) + (1 - c) cmd(s), drives (18b).
    ``cmd(m, s, a)`` is the scaled commanded torque.
    """
    a_dec, c_mean = decay(dt, tau_m), mean_weight(dt, tau_m)
    m.tau_m = tau_m  # [s] assumed motor time constant
    m.u_act0 = pyo.Param(m.A, mutable=True, initialize=0.0)  # predicted actual torques, scaled
    m.u_act = pyo.Var(m.K, m.A, initialize=0.0)

    def _lag(m, s, a):
        return m.u_act[s + 1, a] - a_dec * m.u_act[s, a] - (1.0 - a_dec) * cmd(m, s, a) == 0

    m.u_act_dyn = pyo.Constraint(m.Kin, m.A, rule=_lag)  # rotor lag, docs/real_motors.md
    m.u_act_init = pyo.Constraint(m.A, rule=lambda m, a: m.u_act[0, a] - m.u_act0[a] == 0)
    return lambda m, s, a: c_mean * m.u_act[s, a] + (1.0 - c_mean) * cmd(m, s, a)


def _state_error(m: pyo.ConcreteModel, params: QuadParams | None, objective: str):
    """``error(m, s, c)``: the c-th error of the state term at stage s.

    ``angles``: eta_c(s) - eta_ref_c, the paper's (19)/(28). The thrust-direction fault
    models (docs/thrust_direction.md) read ``eta_ref`` as the demanded horizontal thrust
    direction (n_x, n_y) of (TD2): ``thrust_dir`` compares the horizontal part of the
    predicted body z axis n(eta(s)) with it (TD3); ``thrust_dir_inversion`` compares roll
    and pitch with the inversion (17) of that direction at the predicted yaw psi(s) (TD4).
    Both turn the body-frame reference with the yaw predicted inside the horizon.
    """
    if objective == "angles":
        return lambda m, s, c: m.eta[s, c] - m.eta_ref[c]
    ops = pyomo_ops()
    eta = {s: (m.eta[s, 0], m.eta[s, 1], m.eta[s, 2]) for s in m.K}
    if objective == "thrust_dir":
        n = {s: thrust_axis(ops, eta[s]) for s in m.K}  # R e_z of (2) at eta(s), (TD3)
        return lambda m, s, c: n[s][c] - m.eta_ref[c]
    if objective != "thrust_dir_inversion" or params is None:
        raise ValueError(f"unknown NMPC objective {objective!r}")
    # (TD4): the acceleration g n / n_z has the direction n, so (17)'s inversion of it at
    # psi(s) gives the roll and pitch that point the thrust along n at that yaw
    nx, ny = m.eta_ref[0], m.eta_ref[1]
    nz = ops.sqrt(1.0 - nx * nx - ny * ny)  # |n_h| <= sin(eps_max) < 1 (TD2)
    acc = (params.g * nx / nz, params.g * ny / nz, 0.0)
    ref = {s: invert_translation(ops, params, acc, eta[s][2])[1:] for s in m.K}
    return lambda m, s, c: m.eta[s, c] - ref[s][c]


def _declare_objective(m: pyo.ConcreteModel, settings: NMPCSettings,
                       params: QuadParams | None = None) -> None:  # fmt: skip
    """Cost (19)/(28) in the reading ``settings.cost_reading`` (D4 of docs/nmpc.md), or
    (TD5) of the thrust-direction models (its state term :func:`_state_error`).

    ``d4``: state term over s = 1..N, increments from u(-1), the torque applied
    before. ``literal``: (19) as printed, state term over s = 0..N-1 (eta(N) not
    weighted), increments tau(s+1) - tau(s) within the horizon only, no link to
    the torque applied before; the printed last increment tau(N) - tau(N-1)
    involves a torque no constraint or state uses, so it is 0 at the optimum and left out.
    """
    Q = settings.Q_eta
    R = settings.Q_dtau
    literal = settings.cost_reading == "literal"
    N = len(m.Kin)
    error = _state_error(m, params, getattr(settings, "objective", "angles"))

    def _cost(m):
        states = range(0, N) if literal else range(1, N + 1)
        state = sum(
            Q[c] * error(m, s, c) ** 2 for s in states for c in m.C
        )  # (19)/(28) state term, s = 1..N (D4) or 0..N-1 (as printed); (TD3)/(TD4)
        inc = sum(
            R[c] * (m.u[s, c] - (m.u_prev[c] if s == 0 else m.u[s - 1, c])) ** 2
            for s in m.Kin
            if not (literal and s == 0)
            for c in m.C
        )  # (19)/(28) increment term, u(-1) = previous applied torque (D4) or none (as printed)
        return state + inc

    m.cost = pyo.Objective(rule=_cost, sense=pyo.minimize)


# ------------------------------------------------------------------ healthy NMPC
def build_healthy_model(
    params: QuadParams, settings: NMPCSettings, tau_m: float = 0.0, held: bool = False
) -> pyo.ConcreteModel:
    """Healthy attitude NMPC (19)-(20).

    Parameters
    ----------
    params : QuadParams
    settings : NMPCSettings
        Horizon N_p, diagonal weights on (phi, theta, psi), prediction step.
    tau_m : float
        Assumed motor time constant [s]; > 0 adds the rotor lag (lag-aware option).
    held : bool
        Option ``controller.model_terms``: the Params ``vel_hold``, ``sq_hold`` and the
        terms that need them (:data:`HEALTHY_NMPC_HELD`).

    Returns
    -------
    pyomo.environ.ConcreteModel
        With ``m.kind = "healthy"``, ``m.rotor = None``.
    """
    if settings.n_axes != 3 or len(settings.Q_dtau) != 3:
        raise ValueError("healthy NMPC needs 3 weights in Q_eta and Q_dtau")
    N = int(settings.horizon)
    ts = params.torque_scale
    m = pyo.ConcreteModel(name="healthy_nmpc")
    m.kind, m.rotor, m.held = "healthy", None, bool(held)
    _declare_states(m, N, 3)

    # ---- decision variables: scaled torques u(s) = tau(s) / torque_scale (D3)
    m.u = pyo.Var(m.Kin, m.C, initialize=0.0)

    # ---- dynamics (18), through the rotor lag in the lag-aware option
    _declare_torque_path(m, params, settings.dt, tau_m, lambda m, s, a: m.u[s, a])

    # ---- constraints (20): 0 <= M^-1 [T_r; tau(s)] / Omega_max^2 <= 1
    G = params.M_inv / params.Omega_max_sq
    coef = G[:, 1:] * ts  # per scaled torque, entries +-1/2 or 0

    def _torque_set(m, s, j):
        body = G[j, 0] * m.T_r + sum(float(coef[j, a]) * m.u[s, a] for a in m.C)
        return pyo.inequality(0.0, body, 1.0)  # (20)

    m.R = pyo.RangeSet(0, 3)  # rotors, 0-based
    m.torque_set = pyo.Constraint(m.Kin, m.R, rule=_torque_set)  # (20)

    # ---- objective (19)
    _declare_objective(m, settings)
    return m


# ------------------------------------------------------------------ fault NMPC
def build_fault_model(
    params: QuadParams, settings: NMPCSettings, rotor: int, tau_m: float = 0.0,
    held: bool = False,
) -> pyo.ConcreteModel:
    """Attitude NMPC under fault (23)-(28) for stuck rotor ``rotor`` (1-based).

    With ``settings.objective`` other than ``angles`` it is the thrust-direction model of
    docs/thrust_direction.md: the same prediction (TD1) (the yaw of (26) and the terms),
    the cost (TD5) on the thrust direction (TD3) or on (17) at the predicted yaw (TD4).

    Parameters
    ----------
    params : QuadParams
    settings : NMPCSettings
        Horizon N_f, diagonal weights on (phi, theta).
    rotor : int
        Stuck rotor i, 1..4.
    tau_m : float
        Assumed motor time constant [s]; > 0 adds the rotor lag of the healthy
        rotors (lag-aware option; the stuck one is held).
    held : bool
        Option ``controller.model_terms``: the Params ``vel_hold``, ``sq_hold`` and the
        terms that need them (:data:`FAULT_NMPC_HELD`): the yaw prediction with the drag's
        yaw damping.

    Returns
    -------
    pyomo.environ.ConcreteModel
        With ``m.kind = "fault"``, ``m.rotor = rotor`` and the extra mutable
        Param ``m.Omega_alpha_sq`` [rpm^2].
    """
    if settings.n_axes != 2 or len(settings.Q_dtau) != 2:
        raise ValueError("fault NMPC needs 2 weights in Q_eta and Q_dtau (roll, pitch)")
    fa = FaultAllocation.for_rotor(params, rotor)
    N = int(settings.horizon)
    ts = params.torque_scale
    objective = getattr(settings, "objective", "angles")
    tag = "fault_nmpc" if objective == "angles" else "thrust_dir_nmpc"  # docs/thrust_direction.md
    m = pyo.ConcreteModel(name=f"{tag}_rotor{rotor}")
    m.kind, m.rotor, m.held = "fault", rotor, bool(held)
    _declare_states(m, N, 2)
    m.Omega_alpha_sq = pyo.Param(mutable=True, initialize=0.0)  # Omega_{i,alpha}^2 [rpm^2]

    # ---- decision variables: scaled roll/pitch torques; the yaw torque follows (26)
    m.u = pyo.Var(m.Kin, m.C, initialize=0.0)
    m.u_psi = pyo.Var(m.Kin, initialize=0.0)

    # ---- dynamics (18), yaw torque from (26), through the rotor lag in the lag-aware option
    def _cmd(m, s, a):
        return m.u[s, a] if a < 2 else m.u_psi[s]

    _declare_torque_path(m, params, settings.dt, tau_m, _cmd)
    _declare_yaw_prediction(m, fa, ts)  # (26)

    # ---- constraints (25): 0 <= Mhat_!i^-1 ([T_r; tau2] - Mhat_i Omega_a^2) / Om_max^2 <= 1
    _declare_fault_set(m, params, fa, ts)  # (25)

    # ---- objective (28): phi, theta only; yaw is predicted, not penalised; or the thrust
    # direction against the demanded one (TD3)-(TD5), docs/thrust_direction.md
    _declare_objective(m, settings, params)
    return m


def _declare_yaw_prediction(m: pyo.ConcreteModel, fa: FaultAllocation, ts: np.ndarray) -> None:
    """The uncontrolled yaw torque (26) as a constraint on ``u_psi`` (scaled)."""
    k = fa.yaw_gain  # M_{4,!i} Mhat_!i^-1, per [T, tau_phi, tau_theta]
    c_alpha = 4.0 * fa.M4_i / ts[2]  # (26) 4 M_{4,i}, scaled

    def _yaw(m, s):
        pred = (
            c_alpha * m.Omega_alpha_sq
            + k[0] / ts[2] * m.T_r
            + sum(float(k[1 + a] * ts[a] / ts[2]) * m.u[s, a] for a in m.C)
        )
        return m.u_psi[s] - pred == 0  # (26)

    m.yaw_torque = pyo.Constraint(m.Kin, rule=_yaw)  # (26)


def _declare_fault_set(m: pyo.ConcreteModel, params: QuadParams, fa: FaultAllocation,
                       ts: np.ndarray) -> None:  # fmt: skip
    """The set (25) of the three healthy rotors on the scaled roll/pitch torques."""
    G = fa.M_hat_not_i_inv / params.Omega_max_sq
    g_alpha = G @ fa.M_hat_i
    coef = G[:, 1:] * ts[:2]

    def _torque_set(m, s, j):
        body = (
            G[j, 0] * m.T_r
            - float(g_alpha[j]) * m.Omega_alpha_sq
            + sum(float(coef[j, a]) * m.u[s, a] for a in m.C)
        )
        return pyo.inequality(0.0, body, 1.0)  # (25)

    m.R = pyo.RangeSet(0, 2)  # the three healthy rotors, fa.healthy order
    m.torque_set = pyo.Constraint(m.Kin, m.R, rule=_torque_set)  # (25)


# ------------------------------------------------------------------ initial guess
def rollout_guess(
    params: QuadParams,
    m: pyo.ConcreteModel,
    eta0: np.ndarray,
    omega0: np.ndarray,
    u_const: np.ndarray,
    T_r: float,
    Omega_alpha_sq: float = 0.0,
) -> dict[str, np.ndarray]:
    """Cold-start guess: hold ``u_const`` over the horizon and roll out (18).

    Parameters
    ----------
    params : QuadParams
    m : ConcreteModel
        A model of :func:`build_healthy_model` or :func:`build_fault_model`.
    eta0, omega0 : ndarray, shape (3,)
        Measured state.
    u_const : ndarray, shape (n_controlled,)
        Scaled torque held constant (usually the previous applied one).
    T_r, Omega_alpha_sq : float
        Thrust reference [N] and squared stuck speed [rpm^2] (fault model).

    Returns
    -------
    dict
        ``u`` (N, n_c), ``eta`` and ``omega`` (N+1, 3), ``u_psi`` (N,) for faults,
        ``u_act`` (N+1, 3) for the lag-aware models (from the Param ``u_act0``).
        The rollout stops growing where the pitch would leave the bound (D13).
    """
    N = m.N
    ts = params.torque_scale
    tau = np.zeros(3)
    tau[: len(u_const)] = np.asarray(u_const) * ts[: len(u_const)]
    out: dict[str, np.ndarray] = {"u": np.tile(np.asarray(u_const, float), (N, 1))}
    if m.kind == "fault":
        fa = FaultAllocation.for_rotor(params, m.rotor)
        u_hat = np.array([T_r, tau[0], tau[1]])
        tau[2] = 4.0 * fa.M4_i * Omega_alpha_sq + fa.yaw_gain @ u_hat  # (26)
        out["u_psi"] = np.full(N, tau[2] / ts[2])
    eta = np.zeros((N + 1, 3))
    omega = np.zeros((N + 1, 3))
    eta[0], omega[0] = eta0, omega0
    acting = _lag_rollout(m, tau / ts, out) if hasattr(m, "u_act") else None
    for s in range(N):
        e, w = euler_step(params, m.dt, eta[s], omega[s], tau if acting is None else acting[s] * ts)
        if not np.all(np.isfinite(e)) or abs(e[1]) > 0.95 * PITCH_BOUND:
            e, w = eta[s].copy(), omega[s].copy()
        eta[s + 1], omega[s + 1] = e, w
    out["eta"], out["omega"] = eta, omega
    return out


def _lag_rollout(m: pyo.ConcreteModel, cmd: np.ndarray, out: dict) -> np.ndarray:
    """Lagged torques of the guess (scaled): ``out["u_act"]`` and the acting ones per stage."""
    a_dec, c_mean = decay(m.dt, m.tau_m), mean_weight(m.dt, m.tau_m)
    ua = np.zeros((m.N + 1, 3))
    ua[0] = [pyo.value(m.u_act0[a]) for a in m.A]
    for s in range(m.N):
        ua[s + 1] = a_dec * ua[s] + (1.0 - a_dec) * cmd
    out["u_act"] = ua
    return c_mean * ua[:-1] + (1.0 - c_mean) * cmd
