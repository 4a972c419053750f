"""Configuration dataclasses shared by all blocks, and the scenario schema they declare.

A scenario YAML file (see :mod:`quadftc_pyomo.scenario` and docs/scenario.md)
loads into :class:`Scenario`; every block takes only the part it needs.
Defaults are the paper's values (Table 2, Sec. 4) or, where the paper is
silent, the documented choices of docs/decisions.md.

Each YAML key is declared once, in its field's metadata (``key(...)``): type,
allowed range, sanity bound, unit, doc and source of the default. Validation,
``config.yaml`` and the key tables of docs/scenario.md are derived from it
(:mod:`quadftc_pyomo.schema`); the real special cases are explicit below:
axis-keyed weights and gains, ``eps_max`` given in degrees, the hover checks of
the vehicle and of ``T_max_ratio``, the rates' integer multiples, ``hold``, the
fault and waypoint order, and ``fdi.enabled`` (replaced by ``fdi.mode``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from .params import QuadParams
from .rotor_model import TAU_M_MAX, RotorModelKind
from .schema import (
    Also,
    Bound,
    Choice,
    Integer,
    Items,
    Key,
    Number,
    OrWord,
    PerAxis,
    Ref,
    Section,
    Text,
    Variant,
    Vector,
    derived,
    key,
)

SolverPath = Literal["persistent", "rebuild", "sqp", "rti"]  # docs/nmpc.md, nmpc/solvers.PATHS
TrajectoryKind = Literal["paper", "hover", "steps", "waypoints", "circle", "lemniscate"]
FDIMode = Literal["paper", "observe", "oracle"]  # issue 10: the FTC, FDI off, the fault known
InversionRate = Literal["position", "attitude"]  # D14: where the FL inversion (1b)-(2) is redone
CostReading = Literal["d4", "literal"]  # D4: two readings of the cost (19), (28)
HOLD = "hold"
"""Fault value meaning: stuck at the rotor's actual speed at fault time."""

HEALTHY_AXES = ("phi", "theta", "psi")  # (19): roll, pitch, yaw controlled
FAULT_AXES = ("phi", "theta")  # (28): yaw uncontrolled under fault
POSITION_AXES = ("x", "y", "z")
MAX_PIECES = 1000  # [-] moves or waypoints of a trajectory: each is checked on its own scale
MAX_DURATION = 600.0  # [s] longest run accepted: flights of minutes (docs/scenario.md, Bounds)

# Sanity bounds inside each key's domain, each far beyond any use here (docs/scenario.md, Bounds)
RATE_BOUND = Bound(1e-3, 1e6, "sanity bound: from one step per 1000 s to 1 us steps; "
                   "a run's cost is bounded too")
WEIGHT_BOUND = Bound(None, 1e6, "sanity bound: weights act on scaled variables of order 1")
GAIN_BOUND = Bound(None, 1e6, "sanity bound: poles of 1000 rad/s and beyond")
NOISE_BOUND = Bound(None, 10.0, "sanity bound: 570 deg/s per sample")
ANGLE_NOISE_BOUND = Bound(None, 1.0, "sanity bound: 57 deg per sample")
POS_NOISE_BOUND = Bound(None, 100.0, "sanity bound: 100 m (m/s) per sample")
POSITION_BOUND = Bound(-1e4, 1e4, "sanity bound: 10 km from the origin")
TIME_BOUND = Bound(None, 1e4, "sanity bound: far beyond the longest run (600 s)")


def _degrees(rad: float) -> float:
    """rad -> deg, rounded to 12 digits when that reads back to the same rad (30, not 30.000..4)."""
    deg = math.degrees(rad)
    short = float(f"{deg:.12g}")
    return short if math.radians(short) == rad else deg


@dataclass(frozen=True)
class Rates:
    """Sampling rates [Hz] of the multi-rate loop (paper Sec. 4; plant and FDI not given)."""

    plant_hz: float = field(default=1000.0, metadata=key(  # RK4 integration rate
        Number(0.0, lo_open=True, unit="Hz", bound=RATE_BOUND), unit="Hz",
        doc="plant RK4 step", source="docs/decisions.md (paper: not given)"))
    attitude_hz: float = field(default=100.0, metadata=key(
        Number(0.0, lo_open=True, unit="Hz", bound=RATE_BOUND), unit="Hz",
        doc="attitude NMPC rate", source="paper Sec. 4: 100 Hz"))
    position_hz: float = field(default=10.0, metadata=key(
        Number(0.0, lo_open=True, unit="Hz", bound=RATE_BOUND), unit="Hz",
        doc="FL position controller rate", source="paper Sec. 4: 10 Hz"))
    fdi_hz: float = field(default=1000.0, metadata=key(  # Delta_FDI of (32)
        Number(0.0, lo_open=True, unit="Hz", bound=RATE_BOUND), unit="Hz",
        doc="1 / Delta_FDI of (32); may be faster than the control period",
        source="the plant step (paper: not given)"))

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


RATE_MULTIPLES = (("plant_hz", "attitude_hz"), ("plant_hz", "fdi_hz"),
                  ("attitude_hz", "position_hz"))
"""(faster, slower): one clock, so each faster rate is an integer multiple of the slower."""


def integer_multiples(r: Rates) -> tuple[str, str] | None:
    """The first pair of :data:`RATE_MULTIPLES` whose ratio is not an integer >= 1 (to 1e-9)."""
    for fast, slow in RATE_MULTIPLES:
        f, s = getattr(r, fast), getattr(r, slow)
        ratio = f / s
        n = round(ratio) if math.isfinite(ratio) else 0
        if n < 1 or abs(ratio - n) > 1e-9 * ratio:
            return slow, (f"{fast} ({f:g} Hz) must be an integer multiple of {slow} ({s:g} Hz); "
                          f"the ratio is {ratio:.6g}")
    return None


_WEIGHT = PerAxis(Number(0.0, bound=WEIGHT_BOUND))


@dataclass(frozen=True)
class NMPCSettings:
    """One attitude NMPC: horizon and weights of (19) or (28).

    Weights are on the scaled variables of docs/decisions.md (D3): angles in
    rad, torques divided by :attr:`QuadParams.torque_scale`. ``Q_eta`` and
    ``Q_dtau`` are diagonals, one entry per controlled axis (3 healthy, 2 fault).
    """

    horizon: int = field(metadata=key(Integer(1, 100), unit="steps", source="Table 2",
                                      doc="prediction horizon (N_p healthy, N_f under fault)"))
    Q_eta: tuple[float, ...] = field(metadata=key(
        _WEIGHT, source="Table 2", doc="diagonal of the angle-error weight, by axis"))
    Q_dtau: tuple[float, ...] = field(metadata=key(
        _WEIGHT, source="Table 2", doc="diagonal of the torque-increment weight, by axis"))
    dt: float = field(default=0.01, metadata=derived(  # [s] prediction step Delta t of (18)
        lambda ctx: ctx["rates"].dt_attitude, "Delta t of (18) = 1 / rates.attitude_hz"))
    cost_reading: CostReading = field(default="d4", metadata=derived(
        lambda ctx: ctx.get("cost_reading", "d4"), "controller.cost_reading"))

    @property
    def n_axes(self) -> int:
        return len(self.Q_eta)


def healthy_nmpc_defaults() -> NMPCSettings:
    """Table 2, nominal functioning: Q_eta = I_3, Q_dtau = 0.1 I_3, N_p = 5."""
    return NMPCSettings(horizon=5, Q_eta=(1.0, 1.0, 1.0), Q_dtau=(0.1, 0.1, 0.1))


def fault_nmpc_defaults() -> NMPCSettings:
    """Table 2, under fault: Q = I_2, Q_dtau = 0.1 I_2, N_f = 8."""
    return NMPCSettings(horizon=8, Q_eta=(1.0, 1.0), Q_dtau=(0.1, 0.1))


_TOL = Number(0.0, 1.0, lo_open=True, hi_open=True)


@dataclass(frozen=True)
class IpoptSettings:
    """Options passed to IPOPT on the IPOPT solve paths (persistent, rebuild; not sqp, rti)."""

    max_iter: int = field(default=100, metadata=key(
        Integer(1, 10000), doc="iterations per solve", source="documented choice"))
    tol: float = field(default=1e-8, metadata=key(_TOL, source="IPOPT's own default"))
    acceptable_tol: float = field(default=1e-6, metadata=key(_TOL, source="IPOPT's own default"))
    print_level: int = field(default=0, metadata=key(
        Integer(0, 12), doc="IPOPT's range", source="silent"))


def _vehicle_key(unit: str, bound: Bound, doc: str) -> dict:
    return key(Number(0.0, lo_open=True, unit=unit, bound=bound), unit=unit, doc=doc,
               source="paper Sec. 4 (QuadParams)")


_MASS_BOUND = Bound(1e-4, 1e3, "sanity bound: 0.1 g to 1 t")
_INERTIA_BOUND = Bound(1e-10, 1e3, "sanity bound: a 1 g chip to a 1 t airframe")
_COEF_BOUND = Bound(1e-24, 1.0, "sanity bound: rpm-unit coefficients, the paper's are ~1e-10")


@dataclass(frozen=True)
class VehicleSettings:
    """The quadcopter flown: the constants of :class:`~quadftc_pyomo.params.QuadParams`.

    Defaults are the paper's Sec. 4 values, taken from ``QuadParams`` (declared there once).
    """

    m: float = field(default=QuadParams.m, metadata=_vehicle_key("kg", _MASS_BOUND, "mass"))
    Jx: float = field(default=QuadParams.Jx, metadata=_vehicle_key(
        "kg m^2", _INERTIA_BOUND, "inertia about the body x axis (roll)"))
    Jy: float = field(default=QuadParams.Jy, metadata=_vehicle_key(
        "kg m^2", _INERTIA_BOUND, "inertia about the body y axis (pitch)"))
    Jz: float = field(default=QuadParams.Jz, metadata=_vehicle_key(
        "kg m^2", _INERTIA_BOUND, "inertia about the body z axis (yaw)"))
    L: float = field(default=QuadParams.L, metadata=_vehicle_key(
        "m", Bound(1e-3, 10.0, "sanity bound: 1 mm to 10 m"), "arm length"))
    K_T: float = field(default=QuadParams.K_T, metadata=_vehicle_key(
        "N/rpm^2", _COEF_BOUND, "thrust coefficient of (5)"))
    b: float = field(default=QuadParams.b, metadata=_vehicle_key(
        "N m/rpm^2", _COEF_BOUND, "drag (yaw) coefficient of (6)"))
    Omega_max: float = field(default=QuadParams.Omega_max, metadata=_vehicle_key(
        "rpm", Bound(1.0, 1e6, "sanity bound: 1 rpm to 1e6 rpm"), "maximum rotor speed (7)"))
    g: float = field(default=QuadParams.g, metadata=key(
        Number(0.0, lo_open=True, unit="m/s^2", bound=Bound(0.1, 100.0, "sanity bound: 0.01 to "
                                                             "10 Earth gravities")),
        unit="m/s^2", doc="gravity", source="QuadParams (paper: not given)"))

    tau_m: float = field(default=0.0, metadata=key(
        Number(0.0, TAU_M_MAX, unit="s"), unit="s",
        doc="motor time constant of the plant's first-order rotor lag; 0: the paper's "
            "instant rotors (7) (docs/real_motors.md)",
        source="paper (7): instant; Crazyflie-class motors: tens of ms"))

    def params(self) -> QuadParams:
        """The rigid-body and rotor constants as :class:`~quadftc_pyomo.params.QuadParams`
        (the motor lag ``tau_m`` is the plant's, not a constant of the paper's model)."""
        return QuadParams(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                             if f.name != "tau_m"})

    @property
    def hover_ratio(self) -> float:
        """m g / (4 K_T Omega_max^2): the share of the largest thrust that holds altitude."""
        return self.m * self.g / (4.0 * self.K_T * self.Omega_max**2)


def _can_hover(v: VehicleSettings) -> tuple[str, str] | None:
    if v.hover_ratio < 1.0:
        return None
    return "", (f"the vehicle cannot hover: m g / (4 K_T Omega_max^2) = {v.hover_ratio:.4g} "
                ">= 1 (all four rotors at Omega_max lift less than its weight)")


def _above_hover(ratio: float, ctx: Any) -> str | None:
    hover = ctx["vehicle"].hover_ratio
    if ratio > hover:
        return None
    return (f"must be in ({hover:.4f}, 1]: above the hover thrust m g / (4 K_T Omega_max^2) = "
            f"{hover:.4f} of the vehicle, or it cannot hold altitude; got {ratio:g}")


_GAIN = PerAxis(Number(0.0, lo_open=True, bound=GAIN_BOUND), axes=POSITION_AXES)


@dataclass(frozen=True)
class PositionGains:
    """FL position controller (17) gains and limits (paper: not given; see docs/)."""

    kp: tuple[float, float, float] = field(default=(4.0, 4.0, 4.0), metadata=key(
        _GAIN, unit="1/s^2", doc="position gain per axis", source="double pole at -2 rad/s"))
    kd: tuple[float, float, float] = field(default=(4.0, 4.0, 4.0), metadata=key(
        _GAIN, unit="1/s", doc="velocity gain per axis", source="double pole at -2 rad/s"))
    eps_max: float = field(default=math.radians(30.0), metadata=key(  # [rad] |phi_r|, |theta_r|
        Number(0.0, 90.0, lo_open=True, hi_open=True, unit="deg", scale=(math.radians, _degrees)),
        unit="deg", name="eps_max_deg", source="documented choice",
        doc="limit on |phi_r|, |theta_r| of (17); stored as `eps_max` in rad"))
    T_max_ratio: float = field(default=0.9, metadata=key(
        Number(0.0, 1.0, lo_open=True), source="documented choice",
        also=Also(_above_hover, "above the vehicle's hover thrust ratio m g / (4 K_T "
                                "Omega_max^2), 0.4490 for the paper's vehicle"),
        doc="T_max of (17) / (4 K_T Omega_max^2)"))
    inversion: InversionRate = field(default="position", metadata=key(
        Choice.of(InversionRate), source="the paper",
        doc="where (1b)-(2) is inverted: at the position rate, or every attitude step (D14)"))


@dataclass(frozen=True)
class ControllerSettings:
    """Attitude and position control settings."""

    solver: SolverPath = field(default="persistent", metadata=key(
        Choice.of(SolverPath), source="docs/nmpc.md: solve paths (sqp, rti: issue 12)"))
    cost_reading: CostReading = field(default="d4", metadata=key(
        Choice.of(CostReading), source="docs/nmpc.md D4 (paper (19), (28) are ambiguous)",
        doc="`d4`: state cost s = 1..N, increments from the torque applied before u(-1); "
            "`literal`: (19) as printed, state cost s = 0..N-1, increments within the "
            "horizon only (docs/nmpc.md, D4)"))
    healthy: NMPCSettings = field(default_factory=healthy_nmpc_defaults, metadata=key(
        Section(NMPCSettings, ctx={"axes": HEALTHY_AXES}), doc="NMPC (19)"))
    fault: NMPCSettings = field(default_factory=fault_nmpc_defaults, metadata=key(Section(
        NMPCSettings, ctx={"axes": FAULT_AXES,
                           "axis_notes": {"psi": "yaw is not controlled under fault, paper (28)"}}),
        doc="NMPC (28)"))
    ipopt: IpoptSettings = field(default_factory=IpoptSettings, metadata=key(
        Section(IpoptSettings), doc="IPOPT paths (persistent, rebuild); sqp and rti ignore it"))
    position: PositionGains = field(default_factory=PositionGains, metadata=key(
        Section(PositionGains), doc="FL position controller (17)"))
    rotor_model: RotorModelKind = field(default="instant", metadata=key(
        Choice.of(RotorModelKind),
        doc="rotors the NMPCs and the FDI assume: `instant` (the paper's (7)) or `lag` (a "
            "first-order lag of time constant `tau_m`; needs a healthy horizon >= 10; "
            "docs/real_motors.md)", source="paper (7); issue 14"))
    tau_m: float | str = field(default="vehicle", metadata=key(
        OrWord(Number(0.0, TAU_M_MAX, unit="s"), "vehicle", "the assumed time constant"),
        doc="motor time constant the controller assumes with `rotor_model: lag`; `vehicle`: "
            "the plant's `vehicle.tau_m`", source="issue 14"))

    def assumed_tau_m(self, vehicle: VehicleSettings) -> float:
        """The motor time constant the controller assumes [s]."""
        return vehicle.tau_m if self.tau_m == "vehicle" else float(self.tau_m)


def _enabled_replaced(value: Any) -> str:
    same = {True: "paper", False: "observe"}
    hint = (f"write `mode: {same[value]}` for `enabled: {str(value).lower()}`"
            if isinstance(value, bool) else "`enabled: true` is `mode: paper`, "
            "`enabled: false` is `mode: observe`")
    return f"replaced by `fdi.mode` (schema version 2): {hint}"


@dataclass(frozen=True)
class FDISettings:
    """FDI module (29)-(43) and what its decisions do (issue 10: the baselines)."""

    mode: FDIMode = field(default="paper", metadata=key(
        Choice.of(FDIMode), source="the paper",
        doc="`paper`: the FDI switches the mode (the FTC); `observe`: the FDI runs and is logged "
            "but never switches (no FTC); `oracle`: the fault known exactly at its onset"))
    beta: float = field(default=1e-2, metadata=key(  # [-] threshold ratio of (42)
        Number(0.0, 1.0, lo_open=True, hi_open=True), doc="threshold ratio of (42)",
        source="paper Sec. 4: beta = 1e-2"))


def _increasing(noun: str):
    """Pair check of :class:`~quadftc_pyomo.schema.Items`: the items' ``t`` increase strictly."""
    def after(prev: Any, cur: Any, prev_key: str) -> tuple[str, str] | None:
        if cur.t > prev.t:
            return None
        return "t", (f"{noun} times must increase strictly; {cur.t:g} s is not after "
                     f"{prev_key}.t = {prev.t:g} s")
    return after


@dataclass(frozen=True)
class FaultEvent:
    """From time ``t`` on, rotor ``rotor`` is stuck.

    ``alpha`` is the stuck speed as a fraction of Omega_max (9), or
    :data:`HOLD` for "stuck at its speed at fault time". A later event
    replaces an earlier one (at most one rotor stuck at a time).
    """

    t: float = field(metadata=key(  # [s]
        Number(0.0, Ref("duration"), hi_open=True, unit="s"), unit="s",
        doc="the rotor is stuck from this time on"))
    rotor: int = field(metadata=key(Integer(1, 4), doc="which rotor (paper's 1-based labels)"))
    alpha: float | str = field(metadata=key(  # [-] in [0, 1], or "hold"
        OrWord(Number(0.0, 1.0), HOLD, "fraction of Omega_max"),
        doc="stuck speed alpha Omega_max (9); `hold`: stuck at its actual speed at time `t`"))


_METRES = Number(unit="m", bound=POSITION_BOUND)
_POINT = Vector(POSITION_AXES, _METRES, unit="m")
_SECONDS = Number(0.0, unit="s", bound=TIME_BOUND)
_LENGTH = Number(0.0, lo_open=True, unit="s", bound=Bound(1e-3, 1e4, "sanity bound: 1 ms to "
                                                          "far beyond the longest run"))


@dataclass(frozen=True)
class StepMove:
    """One rest-to-rest septic smooth step of ``D`` m along ``axis`` over [t0, t0 + T]."""

    axis: str = field(metadata=key(Choice(POSITION_AXES), doc="the axis moved"))
    t0: float = field(metadata=key(_SECONDS, unit="s", doc="start of the move"))
    T: float = field(metadata=key(_LENGTH, unit="s", doc="length of the move"))
    D: float = field(metadata=key(_METRES, unit="m", doc="displacement"))


@dataclass(frozen=True)
class Waypoint:
    """The reference passes through ``position`` at time ``t``."""

    t: float = field(metadata=key(_SECONDS, unit="s", doc="time of passage"))
    position: tuple[float, float, float] = field(metadata=key(_POINT, unit="m"))


def _periodic(size: str, size_doc: str, turn: str) -> dict[str, Key]:
    """Keys of a closed path flown ``turns`` times with a smooth ramp in and out (circle...)."""
    return {
        "centre": Key(Vector(("x", "y"), _METRES, unit="m"), unit="m", required=True,
                      doc="horizontal centre"),
        "height": Key(_METRES, unit="m", value=1.0, doc="altitude z of the path"),
        size: Key(Number(0.0, lo_open=True, unit="m", bound=POSITION_BOUND), unit="m",
                  required=True, doc=size_doc),
        "period": Key(_LENGTH, unit="s", required=True, doc=f"time of one {turn} at full speed"),
        "turns": Key(Number(0.0, lo_open=True, bound=Bound(None, 1e4, "sanity bound")),
                     value=1.0, doc=f"{turn}s flown, ramps included; then at rest at the start"),
        "ramp": Key(_LENGTH, unit="s", value=1.0,
                    doc="ramp-in (and -out) time of the phase rate: starts and ends at rest"),
    }


TRAJECTORY_PARAMS: dict[str, dict[str, Key]] = {
    "paper": {},
    "hover": {"position": Key(_POINT, unit="m", required=True, doc="the position held")},
    "steps": {
        "start": Key(_POINT, unit="m", required=True, doc="position at t = 0, at rest"),
        "moves": Key(Items(Section(StepMove), "moves", most=MAX_PIECES), value=(),
                     doc="septic smooth steps, summed per axis"),
    },
    "waypoints": {
        "points": Key(Items(Section(Waypoint), "waypoints", pair=_increasing("waypoint"),
                            least=2, most=MAX_PIECES), required=True,
                      doc="at least 2; at rest at the first and the last; septic legs (C3)"),
    },
    "circle": _periodic("radius", "radius; starts at centre + (radius, 0)", "lap"),
    "lemniscate": _periodic("size", "half-width a of the figure eight (x = a sin, "
                            "y = a/2 sin 2); starts at the centre", "figure eight"),
}
"""The ``params`` keys of each trajectory kind (docs/trajectory.md)."""


@dataclass(frozen=True)
class TrajectorySettings:
    """Reference trajectory; see docs/trajectory.md."""

    kind: TrajectoryKind = field(default="paper", metadata=key(
        Choice.of(TrajectoryKind), source="paper Sec. 4: a feasible smooth trajectory",
        doc="`paper`: the paper's scenario; `hover`, `steps`, `waypoints`, `circle`, "
            "`lemniscate`: see docs/trajectory.md"))
    params: dict = field(default_factory=dict, metadata=key(
        Variant("kind", TRAJECTORY_PARAMS), doc="keys by kind"))


@dataclass(frozen=True)
class NoiseSettings:
    """Measurement model (paper: not given). Default: exact state feedback."""

    gyro_std: float = field(default=0.0, metadata=key(  # [rad/s] on the rates seen by FDI, NMPC
        Number(0.0, unit="rad/s", bound=NOISE_BOUND), unit="rad/s",
        doc="white noise on the body rates seen by FDI and NMPC", source="exact feedback"))
    gyro_bias_std: float = field(default=0.0, metadata=key(  # [rad/s]
        Number(0.0, unit="rad/s", bound=NOISE_BOUND), unit="rad/s",
        doc="std of the constant gyro bias drawn once per run, per axis (docs/sensors.md)",
        source="exact feedback"))
    attitude_std: float = field(default=0.0, metadata=key(  # [rad]
        Number(0.0, unit="rad", bound=ANGLE_NOISE_BOUND), unit="rad",
        doc="white noise on the angles seen by the NMPC and the FL inversion",
        source="exact feedback"))
    attitude_bias_std: float = field(default=0.0, metadata=key(  # [rad]
        Number(0.0, unit="rad", bound=ANGLE_NOISE_BOUND), unit="rad",
        doc="std of the constant angle bias drawn once per run, per axis", source="exact feedback"))
    position_std: float = field(default=0.0, metadata=key(  # [m]
        Number(0.0, unit="m", bound=POS_NOISE_BOUND), unit="m",
        doc="white noise on the position seen by the FL controller", source="exact feedback"))
    position_bias_std: float = field(default=0.0, metadata=key(  # [m]
        Number(0.0, unit="m", bound=POS_NOISE_BOUND), unit="m",
        doc="std of the constant position bias drawn once per run, per axis",
        source="exact feedback"))
    velocity_std: float = field(default=0.0, metadata=key(  # [m/s]
        Number(0.0, unit="m/s", bound=POS_NOISE_BOUND), unit="m/s",
        doc="white noise on the velocity seen by the FL controller", source="exact feedback"))
    velocity_bias_std: float = field(default=0.0, metadata=key(  # [m/s]
        Number(0.0, unit="m/s", bound=POS_NOISE_BOUND), unit="m/s",
        doc="std of the constant velocity bias drawn once per run, per axis",
        source="exact feedback"))
    seed: int = field(default=0, metadata=key(Integer(0, 2**32 - 1), doc="noise generator seed"))


@dataclass(frozen=True)
class Scenario:
    """A whole closed-loop run, as loaded from a scenario YAML file."""

    name: str = field(metadata=key(
        Text(r"[A-Za-z0-9_-]+", 100, "it names the results folder"), doc="the run's name"))
    duration: float = field(metadata=key(  # [s]
        Number(0.0, MAX_DURATION, lo_open=True, unit="s"), unit="s",
        doc="length of the run", source="the paper's runs are 4 s"))
    description: str = field(default="", metadata=key(Text()))
    vehicle: VehicleSettings = field(default_factory=VehicleSettings, metadata=key(
        Section(VehicleSettings, check=_can_hover), doc="the quadcopter flown"))
    rates: Rates = field(default_factory=Rates, metadata=key(
        Section(Rates, check=integer_multiples), doc="multi-rate loop"))
    trajectory: TrajectorySettings = field(default_factory=TrajectorySettings, metadata=key(
        Section(TrajectorySettings), doc="reference trajectory"))
    controller: ControllerSettings = field(default_factory=ControllerSettings, metadata=key(
        Section(ControllerSettings)))
    fdi: FDISettings = field(default_factory=FDISettings, metadata=key(
        Section(FDISettings, replaced={"enabled": _enabled_replaced})))
    faults: tuple[FaultEvent, ...] = field(default=(), metadata=key(
        Items(Section(FaultEvent), "events", pair=_increasing("fault")), doc="stuck-rotor events"))
    noise: NoiseSettings = field(default_factory=NoiseSettings, metadata=key(
        Section(NoiseSettings), doc="measurement model"))
    source: str = field(default="", compare=False)  # file it was read from, for messages

    def __post_init__(self) -> None:
        # values derived from other keys (NMPC dt, cost reading) follow them under
        # dataclasses.replace too, not only when the scenario is loaded from a file
        ctrl, dt = self.controller, self.rates.dt_attitude
        fixed = {name: dataclasses.replace(s, dt=dt, cost_reading=ctrl.cost_reading)
                 for name in ("healthy", "fault") for s in (getattr(ctrl, name),)
                 if s.dt != dt or s.cost_reading != ctrl.cost_reading}
        if fixed:
            object.__setattr__(self, "controller", dataclasses.replace(ctrl, **fixed))
