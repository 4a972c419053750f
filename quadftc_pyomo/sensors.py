"""Measurement model between the plant and the controller of Fig. 1.

The paper feeds the exact state back (it names measurement errors as future
work). :class:`Sensor` is where errors enter: today white noise on the body
rates (``noise.gyro_std``), seeded by ``noise.seed``.

Two blocks read the gyro on their own clocks: the attitude NMPC every control
step and the FDI at the end of every FDI period. Where both fall on the same
instant, each gets its own reading (two samples of a noisy gyro), drawn in a
fixed order, FDI first: the draws of a run depend on the seed and the rates
only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import state as S
from .config import NoiseSettings


@dataclass(frozen=True)
class Measurement:
    """What the controller is given at one instant.

    Attributes
    ----------
    t : float
        Time of the measurement [s].
    pos, vel : ndarray, shape (3,)
        Position [m] and velocity [m/s] in the world frame.
    eta : ndarray, shape (3,)
        Roll, pitch, yaw [rad].
    omega : ndarray, shape (3,)
        Body rates read by the attitude controller [rad/s].
    omega_fdi : ndarray, shape (3,), optional
        Body rates read by the FDI, when it has a reading of its own; default
        ``omega``.
    """

    t: float
    pos: np.ndarray
    vel: np.ndarray
    eta: np.ndarray
    omega: np.ndarray
    omega_fdi: np.ndarray | None = None

    @property
    def fdi_rates(self) -> np.ndarray:
        """Body rates for the FDI [rad/s]."""
        return self.omega if self.omega_fdi is None else self.omega_fdi

    def state(self) -> np.ndarray:
        """The measurement as a state vector in the order of :mod:`quadftc_pyomo.state`."""
        return S.make_state(self.pos, self.vel, self.eta, self.omega)

    @classmethod
    def exact(cls, t: float, x: np.ndarray) -> Measurement:
        """The exact measurement of state ``x`` at time ``t`` (the paper's assumption)."""
        return cls(float(t), S.pos(x).copy(), S.vel(x).copy(), S.eta(x).copy(),
                   S.omega(x).copy())  # fmt: skip


class Sensor:
    """Exact position, velocity and angles; body rates with white noise.

    Parameters
    ----------
    noise : NoiseSettings
        ``gyro_std`` [rad/s] per axis and the ``seed`` of the random stream.
    """

    def __init__(self, noise: NoiseSettings) -> None:
        self.gyro_std = float(noise.gyro_std)
        self._rng = np.random.default_rng(noise.seed)

    def _gyro(self, x: np.ndarray) -> np.ndarray:
        w = S.omega(x)
        return w + self._rng.normal(0.0, self.gyro_std, 3) if self.gyro_std > 0 else w

    def measure(self, t: float, x: np.ndarray, *, fdi: bool = False,
                attitude: bool = True) -> Measurement:  # fmt: skip
        """Measure state ``x`` at time ``t``.

        Parameters
        ----------
        t : float
            Time [s].
        x : ndarray, shape (12,)
            True state.
        fdi, attitude : bool
            Which gyro readings are due now (:meth:`FaultTolerantController.reads_due
            <quadftc_pyomo.ftc.FaultTolerantController.reads_due>`); the FDI's is drawn first.

        Returns
        -------
        Measurement
        """
        w_fdi = self._gyro(x) if fdi else None
        w = self._gyro(x) if attitude else S.omega(x)
        return Measurement(float(t), S.pos(x), S.vel(x), S.eta(x), w, w_fdi)
