"""Can the vehicle fly a reference, healthy or with a stuck rotor? (docs/feasibility.md)

One computation serves two ends: the scenario validation refuses a trajectory
the vehicle cannot fly (:func:`check_flyable`, before any run), and a fault
campaign draws the analytic boundary of its heatmaps (:func:`alpha_range`,
:func:`harmless`). The chain is

    reference -> FL inversion (1b)-(2) -> angle references eta_r(t)
              -> thrust T and torques tau = J omega' + omega x J omega (3b)
              -> squared rotor speeds by (21) (healthy) or (23)-(24) (rotor i stuck).

Approximations (docs/feasibility.md): perfect tracking (the FL feedback terms,
the 10 Hz hold of the FL references and the NMPC transients are ignored); the
inversion at the reference yaw psi_r; eta_r differentiated by central
differences of step :data:`DIFF_STEP`. The check of a scenario
(:func:`flyable_problem`) samples the 10 ms grid and, on top of it, every piece
of the reference (a septic step, a waypoint leg, a ramp, a lap) with
:data:`PIECE_SAMPLES` points across its own time scale, with a difference step
at most 1 / :data:`PIECE_SAMPLES` of it (:func:`flyable_grid`): a move much
shorter than 10 ms is seen. Under fault the yaw is uncontrolled
(28), so by default the roll/pitch torque demand may point any way in the body
frame (``yaw="any"``); the gyroscopic torque of the yaw spin is ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..control.fdi import threshold
from ..control.position import invert_acceleration
from ..physics.consumers import declare
from ..physics.dynamics import NUMPY, Context, added_wrench, invert_translation, torque_from_rates
from ..physics.params import ROTORS, FaultAllocation, QuadParams
from ..spec.config import FDISettings

DEMAND_STEP = 0.01  # [s] grid of the checks: the paper's attitude period (Sec. 4)
DIFF_STEP = 1e-3  # [s] central-difference step on the angle references
ROUNDING = 1e-12  # [-] of (Omega / Omega_max)^2: rounding of M^-1 products, far below a rotor's
DEFAULT_BETA = FDISettings().beta  # [-] threshold ratio of (42), paper Sec. 4
PIECE_SAMPLES = 64  # [-] points across the time scale of each piece of a reference
MAX_PIECE_POINTS = 4096  # [-] points of one piece at most (a ramp of many short laps)
EDGE = 1e-5  # [-] of a piece's time scale: where its ends are sampled, inside and outside
EDGE_MIN = 1e-7  # [s] closest sample to an end (rounding of the differences beyond)

FEASIBILITY = declare(
    "feasibility", "(1b), (3b), (6), (21), (25)", __name__,
    provides=("eta", "omega", "vel", "sq_speeds"),
    uses=("mixer", "translation", "gyroscopic", "rotor_torques"),
    skips={"euler_rates": "its inverse, from the reference's angle rates"},
    note="terms at the reference (eta_r, omega_r, v_r) and the healthy allocation's squared "
         "speeds (21), iterated: their force changes T, not eta_r")
"""The demand of a reference under perfect tracking: the added terms, evaluated on the
reference (eta_r, omega_r, v_r) and at the squared speeds of the healthy speed calculator
(21) for that demand (iterated :data:`TERM_PASSES` times), are taken off the rotors'
demand: their body torques off tau, their world force off m (acc + g e_z) in T. The tilt
the force would ask for is left out (eta_r stays the inversion of the acceleration)."""

TERM_PASSES = 3
"""Passes of the fixed point speeds -> terms -> demand -> speeds (the terms are a few
percent of the demand: each pass shrinks the change by about that factor)."""

__all__ = ["Demand", "demand", "healthy_speeds_sq", "check_flyable", "alpha_range", "harmless",
           "time_grid", "flyable_grid", "flyable_problem", "DEMAND_STEP", "DIFF_STEP",
           "PIECE_SAMPLES"]


@dataclass(frozen=True)
class Demand:
    """What a reference asks of the vehicle on a time grid.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times [s].
    u : ndarray, shape (N, 4)
        Columns T [N], tau_phi, tau_theta, tau_psi [N m] (the wrench u of (6));
        NaN where the reference accelerates downwards at g or more.
    eta : ndarray, shape (N, 3)
        Angle references (phi_r, theta_r, psi_r) [rad] of the FL inversion.
    """

    t: np.ndarray
    u: np.ndarray
    eta: np.ndarray

    @property
    def T(self) -> np.ndarray:
        return self.u[:, 0]

    @property
    def tau_phi(self) -> np.ndarray:
        return self.u[:, 1]

    @property
    def tau_theta(self) -> np.ndarray:
        return self.u[:, 2]

    @property
    def tau_psi(self) -> np.ndarray:
        return self.u[:, 3]


def time_grid(t0: float, t1: float, step: float = DEMAND_STEP) -> np.ndarray:
    """[t0, t1] in steps of at most ``step`` [s], both ends included."""
    n = max(1, math.ceil((t1 - t0) / step - 1e-9))
    return np.linspace(float(t0), float(t1), n + 1)


def _inversion(params: QuadParams, trajectory, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thrust [N] and eta_r [rad] of the FL inversion of ``trajectory(t).acc`` (no limits (17))."""
    T, eta = np.full(len(t), np.nan), np.full((len(t), 3), np.nan)
    for k, tk in enumerate(t):
        ref = trajectory(float(tk))
        eta[k, 2] = ref.psi
        if ref.acc[2] + params.g > 0.0:  # else no upward thrust gives this acceleration
            T[k], eta[k, 0], eta[k, 1] = invert_acceleration(params, ref.acc, ref.psi)
    return T, eta


def _inversion_arrays(params: QuadParams, trajectory, t: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_inversion` on whole arrays (``trajectory.sample``): the check of a scenario."""
    acc, psi = trajectory.sample(t)
    az = acc[:, 2] + params.g
    up = az > 0.0  # else no upward thrust gives this acceleration
    T, eta = np.full(len(t), np.nan), np.full((len(t), 3), np.nan)
    eta[:, 2] = psi
    T[up], eta[up, 0], eta[up, 1] = invert_translation(
        NUMPY, params, (acc[up, 0], acc[up, 1], acc[up, 2]), psi[up])  # (1b), as (17)
    return T, eta


def _body_rates(eta: np.ndarray, deta: np.ndarray, ddeta: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """omega and omega' [rad/s, rad/s^2] from Euler angles and their rates: (3a) inverted."""
    phi, th = eta[:, 0], eta[:, 1]
    dphi, dth, dpsi = deta.T
    ddphi, ddth, ddpsi = ddeta.T
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th)
    w = np.column_stack([dphi - st * dpsi,  # inverse of W(eta) of (4)
                         cf * dth + sf * ct * dpsi,
                         -sf * dth + cf * ct * dpsi])
    dw = np.column_stack([
        ddphi - ct * dth * dpsi - st * ddpsi,
        -sf * dphi * dth + cf * ddth + cf * dphi * ct * dpsi - sf * st * dth * dpsi
        + sf * ct * ddpsi,
        -cf * dphi * dth - sf * ddth - sf * dphi * ct * dpsi - cf * st * dth * dpsi
        + cf * ct * ddpsi])
    return w, dw


def demand(params: QuadParams, trajectory, t: np.ndarray, h=DIFF_STEP, *,
           arrays: bool = False) -> Demand:  # fmt: skip
    """Thrust and torques a reference asks for on the grid ``t``, under perfect tracking.

    Parameters
    ----------
    params : QuadParams
    trajectory : callable
        ``trajectory(t) -> RefPoint`` [m, m/s, m/s^2, rad].
    t : array_like, shape (N,)
        Times [s].
    h : float or array_like, shape (N,)
        Central-difference step [s] (per point).
    arrays : bool
        Evaluate the reference on whole arrays (``trajectory.sample``; the same
        formulas, rounded differently): the fast path of the scenario check.

    Returns
    -------
    Demand
        T = m ||acc + g e_z|| (1b); eta_r from the inversion of (1b)-(2) at psi_r;
        tau = J omega' + omega x J omega (3b) with omega from eta_r and its
        central differences (step ``h``).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    invert = _inversion_arrays if arrays else _inversion
    if np.ndim(h):
        h = np.asarray(h, dtype=float)
        T, eta = invert(params, trajectory, t)
        _, eta_m = invert(params, trajectory, t - h)
        _, eta_p = invert(params, trajectory, t + h)
        hc = h[:, None]
        w, dw = _body_rates(eta, (eta_p - eta_m) / (2 * hc), (eta_p - 2 * eta + eta_m) / hc**2)
    else:
        T, eta = invert(params, trajectory, t)
        _, eta_m = invert(params, trajectory, t - h)
        _, eta_p = invert(params, trajectory, t + h)
        w, dw = _body_rates(eta, (eta_p - eta_m) / (2 * h), (eta_p - 2 * eta + eta_m) / h**2)
    tau = torque_from_rates(params, w.T, dw.T)  # (3b): J omega' = -omega x J omega + tau
    u = np.column_stack([T, *tau])
    terms = FEASIBILITY.terms(params)
    if terms:  # the rotors give the demand less the added terms' wrench on the reference
        u = _less_terms(params, trajectory, t, eta, w, u, terms)
    return Demand(t=t, u=u, eta=eta)


def _less_terms(params: QuadParams, trajectory, t: np.ndarray, eta: np.ndarray,
                w: np.ndarray, u_rigid: np.ndarray, terms) -> np.ndarray:
    """The rotors' demand (T, tau) less the terms' wrench, at the speeds it asks for.

    The terms are evaluated at the reference and at the healthy allocation's squared
    speeds (21) of the demand, clipped to [0, Omega_max^2]; :data:`TERM_PASSES` passes
    of that fixed point. Their torque comes off tau; their world force F off the thrust:
    T = ||m (acc + g e_z) - F|| (1b).

    Two approximations, both second order at the trajectory's speeds (the terms are a few
    per cent of the demand): after the fault the speeds are still the healthy allocation's,
    not the fault allocation's (23) with the rotor stuck; and T is the norm of the needed
    force, with eta left at the inversion of the reference (not tilted by F).
    """
    refs = [trajectory(float(tk)) for tk in t]
    vel = np.array([r.vel for r in refs]).T
    need = np.array([[r.acc[0], r.acc[1], r.acc[2] + params.g] for r in refs]) * params.m
    u = u_rigid
    for _ in range(TERM_PASSES):
        sq = np.clip(np.nan_to_num(u @ params.M_inv.T, nan=0.0), 0.0, params.Omega_max_sq)
        ctx = Context(eta=tuple(eta.T), omega=tuple(w.T), vel=tuple(vel), sq_speeds=tuple(sq.T))
        force, extra = added_wrench(NUMPY, params, ctx, terms)
        T = u_rigid[:, 0]
        if force is not None:
            T = np.linalg.norm(need - np.column_stack(np.broadcast_arrays(*force)), axis=1)
            T = np.where(np.isnan(u_rigid[:, 0]), np.nan, T)
        tau = u_rigid[:, 1:]
        if extra is not None:
            tau = tau - np.column_stack(np.broadcast_arrays(*extra))
        u = np.column_stack([T, tau])
    return u


def healthy_speeds_sq(params: QuadParams, dem: Demand) -> np.ndarray:
    """Squared rotor speeds [rpm^2] (N, 4) of the healthy speed calculator, not clipped."""
    return dem.u @ params.M_inv.T  # (21) Omega_r^2 = M^-1 u_r


def check_flyable(params: QuadParams, trajectory, t_grid: np.ndarray, h=DIFF_STEP) -> str | None:
    """None if the healthy rotors can fly ``trajectory`` on ``t_grid``, else why (one line).

    The message names the first time and the rotor (the worst one at that time)
    at which (21) leaves [0, Omega_max]. ``h``: the difference step, per point
    (:func:`flyable_grid`).
    """
    dem = demand(params, trajectory, t_grid, h, arrays=True)
    bad_T = np.flatnonzero(~np.isfinite(dem.T))
    if bad_T.size:
        return (f"not flyable: at t = {dem.t[bad_T[0]]:.3f} s the reference accelerates "
                f"downwards at g or more, which no upward thrust gives (docs/feasibility.md)")
    q = healthy_speeds_sq(params, dem) / params.Omega_max_sq  # [-] (Omega / Omega_max)^2
    excess = np.maximum(q - 1.0, -q)  # > 0 outside [0, 1]
    rows = np.flatnonzero(excess.max(axis=1) > 0.0)
    if not rows.size:
        return None
    k = rows[0]
    j = int(np.argmax(excess[k]))
    return (f"not flyable by this vehicle: at t = {dem.t[k]:.3f} s rotor {j + 1} would need "
            f"Omega^2 = {q[k, j]:.4g} Omega_max^2, outside [0, Omega_max] (healthy speeds (21) "
            "of the reference's thrust and torques; docs/feasibility.md)")


def _alpha_sq_bounds(c_lo: np.ndarray, c_hi: np.ndarray, d: np.ndarray
                     ) -> tuple[float, float]:
    """Range of a = alpha^2 with 0 <= c - d a <= 1 for every row of c in [c_lo, c_hi] (23).

    Bounds are widened by :data:`ROUNDING`, so that a rotor at exactly 0 or
    Omega_max by (23) (e.g. the opposite rotor at alpha = 0 in hover) is inside.
    """
    lo, hi = 0.0, 1.0
    c_lo, c_hi = c_lo + ROUNDING, c_hi - ROUNDING
    for j, dj in enumerate(d):
        if abs(dj) < 1e-12:  # this rotor does not see the stuck one
            ok = np.all(c_lo[:, j] >= 0.0) and np.all(c_hi[:, j] <= 1.0)
            lo, hi = (lo, hi) if ok else (1.0, 0.0)
            continue
        a_zero, a_full = c_lo[:, j] / dj, (c_hi[:, j] - 1.0) / dj  # a at Omega^2 = 0, Omega_max^2
        if dj > 0.0:
            lo, hi = max(lo, float(a_full.max())), min(hi, float(a_zero.min()))
        else:
            lo, hi = max(lo, float(a_zero.max())), min(hi, float(a_full.min()))
    return lo, hi


def alpha_range(params: QuadParams, trajectory, rotor: int, t0: float, t1: float, *,
                yaw: Literal["any", "reference"] = "any", step: float = DEMAND_STEP
                ) -> tuple[float, float] | None:
    """Stuck values alpha of ``rotor`` for which hover and the demand over [t0, t1] are
    reachable by the three healthy rotors inside [0, Omega_max] under (23)-(25).

    Parameters
    ----------
    params : QuadParams
    trajectory : callable
        ``trajectory(t) -> RefPoint``.
    rotor : int
        Stuck rotor, 1..4.
    t0, t1 : float
        Window of the demand [s] (e.g. from the fault time to the end of the run).
    yaw : {"any", "reference"}
        ``any``: the roll/pitch torque demand may point any way in the body
        frame (the yaw is uncontrolled under fault (28)); ``reference``: as at psi_r.
    step : float
        Grid step [s].

    Returns
    -------
    (alpha_lo, alpha_hi) or None
        The interval of alpha in [0, 1] (the set is an interval: (23) is affine in
        alpha^2), or None if no stuck value works.
    """
    fa = FaultAllocation.for_rotor(params, rotor)
    dem = demand(params, trajectory, time_grid(t0, t1, step))
    u_hat = np.vstack([[params.m * params.g, 0.0, 0.0], dem.u[:, :3]])  # hover, then (14)
    if not np.all(np.isfinite(u_hat)):
        return None
    G = fa.M_hat_not_i_inv / params.Omega_max_sq  # to squared ratios (Omega / Omega_max)^2
    if yaw == "any":  # |tau_2| in any direction: G[:, 1:] tau_2 spans +- |G[j, 1:]| |tau_2|
        c = np.outer(u_hat[:, 0], G[:, 0])
        spread = np.outer(np.hypot(u_hat[:, 1], u_hat[:, 2]), np.linalg.norm(G[:, 1:], axis=1))
    elif yaw == "reference":
        c, spread = u_hat @ G.T, 0.0  # (23) first term
    else:
        raise ValueError(f"yaw must be 'any' or 'reference', got {yaw!r}")
    d = fa.M_hat_not_i_inv @ fa.M_hat_i  # (23) second term per unit of alpha^2 Omega_max^2
    lo, hi = _alpha_sq_bounds(c - spread, c + spread, d)
    if lo > hi:
        return None
    return math.sqrt(lo), math.sqrt(hi)


def harmless(params: QuadParams, trajectory, rotor: int, alpha: float, t, *,
             beta: float = DEFAULT_BETA) -> bool:
    """True if ``rotor`` stuck at ``alpha`` makes no residual at the times ``t``.

    The healthy loop keeps asking rotor i for Omega_{i,r} of (21); stuck at
    alpha Omega_max it leaves E||d|| = sqrt(2) |alpha^2 Omega_max^2 - Omega_{i,r}^2| (36),
    under the threshold gamma of (42) when |alpha^2 - (Omega_{i,r} / Omega_max)^2| <= beta:
    not detected and not needed (the C2 finding). Pass the fault time, or a grid
    from the fault time to the end of the run for "harmless for the rest of the run".
    """
    if rotor not in ROTORS:
        raise ValueError(f"rotor must be one of 1, 2, 3, 4, got {rotor!r}")
    dem = demand(params, trajectory, t)
    ref_sq = np.clip(healthy_speeds_sq(params, dem)[:, rotor - 1], 0.0, params.Omega_max_sq)
    residual = math.sqrt(2.0) * np.abs(alpha**2 * params.Omega_max_sq - ref_sq)  # (36)
    return bool(np.all(residual <= threshold(params, beta)))  # (41)-(42)


def flyable_grid(trajectory, t_end: float, step: float = DEMAND_STEP
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and difference steps [s] on which a reference is checked over [0, t_end].

    The grid of ``step`` (both ends included) plus, for each piece of the reference
    (``trajectory.pieces``: a septic step, a waypoint leg, a ramp, a lap), at least
    :data:`PIECE_SAMPLES` points across it, one per 1 / :data:`PIECE_SAMPLES` of its
    time scale (at most :data:`MAX_PIECE_POINTS`). The difference step of a point is
    :data:`DIFF_STEP`, or 1 / :data:`PIECE_SAMPLES` of the time scale of the shortest
    piece within :data:`DIFF_STEP` of it: a move of 8 ms is sampled, and differenced,
    on its own scale. The references are C3: the torque demand may jump where two
    pieces join (the snap does), so each end of a piece is also sampled just inside
    and just outside (:data:`EDGE` of its scale), with a difference stencil on one side.
    """
    t_end = float(t_end)
    grid = time_grid(0.0, t_end, step)
    ts, hs = [grid], [np.full(len(grid), DIFF_STEP)]
    pieces = [(max(0.0, a), min(t_end, b), s) for a, b, s in trajectory.pieces]
    pieces = [p for p in pieces if p[1] > p[0]]
    for a, b, scale in pieces:
        n = min(MAX_PIECE_POINTS, max(PIECE_SAMPLES, math.ceil(PIECE_SAMPLES * (b - a) / scale)))
        ts.append(np.linspace(a, b, n + 1))
        hs.append(np.full(n + 1, DIFF_STEP))
        e = min(max(EDGE * scale, EDGE_MIN), 0.25 * scale)
        edges = np.array([a - e, a + e, b - e, b + e])
        keep = (edges >= 0.0) & (edges <= t_end)
        ts.append(edges[keep])
        hs.append(np.full(int(keep.sum()), 0.5 * e))  # the stencil stays on one side
    t, h = np.concatenate(ts), np.concatenate(hs)
    order = np.lexsort((h, t))  # by time, the smallest step first
    t, h = t[order], h[order]
    first = np.r_[True, np.diff(t) > 0.0]
    t, h = t[first], h[first]
    for a, b, scale in pieces:
        fine = scale / PIECE_SAMPLES
        if fine < DIFF_STEP:
            lo, hi = np.searchsorted(t, (a - DIFF_STEP, b + DIFF_STEP))
            h[lo:hi] = np.minimum(h[lo:hi], fine)
    return t, h


_checked: dict[str, tuple[str, str] | None] = {}  # flyable_problem per reference, vehicle, length


def flyable_problem(scenario) -> tuple[str, str] | None:
    """("trajectory", why) when the scenario's vehicle cannot fly its reference over the
    scenario's duration (:func:`flyable_grid`), else None.

    Remembered per trajectory section, vehicle and duration: the cases of a
    campaign that change only their faults are checked once.
    """
    from ..control.trajectory import make_trajectory

    key = repr((scenario.trajectory, scenario.vehicle, float(scenario.duration)))
    if key not in _checked:
        traj = make_trajectory(scenario.trajectory, scenario.duration)
        t, h = flyable_grid(traj, scenario.duration)
        why = check_flyable(scenario.vehicle.params(), traj, t, h)
        if len(_checked) >= 256:
            _checked.clear()
        _checked[key] = ("trajectory", why) if why else None
    return _checked[key]
