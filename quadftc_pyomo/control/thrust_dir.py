"""The thrust-direction fault controller (docs/thrust_direction.md).

:class:`ThrustDirController` is the paper's :class:`~.ftc.FaultTolerantController` with
the same healthy mode, FDI and mode switch, and another law after isolation of a stuck
rotor i:

* the fault NMPC (TD1)-(TD5) predicts the yaw with the stuck rotor's torque (26) (and the
  modelled terms' yaw damping with ``controller.model_terms``) and puts its state cost on
  the horizontal part of the body z axis in the world frame, n(eta(s)), against the
  demanded direction n_des of the FL law before its inversion (TD2); the body-frame
  references thus turn with the predicted yaw inside the horizon;
* it runs every ``controller.thrust_dir.period_steps`` plant periods (500 Hz by default),
  its prediction step being that period, and the FL position law (17) with it
  (``fast_position``), so the spin is resolved;
* a failed solve falls back to the safe command of D6 (the attitude controller's);
* the mode switch keeps the paper's attitude period: commits (and so the summary's
  detection events) happen at the same instants as in the paper's scheme.

At each applied detection it records in :attr:`isolation_checks` (TD8) whether the
estimated stuck value is flyable (hover inside the set (25)) and, with a gyro range,
whether the equilibrium yaw rate r* of that estimate (:func:`hover_spin`, the balance of
``studies/spin.py``) is inside it; ``summary.json`` shows them under ``solver``. They are
not detection events.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from ..physics.dynamics import FLOAT, Context, body_torque, mixer
from ..physics.params import FaultAllocation, QuadParams
from ..physics.rotor_model import INSTANT, RotorModel
from ..physics.sensors import Measurement
from ..spec.config import ControllerSettings, FDISettings, Rates, Scenario, ThrustDirSettings
from ..spec.kinds import NO_RANGE
from .allocation import fault_speeds_sq
from .ftc import PAPER_COLUMNS, AttitudeRecord, FaultTolerantController, Schedule
from .modes import Mode
from .nmpc.controller import AttitudeController
from .nmpc.model import W_matrix
from .position import MIN_VERTICAL_RATIO, PositionCommand
from .trajectory import RefPoint, make_trajectory

TD_COLUMNS = ("n_x", "n_y", "n_x_r", "n_y_r")
"""The thrust-direction columns of ``log.csv``: the horizontal body z axis measured at the
step and its demanded value n_des (TD2) (NaN in the healthy mode)."""


def demanded_direction(params: QuadParams, v: np.ndarray, eps_max: float) -> np.ndarray:
    """n_des of (TD2): the horizontal part of the unit vector along v + g e_z.

    The guard of (17) keeps the vertical part at least ``MIN_VERTICAL_RATIO g``; the
    horizontal part is limited to sin(eps_max), the tilt the FL limits allow on one axis.
    """
    a = np.array(v, dtype=float)
    a[2] = max(a[2] + params.g, MIN_VERTICAL_RATIO * params.g)
    n = a / np.linalg.norm(a)
    h = n[:2]
    size, top = float(np.hypot(*h)), math.sin(eps_max)
    return h * (top / size) if size > top else h


def offset_mode(mode: Mode, offset: float, omega_max: float) -> Mode:
    """The fault mode the NMPC (TD1)-(TD5) and the speeds (23)-(24) fly with: the isolated
    stuck value alpha = sqrt(Omega_alpha^2) / Omega_max of (43) plus ``offset``
    (``controller.thrust_dir.alpha_offset``), clipped to [0, 1]; ``mode`` itself when the
    offset is 0 (the default: the FDI's estimate as is)."""
    if offset == 0.0 or not mode.is_fault:
        return mode
    alpha = math.sqrt(mode.Omega_alpha_sq) / omega_max + offset
    return Mode(mode.rotor, (min(max(alpha, 0.0), 1.0) * omega_max) ** 2)


def horizontal_axis(eta: np.ndarray) -> tuple[float, float]:
    """The horizontal components of R e_z (2) at ``eta``: n(eta) of (TD3)."""
    phi, theta, psi = (float(a) for a in eta)
    c, s = math.cos(phi) * math.sin(theta), math.sin(phi)
    return (c * math.cos(psi) + s * math.sin(psi), c * math.sin(psi) - s * math.cos(psi))


class ThrustDirController(FaultTolerantController):
    """The paper's FTC with the thrust-direction fault mode (docs/thrust_direction.md).

    Parameters
    ----------
    params, controller, fdi, rates, trajectory, omega0, oracle, rotor
        As :class:`~.ftc.FaultTolerantController`.
    gyro_range : float or None
        [rad/s] the gyro's range (``noise.gyro_range``), None without one.
    """

    log_columns = tuple(PAPER_COLUMNS) + TD_COLUMNS

    def __init__(self, params: QuadParams, controller: ControllerSettings, fdi: FDISettings,
                 rates: Rates, trajectory: Callable[[float], RefPoint],
                 omega0: np.ndarray | None = None, oracle: bool = False,
                 rotor: RotorModel = INSTANT, gyro_range: float | None = None,
                 ) -> None:  # fmt: skip
        super().__init__(params, controller, fdi, rates, trajectory, omega0, oracle, rotor)
        td: ThrustDirSettings = controller.thrust_dir
        self.td = td
        self.paper_schedule = self.schedule
        k = int(td.period_steps)
        k_pos = k if td.fast_position else self.schedule.k_position
        self.fault_schedule = Schedule(self.schedule.dt, k_pos, k, self.schedule.k_fdi)
        nmpc = td.nmpc(rates.dt_plant, controller.cost_reading)
        self.td_attitude = AttitudeController(params, replace(controller, fault=nmpc), rotor)
        if self.fdi_enabled or self.oracle:  # built now, not inside the first fault step
            self.td_attitude.prepare((1, 2, 3, 4))
        self.gyro_range = gyro_range
        self.isolation_checks: list[dict] = []
        self._n_des = np.full(2, np.nan)
        self._clipped = False  # a gyro reading was clipped since the last commit instant
        self._eta_prev: np.ndarray | None = None  # angles of the previous fault step

    @classmethod
    def from_scenario(cls, scenario: Scenario, params: QuadParams | None = None,
                      omega0: np.ndarray | None = None,
                      trajectory: Callable[[float], RefPoint] | None = None,
                      ) -> ThrustDirController:  # fmt: skip
        """The controller a scenario describes (as the paper's), its fault mode from
        ``controller.thrust_dir``; the oracle variant when ``fdi.mode`` is ``oracle``."""
        traj = trajectory or make_trajectory(scenario.trajectory, scenario.duration)
        ctrl = scenario.controller
        rotor = RotorModel(ctrl.rotor_model, ctrl.assumed_tau_m(scenario.vehicle))
        rng = scenario.noise.gyro_range
        return cls(params or scenario.vehicle.params(), ctrl, scenario.fdi, scenario.rates,
                   traj, omega0, oracle=scenario.fdi.mode == "oracle", rotor=rotor,
                   gyro_range=None if rng == NO_RANGE else float(rng))  # fmt: skip

    # ------------------------------------------------------------------ protocol
    @property
    def solver_info(self) -> dict:
        """The paper's solver info, the fault NMPC's path and the checks at isolation."""
        return {**self.attitude.solver_info, "fault_mode": "thrust_dir",
                "fault_nmpc": self.td_attitude.solver_info.get("route", ""),
                "isolation_checks": list(self.isolation_checks)}  # fmt: skip

    def log_fields(self, rec: AttitudeRecord) -> dict:
        """The paper's columns and the thrust direction (TD_COLUMNS)."""
        out = super().log_fields(rec)
        fault = rec.mode.is_fault
        n = horizontal_axis(rec.eta) if fault else (math.nan, math.nan)
        ref = rec.n_des if fault else (math.nan, math.nan)
        out.update(n_x=n[0], n_y=n[1], n_x_r=float(ref[0]), n_y_r=float(ref[1]))
        return out

    # ------------------------------------------------------------------ the attitude step
    def _step(self, meas: Measurement, own: bool):
        """The paper's step, noting whether the gyro read beyond its range (TD6)."""
        if meas.gyro_clipped:
            self._clipped = True
        return super()._step(meas, own)

    def _attitude_step(self, meas: Measurement) -> AttitudeRecord:
        """Mode switch at the paper's attitude period, then the mode's NMPC."""
        events = len(self.modes.events)
        if (self.fdi_enabled or self.oracle) and self.paper_schedule.attitude_due(self._n):
            if (self.modes.mode.is_fault and self._clipped and self.td.hold_when_clipped
                    and not self.oracle):  # the oracle is told the truth
                # (TD6): a clipped gyro makes the residual (34) no measure of the fault
                self.modes.discard()
            else:
                self.modes.commit(meas.t)  # the paper's instants: its detection events
            self._clipped = False
        mode = self.modes.mode
        if len(self.modes.events) > events:
            self._check_isolation(meas.t, mode)
        if not mode.is_fault:
            return self._healthy_step(meas, mode)
        rec = self._fault_step(meas, mode)
        self.schedule = self.fault_schedule  # from the next plant period on
        return rec

    def _healthy_step(self, meas: Measurement, mode: Mode) -> AttitudeRecord:
        """The paper's healthy step (its code, the commit already done)."""
        pos_cmd = self._pos_cmd
        if self._reinvert and not self.schedule.position_due(self._n):  # D14
            pos_cmd = self._pos_cmd = self.position.invert(pos_cmd.v, float(meas.eta[2]))
        eta_ref = np.array([pos_cmd.phi, pos_cmd.theta, self._ref.psi])
        cmd = self.attitude.step(mode, meas.eta, meas.omega, eta_ref, pos_cmd.T,
                                 self._predicted_torques(mode),
                                 self._vel_read if self.attitude.model_terms else None)  # fmt: skip
        self._speeds_ref = cmd.speeds_ref
        return _Record(meas.t, self._ref, pos_cmd, cmd, mode, self._last_fdi, meas.eta,
                       self._n_des)  # fmt: skip

    def _fault_step(self, meas: Measurement, mode: Mode) -> AttitudeRecord:
        """(TD1)-(TD5): the demanded thrust direction, the NMPC, the speeds (23)-(24)."""
        v = self._pos_cmd.v
        n_des = demanded_direction(self.params, v, self.position.eps_max)  # (TD2)
        # the log's phi_r, theta_r: (17) at the measured yaw, the references this is worth now
        shown = self.position.invert(v, float(meas.eta[2]))
        T = shown.T  # yaw-free thrust of (17), after its limit
        att = self.td_attitude
        if self.schedule is not self.fault_schedule:  # the switch: u(-1) of (TD5) is the
            att.set_previous_torque(self.attitude.previous_torque)  # torque applied before
        ref = np.array([n_des[0], n_des[1], 0.0])  # eta_ref of the model: n_des (TD2)
        omega = self._rates(meas)
        flown = offset_mode(mode, self.td.alpha_offset, self.params.Omega_max)
        cmd = att.step(flown, meas.eta, omega, ref, T, self._predicted_torques(flown),
                       self._vel_read if att.model_terms else None)  # fmt: skip
        self._speeds_ref = cmd.speeds_ref
        self._n_des = n_des
        pos = PositionCommand(T=T, phi=shown.phi, theta=shown.theta, v=v,
                              saturated=shown.saturated)  # fmt: skip
        return _Record(meas.t, self._ref, pos, cmd, mode, self._last_fdi, meas.eta, n_des)

    def _rates(self, meas: Measurement) -> np.ndarray:
        """The body rates the fault NMPC starts from (TD7): the gyro's, except an axis read
        at the gyro's range, taken from the change of the measured angles since the last
        fault step through W(eta)^-1 of (4) (the attitude is measured: docs/sensors.md)."""
        eta = np.array(meas.eta, dtype=float)
        omega = np.array(meas.omega, dtype=float)
        prev, self._eta_prev = self._eta_prev, eta
        rng = self.gyro_range
        if rng is None or prev is None or not (meas.gyro_clipped and self.td.rates_from_angles):
            return omega
        clipped = np.abs(omega) >= rng * (1.0 - 1e-9)
        if not clipped.any():
            return omega
        dt = self.fault_schedule.k_attitude * self.schedule.dt
        from_angles = np.linalg.solve(W_matrix(eta), (eta - prev) / dt)  # W^-1 of (4)
        return np.where(clipped, from_angles, omega)

    # ------------------------------------------------------------------ isolation checks
    def _check_isolation(self, t: float, mode: Mode) -> None:
        """(TD8): record whether the isolated stuck value is flyable (hover inside (25))
        and the equilibrium spin r* within the gyro's range."""
        rotor = int(mode.rotor)
        alpha = math.sqrt(mode.Omega_alpha_sq) / self.params.Omega_max
        flyable, r_star = hover_spin(self.params, rotor, alpha)
        rng = self.gyro_range
        self.isolation_checks.append({
            "t": float(t), "rotor": rotor, "alpha_estimated": alpha, "flyable": flyable,
            "r_star": r_star if math.isfinite(r_star) else None, "gyro_range": rng,
            "r_star_in_gyro_range": (None if rng is None
                                     else bool(math.isfinite(r_star) and abs(r_star) <= rng)),
        })  # fmt: skip


R_LIMIT = 1.0e5
"""[rad/s] largest |r| searched for r* of (TD8); beyond it no term bounds the spin."""


def hover_spin(params: QuadParams, rotor: int, alpha: float) -> tuple[bool, float]:
    """(TD8): hover with ``rotor`` stuck at ``alpha``: flyable, and its yaw rate r* [rad/s].

    Flyable: the healthy speeds (23) of thrust m g and zero roll and pitch torque lie in
    [0, Omega_max] (hover inside the set (25), the FTC's own check). r*: the yaw rate at
    which the rotors' yaw torque (6) and the vehicle's terms (physics source) balance,
    level and at rest (NaN when no term bounds the spin: the paper's plant). The same
    balance as ``studies/spin.py`` ``equilibrium`` (tests/test_thrust_dir.py compares).
    """
    fa = FaultAllocation.for_rotor(params, rotor)
    sq = fault_speeds_sq(fa, params.m * params.g, np.zeros(2), (alpha * params.Omega_max) ** 2)
    flyable = bool(np.all(sq >= 0.0) and np.all(sq <= params.Omega_max_sq * (1.0 + 1e-12)))
    sq_ok = np.maximum(sq, 0.0).tolist()
    tau = mixer(params, sq_ok)

    def yaw(r: float) -> float:
        ctx = Context(eta=(0.0, 0.0, 0.0), omega=(0.0, 0.0, r), vel=(0.0, 0.0, 0.0),
                      sq_speeds=sq_ok)  # fmt: skip
        return float(body_torque(FLOAT, params, tau[1:], ctx, params.terms)[2])

    y0 = yaw(0.0)
    if y0 == 0.0:
        return flyable, 0.0
    hi = math.copysign(1.0, y0)  # the spin goes the torque's way: bracket the root there
    while abs(hi) <= R_LIMIT and math.copysign(1.0, yaw(hi)) == math.copysign(1.0, y0):
        hi *= 2.0
    if abs(hi) > R_LIMIT:
        return flyable, math.nan
    lo, up = sorted((0.0, hi))
    return flyable, float(brentq(yaw, lo, up, xtol=1e-12, rtol=1e-12))


class _Record(AttitudeRecord):
    """An :class:`~.ftc.AttitudeRecord` with the measured angles and n_des of the step."""

    def __init__(self, t, ref, position, command, mode, fdi, eta, n_des) -> None:
        super().__init__(t, ref, position, command, mode, fdi)
        object.__setattr__(self, "eta", np.array(eta, dtype=float))
        object.__setattr__(self, "n_des", np.array(n_des, dtype=float))
