"""Configuration dataclasses shared by all blocks.

A scenario YAML file (see :mod:`quadftc_pyomo.scenario` and docs/scenario.md)
loads into :class:`Scenario`; every block takes only the part it needs.
Defaults are the paper's values (Table 2, Sec. 4) or, where the paper is
silent, the documented choices of docs/decisions.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

SolverPath = Literal["persistent", "rebuild"]
HOLD = "hold"
"""Fault value meaning: stuck at the rotor's actual speed at fault time."""


@dataclass(frozen=True)
class Rates:
    """Sampling rates [Hz] of the multi-rate loop (paper Sec. 4; plant and FDI not given)."""

    plant_hz: float = 1000.0  # RK4 integration rate, docs/decisions.md
    attitude_hz: float = 100.0  # paper Sec. 4: attitude NMPC at 100 Hz
    position_hz: float = 10.0  # paper Sec. 4: FL position controller at 10 Hz
    fdi_hz: float = 1000.0  # Delta_FDI of (32); default: the plant step

    @property
    def dt_plant(self) -> float:
        return 1.0 / self.plant_hz

    @property
    def dt_attitude(self) -> float:
        return 1.0 / self.attitude_hz

    @property
    def dt_position(self) -> float:
        return 1.0 / self.position_hz

    @property
    def dt_fdi(self) -> float:
        return 1.0 / self.fdi_hz


@dataclass(frozen=True)
class NMPCSettings:
    """One attitude NMPC: horizon and weights of (19) or (28).

    Weights are on the scaled variables of docs/decisions.md (D3): angles in
    rad, torques divided by :attr:`QuadParams.torque_scale`. ``Q_eta`` and
    ``Q_dtau`` are diagonals, one entry per controlled axis (3 healthy, 2 fault).
    """

    horizon: int
    Q_eta: tuple[float, ...]
    Q_dtau: tuple[float, ...]
    dt: float = 0.01  # [s] prediction step Delta t of (18); the attitude period

    @property
    def n_axes(self) -> int:
        return len(self.Q_eta)


def healthy_nmpc_defaults() -> NMPCSettings:
    """Table 2, nominal functioning: Q_eta = I_3, Q_dtau = 0.1 I_3, N_p = 5."""
    return NMPCSettings(horizon=5, Q_eta=(1.0, 1.0, 1.0), Q_dtau=(0.1, 0.1, 0.1))


def fault_nmpc_defaults() -> NMPCSettings:
    """Table 2, under fault: Q = I_2, Q_dtau = 0.1 I_2, N_f = 8."""
    return NMPCSettings(horizon=8, Q_eta=(1.0, 1.0), Q_dtau=(0.1, 0.1))


@dataclass(frozen=True)
class IpoptSettings:
    """Options passed to IPOPT on both solve paths."""

    max_iter: int = 100
    tol: float = 1e-8
    acceptable_tol: float = 1e-6
    print_level: int = 0


@dataclass(frozen=True)
class PositionGains:
    """FL position controller (17) gains and limits (paper: not given; see docs/)."""

    kp: tuple[float, float, float] = (4.0, 4.0, 4.0)  # [1/s^2] position gain per axis x, y, z
    kd: tuple[float, float, float] = (4.0, 4.0, 4.0)  # [1/s] velocity gain per axis
    eps_max: float = float(np.deg2rad(30.0))  # [rad] |phi_r|, |theta_r| limit of (17)
    T_max_ratio: float = 0.9  # [-] T_max of (17) as a fraction of 4 K_T Omega_max^2
    # "position": invert (1b)-(2) at the position rate, as the paper; "attitude": hold v at
    # the position rate but redo the yaw-dependent inversion every attitude step (D14)
    inversion: str = "position"


@dataclass(frozen=True)
class ControllerSettings:
    """Attitude and position control settings."""

    solver: SolverPath = "persistent"
    healthy: NMPCSettings = field(default_factory=healthy_nmpc_defaults)
    fault: NMPCSettings = field(default_factory=fault_nmpc_defaults)
    ipopt: IpoptSettings = field(default_factory=IpoptSettings)
    position: PositionGains = field(default_factory=PositionGains)


@dataclass(frozen=True)
class FDISettings:
    """FDI module (29)-(43)."""

    enabled: bool = True
    beta: float = 1e-2  # [-] threshold ratio of (42), paper Sec. 4


@dataclass(frozen=True)
class FaultEvent:
    """From time ``t`` on, rotor ``rotor`` is stuck.

    ``alpha`` is the stuck speed as a fraction of Omega_max (9), or
    :data:`HOLD` for "stuck at its speed at fault time". A later event
    replaces an earlier one (at most one rotor stuck at a time).
    """

    t: float  # [s]
    rotor: int  # 1..4
    alpha: float | str  # [-] in [0, 1], or "hold"


@dataclass(frozen=True)
class TrajectorySettings:
    """Reference trajectory; see docs/trajectory.md."""

    kind: str = "paper"
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class NoiseSettings:
    """Measurement model (paper: not given). Default: exact state feedback."""

    gyro_std: float = 0.0  # [rad/s] white noise on the body rates seen by FDI and NMPC
    seed: int = 0


@dataclass(frozen=True)
class Scenario:
    """A whole closed-loop run, as loaded from a scenario YAML file."""

    name: str
    duration: float  # [s]
    description: str = ""
    rates: Rates = field(default_factory=Rates)
    trajectory: TrajectorySettings = field(default_factory=TrajectorySettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    fdi: FDISettings = field(default_factory=FDISettings)
    faults: tuple[FaultEvent, ...] = ()
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    source: str = field(default="", compare=False)  # file it was read from, for messages
