"""Reference trajectory xi_r(t) of the position controller (paper Sec. 4).

The paper only asks for a "feasible smooth trajectory which respects the
maximum rotor speed and other initial/final conditions", with yaw reference 0.
Our choice, its formula and the reason for its timing are in docs/trajectory.md.

Every trajectory here is a start point plus a sum of rest-to-rest "septic
smooth steps", one axis each::

    p_a(t) = p0_a + sum_k D_k s((t - t0_k) / T_k),
    s(u) = 35 u^4 - 84 u^5 + 70 u^6 - 20 u^7 on [0, 1], 0 before, 1 after.

s has zero first, second and third derivatives at u = 0 and u = 1, so each
step, and the sum, is C3 in time (continuous jerk) and at rest at both ends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .config import TrajectorySettings
from .params import QuadParams
from .state import make_state

# ------------------------------------------------------------ the paper trajectory
PAPER_START = (0.0, 0.0, 1.0)
"""[m] start (and hover) point of the "paper" trajectory."""

PAPER_STEPS = (
    # axis, t0 [s], T [s], D [m]
    (0, 0.0, 2.2, 0.70),  # x: 0 -> 0.7 m, at rest from 2.2 s
    (1, 0.2, 2.0, 0.50),  # y: 0 -> 0.5 m, at rest from 2.2 s
    (2, 0.0, 3.4, 0.45),  # z: 1 -> 1.45 m; peak deceleration at 0.7236 T = 2.46 s
)
"""Septic steps of the "paper" trajectory; see docs/trajectory.md for the 2.5 s design."""

_S_COEF = (35.0, -84.0, 70.0, -20.0)  # s(u) = sum c_j u^(j+4)


def _smooth_step(u: float) -> tuple[float, float, float]:
    """s(u), s'(u), s''(u) of the septic smooth step (derivatives w.r.t. u)."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2 = u * u
    u3 = u2 * u
    s = u2 * u2 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3)
    ds = 140.0 * u3 * (1.0 - u) ** 3  # s' = 140 u^3 (1 - u)^3
    dds = 420.0 * u2 * (1.0 - u) ** 2 * (1.0 - 2.0 * u)  # s'' = 420 u^2 (1-u)^2 (1-2u)
    return s, ds, dds


@dataclass(frozen=True)
class RefPoint:
    """Reference at one instant.

    Attributes
    ----------
    pos : ndarray, shape (3,)
        xi_r [m].
    vel : ndarray, shape (3,)
        d xi_r / dt [m/s].
    acc : ndarray, shape (3,)
        d^2 xi_r / dt^2 [m/s^2], the feed-forward of the position controller.
    psi : float
        Yaw reference psi_r [rad]; 0 in the paper (Sec. 4).
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    psi: float = 0.0


@dataclass(frozen=True)
class SmoothStep:
    """One rest-to-rest move of ``D`` metres along ``axis`` during [t0, t0 + T]."""

    axis: int  # 0, 1, 2 for x, y, z
    t0: float  # [s] start
    T: float  # [s] length
    D: float  # [m] displacement

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f"SmoothStep.axis must be 0, 1 or 2, got {self.axis!r}")
        if not self.T > 0.0:
            raise ValueError(f"SmoothStep.T must be > 0, got {self.T!r}")


class Trajectory:
    """A start point plus a sum of :class:`SmoothStep` moves; call it with a time.

    Parameters
    ----------
    start : sequence of 3 floats
        Position at t = 0 [m]; the vehicle starts there in hover, at rest.
    steps : sequence of SmoothStep
    duration : float
        Length of the run [s]. The formula is defined for every t (before the
        first step it is the start point, after the last one the end point);
        ``duration`` only records how long the run is.
    kind : str
        Name, for messages and logs.
    """

    def __init__(
        self, start: Sequence[float], steps: Sequence[SmoothStep], duration: float, kind: str
    ) -> None:
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"trajectory duration must be a positive number, got {duration!r}")
        self.start = np.array(start, dtype=float)
        if self.start.shape != (3,) or not np.all(np.isfinite(self.start)):
            raise ValueError(f"trajectory start must be 3 finite numbers, got {start!r}")
        self.steps = tuple(steps)
        self.duration = float(duration)
        self.kind = kind

    def __call__(self, t: float) -> RefPoint:
        """Reference at time ``t`` [s]."""
        pos = self.start.copy()
        vel = np.zeros(3)
        acc = np.zeros(3)
        for st in self.steps:
            s, ds, dds = _smooth_step((t - st.t0) / st.T)
            pos[st.axis] += st.D * s
            vel[st.axis] += st.D * ds / st.T
            acc[st.axis] += st.D * dds / st.T**2
        return RefPoint(pos=pos, vel=vel, acc=acc, psi=0.0)

    @property
    def joins(self) -> tuple[float, ...]:
        """Times where a step starts or ends [s], sorted (where C3 is to be checked)."""
        return tuple(sorted({st.t0 for st in self.steps} | {st.t0 + st.T for st in self.steps}))

    @property
    def end(self) -> float:
        """Time after which the reference is at rest at its final point [s]."""
        return max((st.t0 + st.T for st in self.steps), default=0.0)

    def initial_state(self) -> np.ndarray:
        """Plant state at t = 0: at the start point, level, at rest (12,)."""
        return make_state(pos=self(0.0).pos)

    def __repr__(self) -> str:
        return f"Trajectory(kind={self.kind!r}, duration={self.duration}, steps={len(self.steps)})"


# ------------------------------------------------------------ factory
def _check_keys(settings: TrajectorySettings, allowed: set[str]) -> None:
    unknown = sorted(set(settings.params) - allowed)
    if unknown:
        raise ValueError(
            f"trajectory kind {settings.kind!r}: unknown parameter(s) {unknown}; "
            f"allowed: {sorted(allowed) or 'none'}"
        )


def make_trajectory(settings: TrajectorySettings, duration: float) -> Trajectory:
    """Build the reference trajectory of a scenario.

    Parameters
    ----------
    settings : TrajectorySettings
        ``kind`` "paper" (no parameters) or "hover" (``params = {"position":
        [x, y, z]}`` in m, a constant reference).
    duration : float
        Run length [s], > 0. For "paper" the motion is on a fixed time base
        and ends at 3.4 s: a run longer than that ends in hover at the final
        point, a shorter run sees the beginning of the same reference (so a
        shortened smoke test follows the full run). See docs/trajectory.md.

    Returns
    -------
    Trajectory
    """
    if settings.kind == "paper":
        _check_keys(settings, set())
        steps = [SmoothStep(axis=a, t0=t0, T=T, D=D) for a, t0, T, D in PAPER_STEPS]
        return Trajectory(PAPER_START, steps, duration, "paper")
    if settings.kind == "hover":
        _check_keys(settings, {"position"})
        if "position" not in settings.params:
            raise ValueError("trajectory kind 'hover' needs params.position = [x, y, z] (m)")
        position = settings.params["position"]
        try:
            start = [float(v) for v in position]
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"trajectory 'hover': position must be 3 numbers, got {position!r}"
            ) from exc
        if len(start) != 3:
            raise ValueError(f"trajectory 'hover': position must be 3 numbers, got {position!r}")
        return Trajectory(start, [], duration, "hover")
    raise ValueError(f"unknown trajectory kind {settings.kind!r}; allowed: 'hover', 'paper'")


def hover_equivalent_speeds(params: QuadParams, ref: RefPoint) -> np.ndarray:
    """Equal rotor speeds giving the thrust the reference asks for, with zero torques.

    T = m ||acc + g e_z|| (1b), shared equally: Omega_i = sqrt(T / (4 K_T)) (5)-(6).

    Parameters
    ----------
    params : QuadParams
    ref : RefPoint

    Returns
    -------
    ndarray, shape (4,)
        Rotor speeds [rpm].
    """
    a = np.asarray(ref.acc, dtype=float)
    T = params.m * math.sqrt(a[0] ** 2 + a[1] ** 2 + (a[2] + params.g) ** 2)  # (1b)
    return np.full(4, math.sqrt(T / (4.0 * params.K_T)))  # (5)-(6), tau = 0
