"""The sequence of NMPC problems the benchmark replays (docs/benchmark.md).

One closed-loop run of a scenario gives, per attitude step, everything an NMPC
solve depends on: measured state, references, T_r, mode (healthy or stuck rotor
with its estimated speed) and the torque applied at the previous step, u(-1) of
the cost (D4). Steps in healthy mode form the healthy sequence, steps in fault
mode the fault sequence. Every path then solves exactly these problems, so the
timings compare solvers, not closed loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...control import allocation as al
from ...control.nmpc.solvers import ModelKey
from ...physics.params import FaultAllocation, QuadParams

KINDS = ("healthy", "fault")


@dataclass(frozen=True)
class Problem:
    """Data of one NMPC solve, in the units of :mod:`quadftc_pyomo.control.nmpc.solvers`.

    Attributes
    ----------
    step : int
        Row of the closed-loop log (attitude step index); ``-1`` if synthetic.
    t : float
        Time of the step [s].
    kind : str
        ``"healthy"`` (19)-(20) or ``"fault"`` (28).
    rotor : int
        Stuck rotor (1-based), 0 for healthy.
    eta, omega : ndarray, shape (3,)
        Measured angles [rad] and body rates [rad/s].
    eta_ref : ndarray, shape (3,) healthy, (2,) fault
        Angle references [rad].
    T_r : float
        Thrust reference [N].
    u_prev : ndarray, shape like ``eta_ref``
        Torque applied at the previous step, scaled by ``torque_scale`` (D3, D4).
    Omega_alpha_sq : float
        Estimated squared stuck speed [rpm^2] (0 for healthy).
    """

    step: int
    t: float
    kind: str
    rotor: int
    eta: np.ndarray
    omega: np.ndarray
    eta_ref: np.ndarray
    T_r: float
    u_prev: np.ndarray
    Omega_alpha_sq: float

    @property
    def n_c(self) -> int:
        return len(self.eta_ref)

    @property
    def key(self) -> ModelKey:
        """The controller's name of the model solved: ``"healthy"`` or the stuck rotor."""
        return "healthy" if self.rotor == 0 else self.rotor


def problems_from_log(log: pd.DataFrame, params: QuadParams) -> list[Problem]:
    """Rebuild the NMPC problems of a closed-loop ``log.csv``.

    u(-1) of step k is the torque applied at step k-1 (columns
    ``tau_*_r``), zero at the first step, as
    :class:`~quadftc_pyomo.control.nmpc.controller.AttitudeController` does; under fault only
    the roll and pitch entries are used (also at the switch).
    """
    ts = params.torque_scale
    tau = log[["tau_phi_r", "tau_theta_r", "tau_psi_r"]].to_numpy(float)
    eta = log[["phi", "theta", "psi"]].to_numpy(float)
    omega = log[["wx", "wy", "wz"]].to_numpy(float)
    ref = log[["phi_r", "theta_r", "psi_r"]].to_numpy(float)
    out: list[Problem] = []
    for k in range(len(log)):
        row = log.iloc[k]
        rotor = int(row["mode_rotor"])
        u_prev = tau[k - 1] / ts if k > 0 else np.zeros(3)
        if rotor == 0:
            kind, n_c, Oa = "healthy", 3, 0.0
        else:
            kind, n_c = "fault", 2
            Oa = float((row["mode_alpha"] * params.Omega_max) ** 2)
        out.append(
            Problem(
                step=k, t=float(row["t"]), kind=kind, rotor=rotor, eta=eta[k].copy(),
                omega=omega[k].copy(), eta_ref=ref[k, :n_c].copy(), T_r=float(row["T_r"]),
                u_prev=u_prev[:n_c].copy(), Omega_alpha_sq=Oa,
            )
        )  # fmt: skip
    return out


def split(problems: list[Problem]) -> dict[str, list[Problem]]:
    """The healthy and the fault sequences, each in time order."""
    return {kind: [p for p in problems if p.kind == kind] for kind in KINDS}


def previous_key(prev: Problem | None, cur: Problem) -> ModelKey | None:
    """Model the controller solved at the attitude step before ``cur``, if it is ``prev``'s.

    A sequence holds the steps of one kind (healthy or fault) in time order,
    so a gap in the step numbers means that the closed loop solved another
    model in between: the controller's previous model then was not ``cur``'s,
    which None stands for (it equals no key). Synthetic problems (step -1)
    never follow one another.
    """
    if prev is None or cur.step < 0 or cur.step != prev.step + 1:
        return None
    return prev.key


def random_problems(
    params: QuadParams, kind: str, n: int, seed: int = 0, rotor: int = 4, alpha: float = 0.66
) -> list[Problem]:
    """``n`` random, feasible NMPC problems near hover (for tests).

    Angles up to 0.3 rad, rates up to 1 rad/s, references up to 0.3 rad,
    T_r within +-20 % of m g, u(-1) inside the feasible set (20)/(25).
    """
    rng = np.random.default_rng(seed)
    ts = params.torque_scale
    out: list[Problem] = []
    fa = FaultAllocation.for_rotor(params, rotor) if kind == "fault" else None
    Oa = (alpha * params.Omega_max) ** 2 if fa is not None else 0.0
    while len(out) < n:
        T_r = params.m * params.g * rng.uniform(0.8, 1.2)
        if fa is None:
            A, c = al.healthy_feasible_set(params, T_r)
            n_c = 3
        else:
            A, c = al.fault_feasible_set(params, fa, T_r, Oa)
            n_c = 2
        centre = al.chebyshev_centre(A, c, scale=ts[:n_c])
        if centre.radius <= 0.0:
            continue
        tau_prev = al.retract(A, c, centre.x + rng.normal(0.0, 0.2, n_c) * ts[:n_c], centre.x)
        out.append(
            Problem(
                step=-1, t=0.0, kind=kind, rotor=0 if fa is None else rotor,
                eta=rng.uniform(-0.3, 0.3, 3), omega=rng.uniform(-1.0, 1.0, 3),
                eta_ref=rng.uniform(-0.3, 0.3, n_c), T_r=float(T_r),
                u_prev=tau_prev / ts[:n_c], Omega_alpha_sq=float(Oa),
            )
        )  # fmt: skip
    return out
