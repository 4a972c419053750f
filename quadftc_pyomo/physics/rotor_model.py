"""Rotor dynamics: the first-order motor lag the paper leaves out (its (7) is instant).

One home for the lag, shared by the plant (:class:`~quadftc_pyomo.physics.plant.Plant`),
the lag-aware NMPC models (:mod:`quadftc_pyomo.control.nmpc.lag`) and the lag-aware FDI
(through :class:`RotorPredictor` in the controller). Each rotor follows

    dOmega/dt = (sat(Omega_r) - Omega) / tau_m,

with sat() of (8). Over a step h with the reference held (zero-order hold) it
is solved exactly: Omega(t + h) = s + (Omega(t) - s) exp(-h / tau_m), s the
saturated reference (forward Euler over a 10 ms step would be unstable for
tau_m < 5 ms). A stuck rotor is not lagged: its speed is the stuck value.
``tau_m = 0`` is the paper's instant rotor. See docs/real_motors.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

TAU_M_MAX = 0.5
"""[s] largest motor time constant accepted: 7x the slowest published small-quadcopter
value (72 ms); beyond it the vehicle is not flown at a 10 ms attitude period."""

RotorModelKind = Literal["instant", "lag"]


def decay(h: float, tau_m: float) -> float:
    """exp(-h / tau_m), the fraction of a speed error left after ``h`` [s]; 0 if instant."""
    return 0.0 if tau_m == 0.0 else math.exp(-h / tau_m)


def mean_weight(h: float, tau_m: float) -> float:
    """Weight c of the initial value in the mean over [0, h] of a lagged signal.

    For y(t) = s + (y0 - s) exp(-t / tau_m), the mean over [0, h] is
    c y0 + (1 - c) s with c = (tau_m / h) (1 - exp(-h / tau_m)); 0 if instant.
    """
    return 0.0 if tau_m == 0.0 else tau_m / h * (1.0 - math.exp(-h / tau_m))


def check_tau_m(tau_m: float, name: str = "tau_m") -> float:
    """``tau_m`` as a float, or ValueError naming ``name`` and the range [0, TAU_M_MAX]."""
    t = float(tau_m)
    if not (math.isfinite(t) and 0.0 <= t <= TAU_M_MAX):
        raise ValueError(f"{name} must be a finite number in [0, {TAU_M_MAX}] s, got {tau_m!r}")
    return t


def lag_speeds(speeds: np.ndarray, target: np.ndarray, h: float, tau_m: float) -> np.ndarray:
    """Speeds after ``h`` [s] of the lag towards ``target`` (exact), [rpm]."""
    a = decay(h, tau_m)
    return target + (speeds - target) * a


def mean_sq_speeds(speeds: np.ndarray, target: np.ndarray, h: float, tau_m: float) -> np.ndarray:
    """Mean over [0, h] of Omega(t)^2 along the lag from ``speeds`` to ``target`` [rpm^2].

    With e = Omega(0) - s: Omega^2 = s^2 + 2 s e exp(-t/tau_m) + e^2 exp(-2t/tau_m),
    whose mean is s^2 + 2 s e c(h, tau_m) + e^2 c(h, tau_m / 2), c of :func:`mean_weight`.
    The thrust and torques (11) averaged over the step are M of this.
    """
    e = speeds - target
    return target * target + 2.0 * target * e * mean_weight(h, tau_m) \
        + e * e * mean_weight(h, 0.5 * tau_m)


@dataclass(frozen=True)
class RotorModel:
    """What the controller assumes about its rotors.

    Attributes
    ----------
    kind : {"instant", "lag"}
        ``instant``: the paper's (7); ``lag``: first-order lag of time constant ``tau_m``.
    tau_m : float
        Assumed motor time constant [s]; > 0 for ``lag``, ignored for ``instant``.
    """

    kind: RotorModelKind = "instant"
    tau_m: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("instant", "lag"):
            raise ValueError(f"rotor_model must be 'instant' or 'lag', got {self.kind!r}")
        check_tau_m(self.tau_m)
        if self.kind == "lag" and not self.tau_m > 0.0:
            raise ValueError("rotor_model 'lag' needs a positive tau_m (the controller's "
                             f"assumed motor time constant), got {self.tau_m!r}")

    @property
    def is_lag(self) -> bool:
        return self.kind == "lag"


INSTANT = RotorModel()
"""The paper's rotors (7)."""


class RotorPredictor:
    """The controller's prediction of the actual rotor speeds (they are not measured).

    Fed the references it sends, once per plant period, it passes them through
    the assumed rotor model. The lag-aware FDI compares the observed torque with
    the torque of these speeds, and the lag-aware NMPC starts its prediction
    from their torques. A rotor declared stuck (:meth:`hold`) is not lagged: its
    predicted speed is its reference, the estimate (24).

    Parameters
    ----------
    model : RotorModel
    Omega_max : float
        [rpm], for sat() of (8).
    dt : float
        Plant period [s] (one call of :meth:`advance`).
    speeds0 : array_like, shape (4,)
        Speeds at the start [rpm] (the hover speed when a run starts at rest).
    """

    def __init__(self, model: RotorModel, Omega_max: float, dt: float,
                 speeds0: np.ndarray) -> None:  # fmt: skip
        self.model = model
        self.Omega_max = float(Omega_max)
        self.dt = float(dt)
        self._speeds = np.clip(np.asarray(speeds0, dtype=float), 0.0, self.Omega_max)
        self.stuck: int | None = None
        self._rate = np.zeros(4)  # mean d(Omega^2)/dt over the last period [rpm^2/s]

    @property
    def speeds(self) -> np.ndarray:
        """Predicted actual speeds now [rpm] (a copy)."""
        return self._speeds.copy()

    @property
    def rate_sq(self) -> np.ndarray:
        """Mean d(Omega^2)/dt of the predicted speeds over the last period [rpm^2/s] (a copy).

        An assumed tau_m-hat against the true tau_m makes the actual squared
        speeds differ from the predicted ones by this rate, low-passed, times
        (tau_m-hat - tau_m) (docs/fdi.md, D15).
        """
        return self._rate.copy()

    def hold(self, rotor: int | None, speed: float | None = None) -> None:
        """Declare ``rotor`` (1-based) stuck at ``speed`` [rpm], or none stuck (None)."""
        self.stuck = rotor
        if rotor is not None and speed is not None:
            self._speeds[rotor - 1] = min(max(float(speed), 0.0), self.Omega_max)

    def advance(self, refs: np.ndarray) -> np.ndarray:
        """One plant period with ``refs`` [rpm] held; mean squared speeds over it [rpm^2]."""
        target = np.clip(np.asarray(refs, dtype=float), 0.0, self.Omega_max)  # (8)
        if self.stuck is not None:
            self._speeds[self.stuck - 1] = target[self.stuck - 1]  # not lagged
        tau = self.model.tau_m if self.model.is_lag else 0.0
        mean_sq = mean_sq_speeds(self._speeds, target, self.dt, tau)
        new = lag_speeds(self._speeds, target, self.dt, tau)
        self._rate = (new * new - self._speeds * self._speeds) / self.dt  # mean over the step
        self._speeds = new
        return mean_sq
