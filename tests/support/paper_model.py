"""The paper's vehicle model written a second time, independently of the package.

Used by the tests as the reference the package is checked against. Nothing here
imports the package's formulas: the wrench comes from the rotor geometry (arm
vectors and the cross product), the Euler-angle kinematics from inverting the
map eta_dot -> omega, the translation from the product of the three elementary
rotations. Equation numbers are the paper's.

Rotor layout implied by (6): rotor 1 on the +x arm, 2 on -y, 3 on -x, 4 on +y;
rotors 1 and 3 give a yaw torque -b Omega^2, rotors 2 and 4 +b Omega^2.
"""

from __future__ import annotations

import numpy as np

ARMS = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
"""Unit arm directions of rotors 1..4 in the body frame."""

SPIN = np.array([-1.0, 1.0, -1.0, 1.0])
"""Sign of each rotor's drag torque about the body z axis."""


def wrench(p, speeds_sq: np.ndarray) -> tuple[float, np.ndarray]:
    """Thrust [N] and body torque [N m] of squared rotor speeds [rpm^2], (5)-(6)."""
    sq = np.asarray(speeds_sq, dtype=float)
    forces = p.K_T * sq  # (5) f_i = K_T Omega_i^2
    tau = np.zeros(3)
    for i in range(4):
        tau += np.cross(p.L * ARMS[i], np.array([0.0, 0.0, forces[i]]))
        tau[2] += SPIN[i] * p.b * sq[i]
    return float(forces.sum()), tau


def config_matrix(p) -> np.ndarray:
    """M of (6) built column by column from :func:`wrench` (one rotor at a time)."""
    cols = []
    for i in range(4):
        e = np.zeros(4)
        e[i] = 1.0
        T, tau = wrench(p, e)
        cols.append(np.r_[T, tau])
    return np.array(cols).T


def rotation(eta: np.ndarray) -> np.ndarray:
    """Body-to-world rotation Rz(psi) Ry(theta) Rx(phi) of (2)."""
    phi, theta, psi = eta
    rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0],
                   [-np.sin(theta), 0, np.cos(theta)]])  # fmt: skip
    rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def euler_rates(eta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """eta_dot from omega by solving omega = E(eta) eta_dot (the inverse of W(eta) of (4))."""
    phi, theta = eta[0], eta[1]
    E = np.array([
        [1.0, 0.0, -np.sin(theta)],
        [0.0, np.cos(phi), np.sin(phi) * np.cos(theta)],
        [0.0, -np.sin(phi), np.cos(phi) * np.cos(theta)],
    ])  # fmt: skip
    return np.linalg.solve(E, omega)


def body_accel(p, omega: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """omega_dot = J^-1 (tau - omega x J omega), (3b), with J = diag(Jx, Jy, Jz)."""
    J = np.diag([p.Jx, p.Jy, p.Jz])
    return np.linalg.solve(J, tau - np.cross(omega, J @ omega))


def xdot(p, x: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    """State derivative of (1)-(3); state (pos, vel, eta, omega), speeds [rpm]."""
    T, tau = wrench(p, np.asarray(speeds, dtype=float) ** 2)
    vel, eta, omega = x[3:6], x[6:9], x[9:12]
    acc = rotation(eta) @ np.array([0.0, 0.0, T / p.m]) - np.array([0.0, 0.0, p.g])  # (1b)
    return np.concatenate((vel, acc, euler_rates(eta, omega), body_accel(p, omega, tau)))


def rk4(p, x: np.ndarray, speeds: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta 4 step of :func:`xdot`, speeds held."""
    k1 = xdot(p, x, speeds)
    k2 = xdot(p, x + 0.5 * dt * k1, speeds)
    k3 = xdot(p, x + 0.5 * dt * k2, speeds)
    k4 = xdot(p, x + dt * k3, speeds)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
