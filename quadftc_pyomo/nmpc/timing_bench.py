"""Per-step solve times of both NMPCs on both solve paths.

Run ``python -m quadftc_pyomo.nmpc.timing_bench`` (``--help`` for options). A
tiny closed loop of the rotation dynamics (3) alone, integrated with RK4 at
1 kHz, is driven by the attitude controller at 100 Hz with piecewise-constant
references, so the solves see the warm starts and reference changes of a real
run. The numbers are wall times of :class:`~quadftc_pyomo.nmpc.AttitudeCommand`
``timing.total_s``; they depend on the machine and its load.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..config import ControllerSettings
from ..params import QuadParams
from .controller import AttitudeCommand, AttitudeController
from .model import W_matrix


# ------------------------------------------------------------------ tiny plant (3)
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
) -> tuple[np.ndarray, list[AttitudeCommand]]:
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

    Returns
    -------
    eta : ndarray, shape (n_steps + 1, 3)
        Angles at the control instants.
    commands : list of AttitudeCommand
    """
    p = ctrl.params
    dt = ctrl.settings.healthy.dt if rotor is None else ctrl.settings.fault.dt
    h = dt / plant_substeps
    eta = np.zeros(3) if eta0 is None else np.array(eta0, dtype=float)
    omega = np.zeros(3)
    out = [eta.copy()]
    cmds = []
    for ref in refs:
        if rotor is None:
            cmd = ctrl.healthy_step(eta, omega, ref, T_r)
        else:
            cmd = ctrl.fault_step(rotor, Omega_alpha_sq, eta, omega, ref, T_r)
        cmds.append(cmd)
        tau = p.M[1:] @ cmd.speeds_ref_sq  # (6): rotors track their references, (7)
        for _ in range(plant_substeps):
            eta, omega = rk4_step(p, eta, omega, tau, h)
        out.append(eta.copy())
    return np.array(out), cmds


def reference_sequence(n_steps: int, n_axes: int, seed: int = 0, hold: int = 50) -> np.ndarray:
    """Piecewise-constant references, a new random level every ``hold`` steps [rad]."""
    rng = np.random.default_rng(seed)
    levels = rng.uniform(-0.2, 0.2, size=(n_steps // hold + 1, n_axes))
    return np.repeat(levels, hold, axis=0)[:n_steps]


# ------------------------------------------------------------------ benchmark
def summarise(times_s: np.ndarray) -> dict:
    """n, median, p95, p99, max [ms]."""
    ms = 1e3 * np.asarray(times_s)
    return {"n": int(ms.size), "median": float(np.median(ms)), "p95": float(np.percentile(ms, 95)),
            "p99": float(np.percentile(ms, 99)), "max": float(ms.max())}  # fmt: skip


def run_bench(paths=("persistent", "rebuild"), n_steps: int = 400, rotor: int = 4,
              alpha: float = 0.66, seed: int = 0) -> list[dict]:  # fmt: skip
    """Time both NMPCs on each path; one row per (path, NMPC)."""
    p = QuadParams()
    T_r = p.m * p.g
    Oa_sq = (alpha * p.Omega_max) ** 2
    rows = []
    for path in paths:
        ctrl = AttitudeController(p, ControllerSettings(solver=path))
        ctrl.prepare((rotor,))  # time the solves, not the lazy build of the fault model
        for nmpc in ("healthy", f"fault{rotor}"):
            ctrl.reset()
            healthy = nmpc == "healthy"
            refs = reference_sequence(n_steps, 3 if healthy else 2, seed)
            _, cmds = simulate_attitude(
                ctrl, refs, T_r, None if healthy else rotor, Oa_sq
            )
            row = {"path": path, "nmpc": nmpc, **summarise([c.timing.total_s for c in cmds])}
            row["solve_median"] = float(np.median([c.timing.solve_s for c in cmds]) * 1e3)
            row["iter_median"] = float(np.median([c.iterations for c in cmds]))
            row["fallbacks"] = sum(c.fallback for c in cmds)
            row["route"] = ctrl.solver_info["route"]
            rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Command line of the benchmark; prints one line per path and NMPC."""
    ap = argparse.ArgumentParser(prog="python -m quadftc_pyomo.nmpc.timing_bench")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--paths", default="persistent,rebuild")
    ap.add_argument("--rotor", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    rows = run_bench(tuple(a.paths.split(",")), a.steps, a.rotor, seed=a.seed)
    print(f"{'path':<11}{'nmpc':<9}{'n':>5}{'median':>9}{'p95':>9}{'p99':>9}{'max':>9}"
          f"{'solve50':>9}{'iter50':>7}{'fallb':>6}  [ms]")  # fmt: skip
    for r in rows:
        print(f"{r['path']:<11}{r['nmpc']:<9}{r['n']:>5}{r['median']:>9.3f}{r['p95']:>9.3f}"
              f"{r['p99']:>9.3f}{r['max']:>9.3f}{r['solve_median']:>9.3f}{r['iter_median']:>7.0f}"
              f"{r['fallbacks']:>6}")  # fmt: skip
    for route in sorted({r["route"] for r in rows}):
        print("route:", route)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
