"""Drive quadftc-pyomo's controller from a simulator of your own.

The plant below is not the package's: a rigid body with a rotation matrix
(no Euler angles in its state), integrated with semi-implicit Euler at 1 kHz,
with one rotor stuck from ``t_fault`` on. The package's controller only sees
a Measurement (time, position, velocity, Euler angles, body rates) every
plant period and returns rotor-speed references.

Run: ``python examples/own_simulator.py`` (about 3 s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quadftc_pyomo import FaultTolerantController, Measurement, QuadParams, load_scenario


def euler_zyx(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw of R = Rz(psi) Ry(theta) Rx(phi)."""
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])])


def hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def my_plant_step(s: dict, speeds: np.ndarray, p: QuadParams, dt: float) -> None:
    """One step of a rotation-matrix rigid body; thrust and torques from the rotor speeds."""
    T, tau = p.K_T * np.sum(speeds**2), (p.M @ speeds**2)[1:]  # rotor layout of the vehicle
    J = np.diag([p.Jx, p.Jy, p.Jz])
    s["w"] = s["w"] + dt * np.linalg.solve(J, tau - np.cross(s["w"], J @ s["w"]))
    s["R"] = s["R"] @ (np.eye(3) + dt * hat(s["w"]))
    u, _, vt = np.linalg.svd(s["R"])  # keep R a rotation
    s["R"] = u @ vt
    s["v"] = s["v"] + dt * (s["R"][:, 2] * T / p.m - np.array([0.0, 0.0, p.g]))
    s["p"] = s["p"] + dt * s["v"]


def fly(duration: float = 3.0, t_fault: float = 1.5, rotor: int = 4, alpha: float = 0.68):
    """Fly on the plant above with rotor ``rotor`` stuck at ``alpha`` from ``t_fault``.

    Returns (times [s], positions [m], the controller).
    """
    # the controller settings (Table 2, rates, FDI) and the reference of a scenario file;
    # its fault timeline is the plant's business, so this plant sticks the rotor itself
    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "nominal.yaml")
    p = QuadParams()
    ctrl = FaultTolerantController.from_scenario(sc, p)
    dt = 1.0 / sc.rates.plant_hz
    s = {"p": ctrl.trajectory(0.0).pos.copy(), "v": np.zeros(3), "R": np.eye(3),
         "w": np.zeros(3)}
    times, positions = [], []
    for n in range(int(round(duration / dt))):
        t = n * dt
        meas = Measurement(t, s["p"], s["v"], euler_zyx(s["R"]), s["w"])
        speeds = np.clip(ctrl.step(meas).speeds_ref, 0.0, p.Omega_max)
        if t >= t_fault:
            speeds[rotor - 1] = alpha * p.Omega_max  # the stuck rotor ignores its reference
        my_plant_step(s, speeds, p, dt)
        times.append(t + dt)
        positions.append(s["p"].copy())
    return np.array(times), np.array(positions), ctrl


if __name__ == "__main__":
    t, pos, ctrl = fly()
    ref = np.array([ctrl.trajectory(ti).pos for ti in t])
    err = np.linalg.norm(pos - ref, axis=1)
    for e in ctrl.events:
        print(f"t = {e.t_detect:.3f} s: rotor {e.rotor} isolated, alpha = {e.alpha_estimated:.3f}")
    print(f"tracking RMS {100 * np.sqrt(np.mean(err**2)):.2f} cm, max {100 * err.max():.2f} cm")
