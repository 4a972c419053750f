"""Multi-rate closed loop of Fig. 1: plant, FL position control, attitude NMPC, FDI.

Rates come from the scenario (default: plant 1 kHz, FDI 1 kHz, attitude
NMPC 100 Hz, position 10 Hz). Every slower signal is held constant between
its updates (zero-order hold); all the holds are in :func:`simulate`, in one
loop over plant steps:

* the FL references (T_r, phi_r, theta_r) are held for a position period;
* the rotor-speed references are held for an attitude period;
* the FDI sees the body rates at the end of each FDI period and the mean of
  the squared references applied over that period (docs/fdi.md, D8).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from . import state as S
from .config import HOLD, Scenario
from .fdi import FDI, DetectionEvent, ModeManager
from .nmpc import AttitudeController
from .params import QuadParams
from .plant import Plant, rotor_speeds
from .position import PositionController
from .trajectory import make_trajectory

MAX_TILT = np.deg2rad(80.0)  # [rad] beyond this the run is declared diverged
MAX_POS_ERROR = 5.0  # [m] likewise


class Outcome(enum.Enum):
    """How a run ended; ``value`` is what ``summary.json`` says."""

    COMPLETED = "completed"
    DIVERGED = "diverged"
    INTERRUPTED = "interrupted"

    @property
    def message(self) -> str:
        return {
            Outcome.COMPLETED: "the run reached its end",
            Outcome.DIVERGED: (
                f"the run was stopped: state not finite, tilt above "
                f"{np.rad2deg(MAX_TILT):.0f} deg or position error above {MAX_POS_ERROR} m"
            ),
            Outcome.INTERRUPTED: "the run was interrupted before its end",
        }[self]


@dataclass
class SimulationResult:
    """What a closed-loop run returns.

    Attributes
    ----------
    scenario : Scenario
        The resolved scenario that ran (with any overrides applied).
    outcome : Outcome
    log : pandas.DataFrame
        One row per attitude control step (see :data:`LOG_COLUMNS`).
    fdi_log : pandas.DataFrame
        One row per FDI sample: time, observer torques, actual torques,
        residual, decision.
    summary : dict
        The content of ``summary.json``.
    events : list of DetectionEvent
    fault_truth : list of dict
        The faults that actually happened: time, rotor, stuck speed.
    solver_info : dict
        Which IPOPT and which solve path ran.
    """

    scenario: Scenario
    outcome: Outcome
    log: pd.DataFrame
    fdi_log: pd.DataFrame
    summary: dict
    events: list[DetectionEvent] = field(default_factory=list)
    fault_truth: list[dict] = field(default_factory=list)
    solver_info: dict = field(default_factory=dict)


LOG_COLUMNS = (
    ["t"]
    + list(S.NAMES)
    + ["x_r", "y_r", "z_r"]
    + ["phi_r", "theta_r", "psi_r"]
    + ["T_r"]
    + [f"Omega{j}" for j in range(1, 5)]
    + [f"Omega{j}_r" for j in range(1, 5)]
    + ["T", "tau_phi", "tau_theta", "tau_psi"]
    + ["tau_phi_r", "tau_theta_r", "tau_psi_r"]
    + ["d1", "d2", "d3", "norm_d", "fdi_detected", "fdi_rotor"]
    + ["mode_rotor", "mode_alpha", "stuck_rotor_true", "stuck_alpha_true"]
    + ["nmpc_ok", "nmpc_fallback", "nmpc_iterations"]
    + ["nmpc_update_ms", "nmpc_solve_ms", "nmpc_load_ms", "nmpc_ms"]
)
"""Columns of ``log.csv``: SI units, angles in rad, rotor speeds in rpm.

``x_r, y_r, z_r`` are the reference trajectory at ``t``; ``phi_r, theta_r, T_r`` are the
FL references in force (held at the position rate, D12).
"""

FDI_COLUMNS = (
    ["t"]
    + ["tau_p_phi", "tau_p_theta", "tau_p_psi"]
    + ["tau_phi", "tau_theta", "tau_psi"]
    + ["d1", "d2", "d3", "norm_d", "detected", "rotor"]
)
"""Columns of ``fdi.csv``: observer (32) and actual torques [N m], residual (34) [rpm^2]."""


def _steps_per(plant_hz: float, rate_hz: float) -> int:
    ratio = plant_hz / rate_hz
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-9:
        raise ValueError(f"plant rate {plant_hz} Hz is not a multiple of {rate_hz} Hz")
    return k


def simulate(
    scenario: Scenario,
    *,
    solver: str | None = None,
    duration: float | None = None,
    params: QuadParams | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run a scenario in closed loop.

    Parameters
    ----------
    scenario : Scenario
        The run to make (see :mod:`quadftc_pyomo.scenario`).
    solver : {"persistent", "rebuild"}, optional
        Overrides the scenario's NMPC solve path.
    duration : float, optional
        Overrides the scenario's duration [s] (e.g. for smoke tests); faults
        after the new end are dropped.
    params : QuadParams, optional
        Quadcopter constants; default the paper's (Sec. 4).
    progress : callable, optional
        Called with the fraction done after every attitude step.

    Returns
    -------
    SimulationResult
        Also on divergence or Ctrl-C: the log up to that point is kept.
    """
    params = params or QuadParams()
    if duration is not None:
        scenario = replace(
            scenario,
            duration=float(duration),
            faults=tuple(f for f in scenario.faults if f.t < duration),
        )
    if solver is not None:
        scenario = replace(scenario, controller=replace(scenario.controller, solver=solver))
    sc = scenario
    rates = sc.rates
    dt = rates.dt_plant
    n_steps = int(round(sc.duration * rates.plant_hz))
    k_att = _steps_per(rates.plant_hz, rates.attitude_hz)
    k_pos = _steps_per(rates.plant_hz, rates.position_hz)
    k_fdi = _steps_per(rates.plant_hz, rates.fdi_hz)

    traj = make_trajectory(sc.trajectory, sc.duration)
    x0 = traj.initial_state()
    plant = Plant(params, x0, dt=dt)
    position = PositionController(params, sc.controller.position)
    reinvert = sc.controller.position.inversion == "attitude"
    attitude = AttitudeController(params, sc.controller)
    if sc.fdi.enabled:  # build the fault models now, not inside the first fault step
        attitude.prepare((1, 2, 3, 4))
    fdi = FDI(params, dt_fdi=rates.dt_fdi, beta=sc.fdi.beta, omega0=S.omega(x0))
    modes = ModeManager(params)
    rng = np.random.default_rng(sc.noise.seed)
    gyro_std = sc.noise.gyro_std

    faults = sorted(sc.faults, key=lambda f: f.t)
    next_fault = 0
    fault_truth: list[dict] = []

    rows: list[list] = []
    fdi_rows: list[list] = []
    speeds_ref = np.full(4, params.Omega_hover)  # held between attitude steps
    ref_sq_sum = np.zeros(4)  # squared references applied over the FDI period
    last_fdi = None
    pos_cmd = None
    ref = traj(0.0)
    outcome = Outcome.COMPLETED
    wall0 = time.perf_counter()

    def measured_omega(x: np.ndarray) -> np.ndarray:
        w = S.omega(x)
        return w + rng.normal(0.0, gyro_std, 3) if gyro_std > 0 else w

    try:
        for n in range(n_steps):
            t = n * dt
            while next_fault < len(faults) and faults[next_fault].t <= t + 1e-9:
                ev = faults[next_fault]
                stuck = plant.apply_fault(ev)
                fault_truth.append(
                    {
                        "t": ev.t,
                        "rotor": ev.rotor,
                        "alpha_given": None if ev.alpha == HOLD else float(ev.alpha),
                        "hold": ev.alpha == HOLD,
                        "alpha_true": stuck / params.Omega_max,
                    }
                )
                next_fault += 1

            x = plant.x
            if n % k_pos == 0:  # FL position controller (17), held for 1/position_hz
                ref = traj(t)
                pos_cmd = position(x, ref)

            if n % k_att == 0:  # attitude NMPC, held for 1/attitude_hz
                if reinvert and n % k_pos != 0:  # D14: v held, inversion at the current yaw
                    pos_cmd = position.invert(pos_cmd.v, float(x[8]))
                if sc.fdi.enabled:
                    modes.commit(t)
                mode = modes.mode
                eta, w = S.eta(x), measured_omega(x)
                if mode.is_fault:
                    cmd = attitude.fault_step(
                        mode.rotor,
                        mode.Omega_alpha_sq,
                        eta,
                        w,
                        np.array([pos_cmd.phi, pos_cmd.theta]),
                        pos_cmd.T,
                    )
                else:
                    cmd = attitude.healthy_step(
                        eta, w, np.array([pos_cmd.phi, pos_cmd.theta, ref.psi]), pos_cmd.T
                    )
                speeds_ref = cmd.speeds_ref
                # log the reference trajectory at t, not the sample the FL controller holds
                rows.append(_log_row(t, x, traj(t), pos_cmd, cmd, plant, last_fdi, mode, params))
                if progress is not None:
                    progress((n + 1) / n_steps)

            actual = plant.step(speeds_ref)
            xn = plant.x  # state after the step: FDI sample and divergence check
            ref_sq_sum += speeds_ref**2
            if (n + 1) % k_fdi == 0:
                t_fdi = (n + 1) * dt
                out = fdi.update(t_fdi, measured_omega(xn), ref_sq_sum / k_fdi)
                ref_sq_sum[:] = 0.0
                if sc.fdi.enabled:
                    modes.observe(out)
                last_fdi = out
                tau_true = (params.M @ actual**2)[1:]
                fdi_rows.append(
                    [t_fdi, *out.tau_p, *tau_true, *out.d, out.norm_d, out.detected,
                     out.rotor or 0]
                )

            if not np.all(np.isfinite(xn)) or max(abs(xn[6]), abs(xn[7])) > MAX_TILT:
                outcome = Outcome.DIVERGED
                break
            if np.linalg.norm(S.pos(xn) - traj((n + 1) * dt).pos) > MAX_POS_ERROR:
                outcome = Outcome.DIVERGED
                break
    except KeyboardInterrupt:
        outcome = Outcome.INTERRUPTED

    wall_s = time.perf_counter() - wall0
    log = pd.DataFrame(rows, columns=LOG_COLUMNS)
    fdi_log = pd.DataFrame(fdi_rows, columns=FDI_COLUMNS)
    from .summary import summarize

    summary = summarize(
        sc, outcome, log, fdi_log, modes, fault_truth, attitude.solver_info, wall_s, params
    )
    return SimulationResult(
        scenario=sc,
        outcome=outcome,
        log=log,
        fdi_log=fdi_log,
        summary=summary,
        events=list(modes.events),
        fault_truth=fault_truth,
        solver_info=dict(attitude.solver_info),
    )


def _log_row(t, x, ref, pos_cmd, cmd, plant, fdi_out, mode, params) -> list:
    """One row of ``log.csv`` in :data:`LOG_COLUMNS` order."""
    # actual speeds over the coming attitude period: (7)-(10) applied to the new references
    speeds = rotor_speeds(cmd.speeds_ref, params.Omega_max, plant.stuck_rotor, plant.stuck_speed)
    u = params.M @ speeds**2  # actual thrust and torques (11)
    if fdi_out is None:
        d, norm_d, det, rot = np.zeros(3), 0.0, False, 0
    else:
        d, norm_d, det, rot = fdi_out.d, fdi_out.norm_d, fdi_out.detected, fdi_out.rotor or 0
    tm = cmd.timing
    return [
        t,
        *x,
        *ref.pos,
        pos_cmd.phi,
        pos_cmd.theta,
        ref.psi,
        pos_cmd.T,
        *speeds,
        *cmd.speeds_ref,
        *u,
        *cmd.tau,
        *d,
        norm_d,
        bool(det),
        int(rot),
        int(mode.rotor or 0),
        (np.sqrt(mode.Omega_alpha_sq) / params.Omega_max) if mode.is_fault else np.nan,
        int(plant.stuck_rotor or 0),
        (plant.stuck_speed / params.Omega_max) if plant.stuck_rotor else np.nan,
        bool(cmd.ok),
        bool(cmd.fallback),
        int(cmd.iterations),
        1e3 * tm.update_s,
        1e3 * tm.solve_s,
        1e3 * tm.load_s,
        1e3 * tm.total_s,
    ]
