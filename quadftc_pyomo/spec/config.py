"""The scenario's settings: one frozen dataclass per section, each key declared once.

A scenario YAML file (see :mod:`quadftc_pyomo.spec.scenario` and docs/scenario.md)
loads into :class:`Scenario`; every block takes only the part it needs.
Defaults are the paper's values (Table 2, Sec. 4) or, where the paper is
silent, the documented choices of docs/decisions.md.

Each YAML key is declared once, in its field's metadata (``key(...)``): type,
allowed range, sanity bound, unit, doc and source of the default. Validation,
``config.yaml`` and the key tables of docs/scenario.md are derived from it
(:mod:`quadftc_pyomo.spec.schema`). The other jobs are beside this module:
the choices, axes and sanity bounds in :mod:`.kinds`; the rules across keys
(the rates' integer multiples, the hover checks of the vehicle and of
``T_max_ratio``, the fault and waypoint order) in :mod:`.rules`; the
``trajectory`` section and its per-kind keys in :mod:`.trajectories`; the keys
of older versions (``fdi.enabled``) in :mod:`.migration`; the values that follow
from keys (each NMPC's ``dt`` and cost reading) in :mod:`.derived`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import get_args

from ..control.nmpc.registry import SolverPath
from ..physics.params import QuadParams, constants
from ..physics.rotor_drag import (
    FORSTER_K_D,
    FORSTER_K_Z,
    J_R_ESTIMATE,
    InducedInflow,
    RotorDrag,
    RotorGyro,
)
from ..physics.rotor_model import TAU_M_MAX, RotorModelKind
from .derived import follow_keys, nmpc_dt
from .kinds import (
    ANGLE_NOISE_BOUND,
    FAULT_AXES,
    GAIN_BOUND,
    HEALTHY_AXES,
    HOLD,
    IMPORT_PATH,
    MAX_DURATION,
    NO_RANGE,
    NOISE_BOUND,
    POS_NOISE_BOUND,
    POSITION_AXES,
    RATE_BOUND,
    WEIGHT_BOUND,
    ControllerName,
    CostReading,
    FDIMode,
    InversionRate,
    NMPCObjective,
    ThrustReference,
    degrees,
)
from .migration import FDI_REPLACED
from .presets import GYRO_RANGE, PhysicsPreset, PresetFlag, PresetOrWord
from .rules import above_hover, increasing, integer_multiples, vehicle_checks
from .schema import (
    Also,
    Bound,
    Choice,
    Flag,
    Integer,
    Items,
    NameOrPath,
    Number,
    Options,
    OrWord,
    PerAxis,
    Ref,
    Section,
    Text,
    derived,
    key,
)
from .trajectories import TrajectorySettings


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
    dt: float = field(default=nmpc_dt(Rates()), metadata=derived(  # [s] Delta t of (18)
        "Delta t of (18) = 1 / rates.attitude_hz"))
    cost_reading: CostReading = field(default="d4", metadata=derived("controller.cost_reading"))
    objective: NMPCObjective = field(default="angles", metadata=derived(
        "the state cost: `angles` (19)/(28); the thrust-direction controller's (TD3)/(TD4)"))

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


_TERM_COEF = Bound(None, 1e-4, "sanity bound: about 100 times Förster 2015's coefficients")
_ROTOR_INERTIA = Bound(None, 1e-5, "sanity bound: a rotor's inertia below the vehicle's Jx")


def _vehicle_key(c: dict) -> dict:
    """The scenario key of a vehicle constant declared in :class:`QuadParams` (its
    :func:`~quadftc_pyomo.physics.params.constant` metadata)."""
    lo, hi, why = c["bound"]
    return key(Number(0.0, lo_open=True, unit=c["unit"], bound=Bound(lo, hi, why)),
               unit=c["unit"], doc=c["doc"], source=c["source"])  # fmt: skip


def _vehicle_constants(cls: type) -> type:
    """Give ``cls`` (before :func:`dataclass`) one key per constant of :class:`QuadParams`,
    first and in its order: the constants are declared there only."""
    own = dict(cls.__dict__.get("__annotations__", {}))
    for name, c in constants().items():
        setattr(cls, name, field(default=c["default"], metadata=_vehicle_key(c)))
    cls.__annotations__ = {**{name: float for name in constants()}, **own}
    return cls


@dataclass(frozen=True)
@_vehicle_constants
class VehicleSettings:
    """The quadcopter flown: the constants of :class:`~quadftc_pyomo.physics.params.QuadParams`.

    Its keys ``m``, ``Jx``, ``Jy``, ``Jz``, ``L``, ``K_T``, ``b``, ``Omega_max``, ``g``
    are those constants, with the unit, doc, source and bound declared there (once);
    defaults are the paper's Sec. 4 values. ``tau_m`` is the plant's own.
    """

    tau_m: float = field(default=0.0, metadata=key(
        Number(0.0, TAU_M_MAX, unit="s"), unit="s",
        doc="motor time constant of the plant's first-order rotor lag; 0: the paper's "
            "instant rotors (7) (docs/real_motors.md)",
        source="paper (7): instant; Crazyflie-class motors: tens of ms"))
    physics: PhysicsPreset = field(default="paper", metadata=key(
        Choice.of(PhysicsPreset), source="the paper's model",
        doc="preset: `paper` (the rigid body (1)-(11) alone) or `realistic` (rotor drag, "
            "induced inflow, rotor gyro and the gyro range `noise.gyro_range` of the BMI088 "
            "on, instant motors); a key given explicitly wins over the preset "
            "(docs/rotor_drag.md, \"The preset\")"))
    rotor_drag: bool = field(default=False, metadata=key(
        PresetFlag(preset="rotor_drag"), source="off (the paper); on in `realistic`",
        doc="the rotor drag term (R1): in-plane H-force -k_d Omega_i v_i at each hub, the "
            "translational drag and the yaw damping"))
    k_d: float = field(default=FORSTER_K_D, metadata=key(  # [kg/rad] of (R1)
        Number(0.0, lo_open=True, unit="kg/rad", bound=_TERM_COEF), unit="kg/rad",
        doc="rotor drag coefficient of (R1), per rad/s of rotor speed", source="Förster 2015"))
    induced_inflow: bool = field(default=False, metadata=key(
        PresetFlag(preset="induced_inflow"), source="off (the paper); on in `realistic`",
        doc="the induced-inflow term (R2): thrust lost to the axial air speed at each hub"))
    k_z: float = field(default=FORSTER_K_Z, metadata=key(  # [kg/rad] of (R2)
        Number(0.0, lo_open=True, unit="kg/rad", bound=_TERM_COEF), unit="kg/rad",
        doc="induced-inflow coefficient of (R2), per rad/s of rotor speed",
        source="Förster 2015"))
    rotor_gyro: bool = field(default=False, metadata=key(
        PresetFlag(preset="rotor_gyro"), source="off (the paper); on in `realistic`",
        doc="the rotor gyroscopic torque (R5) of the spinning rotors"))
    J_r: float = field(default=J_R_ESTIMATE, metadata=key(  # [kg m^2] of (R5)
        Number(0.0, lo_open=True, unit="kg m^2", bound=_ROTOR_INERTIA), unit="kg m^2",
        doc="one rotor's inertia about its axis, of (R5)",
        source="estimate, docs/rotor_drag.md (no identified value published)"))

    def terms(self) -> tuple:
        """The added terms switched on, with their coefficients (:attr:`QuadParams.terms`);
        () when none is: the paper's model."""
        out: tuple = ()
        if self.rotor_drag:
            out += (RotorDrag(k_d=self.k_d),)
        if self.induced_inflow:
            out += (InducedInflow(k_z=self.k_z),)
        if self.rotor_gyro:
            out += (RotorGyro(J_r=self.J_r),)
        return out

    def params(self) -> QuadParams:
        """The rigid-body and rotor constants as :class:`~quadftc_pyomo.physics.params.QuadParams`,
        with the added terms switched on (:meth:`terms`; the motor lag ``tau_m`` is the
        plant's, not a constant of the paper's model)."""
        consts = {name: getattr(self, name) for name in constants()}
        terms = self.terms()
        return QuadParams(**consts, terms=terms) if terms else QuadParams(**consts)

    @property
    def hover_ratio(self) -> float:
        """m g / (4 K_T Omega_max^2): the share of the largest thrust that holds altitude."""
        return self.m * self.g / (4.0 * self.K_T * self.Omega_max**2)


_GAIN = PerAxis(Number(0.0, lo_open=True, bound=GAIN_BOUND), axes=POSITION_AXES)


@dataclass(frozen=True)
class PositionGains:
    """FL position controller (17) gains and limits (paper: not given; see docs/)."""

    kp: tuple[float, float, float] = field(default=(4.0, 4.0, 4.0), metadata=key(
        _GAIN, unit="1/s^2", doc="position gain per axis", source="double pole at -2 rad/s"))
    kd: tuple[float, float, float] = field(default=(4.0, 4.0, 4.0), metadata=key(
        _GAIN, unit="1/s", doc="velocity gain per axis", source="double pole at -2 rad/s"))
    eps_max: float = field(default=math.radians(30.0), metadata=key(  # [rad] |phi_r|, |theta_r|
        Number(0.0, 90.0, lo_open=True, hi_open=True, unit="deg", scale=(math.radians, degrees)),
        unit="deg", name="eps_max_deg", source="documented choice",
        doc="limit on |phi_r|, |theta_r| of (17); stored as `eps_max` in rad"))
    T_max_ratio: float = field(default=0.9, metadata=key(
        Number(0.0, 1.0, lo_open=True), source="documented choice",
        also=Also(above_hover, "above the vehicle's hover thrust ratio m g / (4 K_T "
                                "Omega_max^2), 0.4490 for the paper's vehicle"),
        doc="T_max of (17) / (4 K_T Omega_max^2)"))
    inversion: InversionRate = field(default="position", metadata=key(
        Choice.of(InversionRate), source="the paper",
        doc="where (1b)-(2) is inverted: at the position rate, or every attitude step (D14)"))


_FAULT_WEIGHT = PerAxis(Number(0.0, bound=WEIGHT_BOUND), axes=FAULT_AXES)


@dataclass(frozen=True)
class ThrustDirSettings:
    """The fault mode of ``controller.kind: thrust_dir`` (docs/thrust_direction.md).

    Used only by the ``thrust_dir`` and ``thrust_dir_oracle`` controllers: after isolation
    their NMPC (TD1)-(TD5) holds the direction of the thrust in the world frame, with the
    yaw predicted over the horizon, at a rate that resolves the spin.
    """

    period_steps: int = field(default=2, metadata=key(
        Integer(1, 1000), unit="plant steps",
        doc="attitude period under fault, in plant periods (2: 500 Hz at the 1 kHz plant); "
            "also the NMPC's prediction step (TD1)",
        source="docs/thrust_direction.md, measured"))
    horizon: int = field(default=10, metadata=key(
        Integer(1, 100), unit="steps", doc="prediction horizon of (TD5)",
        source="docs/thrust_direction.md, measured"))
    Q_n: float = field(default=1.0, metadata=key(
        Number(0.0, bound=WEIGHT_BOUND),
        doc="weight of the thrust-direction error (TD3) (or the angle error of (TD4))",
        source="the paper's Q = I_2 of (28)"))
    Q_dtau: tuple[float, float] = field(default=(0.1, 0.1), metadata=key(
        _FAULT_WEIGHT, doc="diagonal of the torque-increment weight of (TD5), roll and pitch",
        source="the paper's Q_dtau = 0.1 I_2 of (28)"))
    reference: ThrustReference = field(default="direction", metadata=key(
        Choice.of(ThrustReference), source="docs/thrust_direction.md, measured",
        doc="`direction`: cost on the horizontal body z axis against the demanded direction "
            "(TD3); `inversion`: the inversion (17) redone at each predicted yaw (TD4)"))
    fast_position: bool = field(default=True, metadata=key(
        Flag(), source="docs/thrust_direction.md",
        doc="under fault the FL position law (17) runs at the attitude rate of `period_steps`"))

    hold_when_clipped: bool = field(default=True, metadata=key(
        Flag(), source="docs/thrust_direction.md (TD6), measured",
        doc="under fault, a detection is not applied while the gyro reads beyond its range "
            "(the residual (34) then measures the clipping, not the fault)"))
    rates_from_angles: bool = field(default=True, metadata=key(
        Flag(), source="docs/thrust_direction.md (TD7), measured",
        doc="under fault, a body rate read at the gyro's range is replaced by the one of the "
            "measured angles' change over the period"))
    alpha_offset: float = field(default=0.0, metadata=key(
        Number(-1.0, 1.0),
        doc="added to the isolated stuck value alpha (a fraction of Omega_max) that the fault "
            "NMPC (TD1) and the speed calculator (23)-(24) use (clipped to [0, 1]); the FDI's "
            "estimate (43) and the detection events are not changed: a robustness knob "
            "(docs/thrust_direction.md, \"Robustness\")",
        source="0: the FDI's estimate as is"))

    def nmpc(self, dt_plant: float, cost_reading: str) -> NMPCSettings:
        """The fault NMPC's settings: horizon, weights, step ``period_steps * dt_plant`` of
        the prediction (TD1), the state cost (TD3) or (TD4) in (TD5)."""
        objective = "thrust_dir" if self.reference == "direction" else "thrust_dir_inversion"
        return NMPCSettings(horizon=self.horizon, Q_eta=(self.Q_n, self.Q_n),
                            Q_dtau=tuple(self.Q_dtau), dt=self.period_steps * dt_plant,
                            cost_reading=cost_reading, objective=objective)  # fmt: skip


@dataclass(frozen=True)
class ControllerSettings:
    """Which controller flies, and the paper's controller's attitude and position settings."""

    kind: str = field(default="paper", metadata=key(
        NameOrPath(get_args(ControllerName), IMPORT_PATH),
        doc="the controller: a named configuration (`paper`: the paper's FTC, `fdi.mode` "
            "says what its FDI does; `no_ftc`: its FDI only observes; `oracle`: the fault "
            "known at its onset; `thrust_dir`, `thrust_dir_oracle`: the same with the "
            "thrust-direction fault mode, docs/thrust_direction.md) or a user's class "
            "`package.module:Class`, imported when the scenario is loaded: its code runs "
            "(docs/controllers.md)",
        source="the paper's scheme"))
    options: dict = field(default_factory=dict, hash=False, metadata=key(
        Options(), doc="settings of a user's controller, checked by its `check_options` "
                       "(docs/controllers.md); the named configurations take none",
        source="none"))
    solver: SolverPath = field(default="persistent", metadata=key(
        Choice.of(SolverPath), source="docs/nmpc.md: solve paths"))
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
            "docs/real_motors.md)", source="paper (7); docs/real_motors.md"))
    tau_m: float | str = field(default="vehicle", metadata=key(
        OrWord(Number(0.0, TAU_M_MAX, unit="s"), "vehicle", "the assumed time constant"),
        doc="motor time constant the controller assumes with `rotor_model: lag`; `vehicle`: "
            "the plant's `vehicle.tau_m`", source="docs/real_motors.md"))

    model_terms: bool = field(default=False, metadata=key(
        Flag(), source="the paper's (18): no added term needing v or Omega^2",
        doc="`true`: the NMPC predictions also evaluate the vehicle's terms that need the "
            "velocity and the rotor speeds (rotor drag, induced inflow: the yaw damping of "
            "(26)/(28)), both held over the horizon at the measured velocity and the squared "
            "speeds of the last applied command (docs/rotor_drag.md, \"The controller's side\")"))
    thrust_dir: ThrustDirSettings = field(default_factory=ThrustDirSettings, metadata=key(
        Section(ThrustDirSettings), doc="fault mode of `kind: thrust_dir` "
                                        "(docs/thrust_direction.md); other kinds ignore it"))

    def assumed_tau_m(self, vehicle: VehicleSettings) -> float:
        """The motor time constant the controller assumes [s]."""
        return vehicle.tau_m if self.tau_m == "vehicle" else float(self.tau_m)


@dataclass(frozen=True)
class FDISettings:
    """FDI module (29)-(43) and what its decisions do (and the baselines of docs/campaign.md)."""

    mode: FDIMode = field(default="paper", metadata=key(
        Choice.of(FDIMode), source="the paper",
        doc="`paper`: the FDI switches the mode (the FTC); `observe`: the FDI runs and is logged "
            "but never switches (no FTC); `oracle`: the fault known exactly at its onset"))
    beta: float = field(default=1e-2, metadata=key(  # [-] threshold ratio of (42)
        Number(0.0, 1.0, lo_open=True, hi_open=True), doc="threshold ratio of (42)",
        source="paper Sec. 4: beta = 1e-2"))
    model_terms: bool = field(default=False, metadata=key(
        Flag(), source="the paper's (32): the rigid body's torque only",
        doc="`true`: the observer (32) also subtracts the body torques of the vehicle's terms "
            "that need the angles and the velocity (rotor drag, induced inflow), at the "
            "measured eta, omega, v and the period's squared references (docs/rotor_drag.md)"))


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
    gyro_range: float | str = field(default=NO_RANGE, metadata=key(  # [rad/s] full scale
        PresetOrWord(Number(0.0, lo_open=True, unit="rad/s"), NO_RANGE,
                     "full-scale range per axis", preset="gyro_range"),
        unit="rad/s", doc="the gyro's full-scale range: each axis of a reading is clipped to "
        "+-range (Crazyflie 2.x BMI088: 34.9 rad/s = 2000 deg/s; docs/rotor_drag.md)",
        source=f"no range (exact feedback); {GYRO_RANGE:.4g} rad/s under `vehicle.physics: "
               "realistic`"))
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
class SettleSettings:
    """When a run may end before its duration: once its verdict settles (docs/campaign.md,
    :mod:`quadftc_pyomo.loop.settle`). Default: off, the run lasts its ``duration``."""

    tol: float | str = field(default=NO_RANGE, metadata=key(  # [-] relative change
        OrWord(Number(0.0, 1.0, lo_open=True, hi_open=True), NO_RANGE, "relative change"),
        doc="the run ends once the tracking error and the yaw rate, averaged over `over_s`, "
        "each change by at most this fraction (or 1 cm, 1 rad/s) over `over_s`; `none`: off",
        source="off (the run lasts its duration)"))
    over_s: float = field(default=1.0, metadata=key(  # [s]
        Number(0.0, MAX_DURATION, lo_open=True, unit="s"), unit="s",
        doc="window of the settle rule", source="the settle rule of docs/campaign.md: 1 s"))
    after_fault_s: float = field(default=0.0, metadata=key(  # [s]
        Number(0.0, MAX_DURATION, unit="s"), unit="s",
        doc="the run does not end settled before this long after the last fault",
        source="no minimum beyond two windows"))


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
        Section(VehicleSettings, check=vehicle_checks), doc="the quadcopter flown"))
    rates: Rates = field(default_factory=Rates, metadata=key(
        Section(Rates, check=integer_multiples), doc="multi-rate loop"))
    trajectory: TrajectorySettings = field(default_factory=TrajectorySettings, metadata=key(
        Section(TrajectorySettings), doc="reference trajectory"))
    controller: ControllerSettings = field(default_factory=ControllerSettings, metadata=key(
        Section(ControllerSettings)))
    fdi: FDISettings = field(default_factory=FDISettings, metadata=key(
        Section(FDISettings, replaced=FDI_REPLACED)))
    faults: tuple[FaultEvent, ...] = field(default=(), metadata=key(
        Items(Section(FaultEvent), "events", pair=increasing("fault")), doc="stuck-rotor events"))
    noise: NoiseSettings = field(default_factory=NoiseSettings, metadata=key(
        Section(NoiseSettings), doc="measurement model"))
    settle: SettleSettings = field(default_factory=SettleSettings, metadata=key(
        Section(SettleSettings), doc="end the run once its verdict settles (off by default)"))
    source: str = field(default="", compare=False)  # file it was read from, for messages

    def __post_init__(self) -> None:
        # the one place the values derived from keys are set (loaded or replaced alike)
        fixed = follow_keys(self.controller, self.rates)
        if fixed is not None:
            object.__setattr__(self, "controller", fixed)
