"""State vector of the plant (1)-(3), defined once.

``x = [x, y, z, vx, vy, vz, phi, theta, psi, wx, wy, wz]``: position [m] and
velocity [m/s] in the world frame (1), roll-pitch-yaw angles eta [rad] (2)-(3a)
and body angular rates omega [rad/s] (3b). Rotors have no dynamics in the
paper's model (7), so rotor speeds are not states.
"""

from __future__ import annotations

import numpy as np

NX = 12
"""Length of the state vector."""

POS = slice(0, 3)
VEL = slice(3, 6)
ETA = slice(6, 9)
OMEGA = slice(9, 12)

NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "wx", "wy", "wz")
"""Names of the state entries, in order; used for log columns and YAML keys."""

INDEX = {name: k for k, name in enumerate(NAMES)}


def pos(x: np.ndarray) -> np.ndarray:
    """Position xi [m]."""
    return x[POS]


def vel(x: np.ndarray) -> np.ndarray:
    """Velocity v [m/s]."""
    return x[VEL]


def eta(x: np.ndarray) -> np.ndarray:
    """Euler angles (phi, theta, psi) [rad]."""
    return x[ETA]


def omega(x: np.ndarray) -> np.ndarray:
    """Body angular rates (wx, wy, wz) [rad/s]."""
    return x[OMEGA]


def make_state(
    pos: np.ndarray | None = None,
    vel: np.ndarray | None = None,
    eta: np.ndarray | None = None,
    omega: np.ndarray | None = None,
) -> np.ndarray:
    """Assemble a state vector from named parts (missing parts are zero)."""
    x = np.zeros(NX)
    for part, sl in ((pos, POS), (vel, VEL), (eta, ETA), (omega, OMEGA)):
        if part is not None:
            x[sl] = part
    return x
