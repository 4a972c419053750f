"""A small attitude-only closed loop for the controller and benchmark tests.

The rotation dynamics (3) alone, integrated with RK4 at 1 kHz, driven by the
attitude controller at 100 Hz; the rotors follow their references exactly,
so the torque reaching the body is (6) applied to them. Test-side code: the
package's own plant is :mod:`quadftc_pyomo.physics.plant`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from quadftc_pyomo.control.nmpc.controller import AttitudeCommand, AttitudeController
from quadftc_pyomo.control.nmpc.model import W_matrix
from quadftc_pyomo.paper import ATTITUDE_PERIOD_S
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.studies.bench.sequence import Problem


class AttitudeRun(NamedTuple):
    """Angles and rates at the control instants (n_steps + 1 rows) and the commands."""

    eta: np.ndarray
    omega: np.ndarray
    commands: list[AttitudeCommand]


def rotation_rhs(params: QuadParams, eta: np.ndarray, omega: np.ndarray, tau: np.ndarray):
    """Right-hand side of (3a)-(3b): (eta_dot, omega_dot)."""
    eta_dot = W_matrix(eta) @ omega  # (3a)
    omega_dot = params.J_inv @ (-np.cross(omega, params.J @ omega) + tau)  # (3b)
    return eta_dot, omega_dot


def rk4_step(params: QuadParams, eta, omega, tau, h: float):
    """One RK4 step of (3) with constant torque ``tau`` [N m] over ``h`` [s]."""
    k1e, k1w = rotation_rhs(params, eta, omega, tau)
    k2e, k2w = rotation_rhs(params, eta + h / 2 * k1e, omega + h / 2 * k1w, tau)
    k3e, k3w = rotation_rhs(params, eta + h / 2 * k2e, omega + h / 2 * k2w, tau)
    k4e, k4w = rotation_rhs(params, eta + h * k3e, omega + h * k3w, tau)
    eta = eta + h / 6 * (k1e + 2 * k2e + 2 * k3e + k4e)
    omega = omega + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    return eta, omega


def simulate_attitude(
    ctrl: AttitudeController,
    refs: np.ndarray,
    T_r: float,
    rotor: int | None = None,
    Omega_alpha_sq: float = 0.0,
    plant_substeps: int = 10,
    eta0: np.ndarray | None = None,
) -> AttitudeRun:
    """Closed loop of the rotation dynamics (3) under the attitude controller.

    Parameters
    ----------
    ctrl : AttitudeController
    refs : ndarray, shape (n_steps, 3) or (n_steps, 2)
        Angle references per control step (2 columns under fault).
    T_r : float
        Thrust reference [N], constant.
    rotor, Omega_alpha_sq : int or None, float
        Stuck rotor (None: healthy NMPC) and its squared speed [rpm^2].
    plant_substeps : int
        RK4 steps per control period (10: 1 kHz for a 10 ms period).
    eta0 : ndarray, optional
        Initial angles [rad]; rates start at zero.
    """
    p = ctrl.params
    dt = ctrl.settings.healthy.dt if rotor is None else ctrl.settings.fault.dt
    h = dt / plant_substeps
    eta = np.zeros(3) if eta0 is None else np.array(eta0, dtype=float)
    omega = np.zeros(3)
    etas, omegas, cmds = [eta.copy()], [omega.copy()], []
    for ref in refs:
        if rotor is None:
            cmd = ctrl.healthy_step(eta, omega, ref, T_r)
        else:
            cmd = ctrl.fault_step(rotor, Omega_alpha_sq, eta, omega, ref, T_r)
        cmds.append(cmd)
        tau = p.M[1:] @ cmd.speeds_ref_sq  # (6): rotors at their references, (7)
        for _ in range(plant_substeps):
            eta, omega = rk4_step(p, eta, omega, tau, h)
        etas.append(eta.copy())
        omegas.append(omega.copy())
    return AttitudeRun(np.array(etas), np.array(omegas), cmds)


def problems_of_run(
    params: QuadParams, run: AttitudeRun, refs: np.ndarray, T_r: float,
    rotor: int | None = None, Omega_alpha_sq: float = 0.0,
) -> list[Problem]:  # fmt: skip
    """The NMPC problems the controller solved along ``run``, as the benchmark replays them.

    u(-1) of step k is the torque commanded at step k-1 (zero at the first
    step), scaled (D3, D4), as :class:`AttitudeController` passes it.
    """
    ts = params.torque_scale
    out = []
    tau_prev = np.zeros(3)
    for k, (ref, cmd) in enumerate(zip(refs, run.commands, strict=True)):
        n_c = len(ref)
        out.append(Problem(
            step=k, t=k * ATTITUDE_PERIOD_S, kind="healthy" if rotor is None else "fault",
            rotor=rotor or 0, eta=run.eta[k].copy(), omega=run.omega[k].copy(),
            eta_ref=np.array(ref, dtype=float), T_r=float(T_r),
            u_prev=tau_prev[:n_c] / ts[:n_c], Omega_alpha_sq=float(Omega_alpha_sq),
        ))  # fmt: skip
        tau_prev = cmd.tau
    return out
