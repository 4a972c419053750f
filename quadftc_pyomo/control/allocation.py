"""Speed calculator and feasible torque sets (paper (20)-(26)).

Everything here is plain numpy and in physical units: thrust [N], torques
[N m], squared rotor speeds [rpm^2]. Rotor indices given by the user are
1-based as in the paper.

The feasible sets (20) and (25) are linear in the torques for a given thrust
reference T_r, so they are returned as ``(A, c)`` with the set being
``{tau : A @ tau <= c}``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.params import FaultAllocation, QuadParams


# ------------------------------------------------------------ speed calculator
def healthy_speeds_sq(params: QuadParams, T: float, tau: np.ndarray) -> np.ndarray:
    """Squared rotor-speed references of the healthy speed calculator.

    Parameters
    ----------
    params : QuadParams
    T : float
        Thrust reference T_r [N].
    tau : array_like, shape (3,)
        Torque references (tau_phi, tau_theta, tau_psi) [N m].

    Returns
    -------
    ndarray, shape (4,)
        Omega_r^2 [rpm^2], not clipped.
    """
    u = np.concatenate(([T], np.asarray(tau, dtype=float)))
    return params.M_inv @ u  # (21)


def fault_speeds_sq(
    fa: FaultAllocation, T: float, tau2: np.ndarray, Omega_alpha_sq: float
) -> np.ndarray:
    """Squared rotor-speed references under fault of rotor ``fa.i`` (Proposition 1).

    With u-hat (14) = (T_r, tau_phi, tau_theta) it returns Omega_r (15): the
    three healthy entries Omega_r,!i (16) from (23), entry i the stuck speed (24).

    Parameters
    ----------
    fa : FaultAllocation
        Notation (12)-(13) for the stuck rotor.
    T : float
        Thrust reference T_r [N].
    tau2 : array_like, shape (2,)
        Roll and pitch torque references [N m].
    Omega_alpha_sq : float
        (Estimated) squared stuck speed Omega_{i,alpha}^2 [rpm^2].

    Returns
    -------
    ndarray, shape (4,)
        Omega_r^2 [rpm^2]; entry i is Omega_alpha_sq (24), not clipped.
    """
    u_hat = np.array([T, tau2[0], tau2[1]], dtype=float)
    healthy_sq = fa.M_hat_not_i_inv @ (u_hat - fa.M_hat_i * Omega_alpha_sq)  # (23)
    out = np.empty(4)
    out[fa.i - 1] = Omega_alpha_sq  # (24) stuck rotor gets its stuck speed
    out[list(fa.healthy)] = healthy_sq
    return out


def uncontrolled_yaw_torque(
    fa: FaultAllocation, T: float, tau2: np.ndarray, Omega_alpha_sq: float
) -> float:
    """Yaw torque left over under fault of rotor ``fa.i`` (26) [N m], Proposition 1 ii)."""
    u_hat = np.array([T, tau2[0], tau2[1]], dtype=float)
    return float(4.0 * fa.M4_i * Omega_alpha_sq + fa.yaw_gain @ u_hat)  # (26)


def speeds_from_sq(params: QuadParams, speeds_sq: np.ndarray) -> np.ndarray:
    """Rotor speeds [rpm] from squared speeds, clipped to [0, Omega_max].

    The clip is the last line of defence of the controller: whatever the
    NMPC returned, no reference outside [0, Omega_max] is ever sent.
    """
    return np.sqrt(np.clip(np.asarray(speeds_sq, dtype=float), 0.0, params.Omega_max_sq))


# ------------------------------------------------------------ feasible sets
def healthy_feasible_set(params: QuadParams, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Set S(T_r) of (20) as ``A tau <= c`` with tau = (tau_phi, tau_theta, tau_psi).

    Returns
    -------
    A : ndarray, shape (8, 3)
    c : ndarray, shape (8,)
    """
    G = params.M_inv
    base = G[:, 0] * T  # speeds^2 produced by the thrust alone
    B = G[:, 1:]
    A = np.vstack((B, -B))
    c = np.concatenate((params.Omega_max_sq - base, base))  # (20)
    return A, c


def fault_feasible_set(
    params: QuadParams, fa: FaultAllocation, T: float, Omega_alpha_sq: float
) -> tuple[np.ndarray, np.ndarray]:
    """Set S_i(T_r) of (25) as ``A tau2 <= c`` with tau2 = (tau_phi, tau_theta).

    Returns
    -------
    A : ndarray, shape (6, 2)
    c : ndarray, shape (6,)
    """
    G = fa.M_hat_not_i_inv
    base = G[:, 0] * T - G @ fa.M_hat_i * Omega_alpha_sq
    B = G[:, 1:]
    A = np.vstack((B, -B))
    c = np.concatenate((params.Omega_max_sq - base, base))  # (25)
    return A, c


# ------------------------------------------------------------ safe fallback
@dataclass(frozen=True)
class Centre:
    """Chebyshev centre of a polytope ``A x <= c``.

    ``radius <= 0`` means the set is empty or flat; ``x`` is then the point
    of least worst-case violation.
    """

    x: np.ndarray
    radius: float


def chebyshev_centre(A: np.ndarray, c: np.ndarray, scale: np.ndarray | None = None) -> Centre:
    """Centre of the largest ball inside ``{x : A x <= c}``.

    Parameters
    ----------
    A, c : ndarray
        The polytope.
    scale : ndarray, optional
        Per-coordinate scale; the ball is taken in ``x / scale`` so torques of
        very different magnitudes are treated alike.

    Returns
    -------
    Centre
    """
    from scipy.optimize import linprog

    n = A.shape[1]
    s = np.ones(n) if scale is None else np.asarray(scale, dtype=float)
    As = A * s  # constraints in scaled coordinates z = x / s
    norms = np.linalg.norm(As, axis=1)
    # maximise r s.t. As z + r |a_i| <= c, each row divided by |a_i| (the same LP: rows of
    # (20) are ~Omega_max^2 per unit torque, and HiGHS returned a suboptimal, even
    # infeasible, centre for the thin sets near T_r = 0 or T_max without this; a zero
    # row, 0 <= c_i, is kept as it is); r free so an empty set gives r < 0
    w = np.where(norms > 0.0, norms, 1.0)
    obj = np.zeros(n + 1)
    obj[-1] = -1.0
    res = linprog(
        obj,
        A_ub=np.hstack((As / w[:, None], (norms / w)[:, None])),
        b_ub=np.asarray(c, dtype=float) / w,
        bounds=[(None, None)] * n + [(None, None)],
        method="highs",
    )
    if res.status != 0:  # unbounded cannot happen for a bounded set; be safe
        return Centre(x=np.zeros(n), radius=-np.inf)
    z, r = res.x[:n], res.x[-1]
    return Centre(x=z * s, radius=float(r))


def retract(A: np.ndarray, c: np.ndarray, x: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Move ``x`` along the segment towards ``centre`` until ``A x <= c``.

    With ``centre`` strictly feasible the result is the point of the segment
    [centre, x] closest to ``x`` inside the set (``x`` itself if feasible).
    This is the safe-command retraction of docs/decisions.md (D6).
    """
    x = np.asarray(x, dtype=float)
    d = x - centre
    slack = c - A @ centre
    rate = A @ d
    lam = 1.0
    grow = rate > 0.0
    if np.any(grow):
        lam = min(1.0, float(np.min(np.maximum(slack[grow], 0.0) / rate[grow])))
    return centre + lam * d
