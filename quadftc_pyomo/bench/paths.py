"""Solve paths under benchmark, behind one small interface.

Every path is an object with ``name``, ``kind``, ``horizon``, ``reset()`` and
``solve(problem) -> StepOutcome``. :class:`PackagePath` wraps the package's
own ``persistent`` and ``rebuild`` solvers (:mod:`quadftc_pyomo.nmpc.solvers`),
which take u(-1) directly, so no hook in the NMPC package is needed. The
direct CasADi and do-mpc paths live in :mod:`.direct_casadi` and
:mod:`.dompc_nlp`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ..config import IpoptSettings, NMPCSettings
from ..nmpc.model import build_fault_model, build_healthy_model
from ..nmpc.solvers import make_solver
from ..params import QuadParams
from .sequence import Problem


@dataclass(frozen=True)
class StepOutcome:
    """Result of one benchmarked solve.

    Attributes
    ----------
    ok : bool
        Accepted IPOPT status (and, where the path checks it, feasible point).
    status : str
    iterations : int
    u : ndarray
        First-stage scaled torques u(0).
    total_ms : float
        Wall time of ``solve`` as seen by the benchmark [ms].
    update_ms, solve_ms, load_ms : float
        The path's own split (NaN where the path has none) [ms].
    """

    ok: bool
    status: str
    iterations: int
    u: np.ndarray
    total_ms: float
    update_ms: float = float("nan")
    solve_ms: float = float("nan")
    load_ms: float = float("nan")


def with_horizon(settings: NMPCSettings, horizon: int | None) -> NMPCSettings:
    """``settings`` with another horizon (unchanged if ``horizon`` is None)."""
    return settings if horizon is None else replace(settings, horizon=int(horizon))


class PackagePath:
    """The package's ``persistent`` or ``rebuild`` path on one NMPC model.

    Parameters
    ----------
    path : {"persistent", "rebuild"}
    params : QuadParams
    settings : NMPCSettings
        Horizon and weights of this NMPC.
    ipopt : IpoptSettings
    kind : {"healthy", "fault"}
    rotor : int
        Stuck rotor for ``kind="fault"``.
    """

    def __init__(
        self,
        path: str,
        params: QuadParams,
        settings: NMPCSettings,
        ipopt: IpoptSettings,
        kind: str,
        rotor: int = 4,
    ) -> None:
        self.name = path
        self.kind = kind
        self.horizon = int(settings.horizon)
        if kind == "healthy":
            model = build_healthy_model(params, settings)
        else:
            model = build_fault_model(params, settings, rotor)
        self.solver = make_solver(path, params, model, ipopt)
        self.info = dict(self.solver.info)

    def reset(self) -> None:
        self.solver.reset()

    def solve(self, p: Problem) -> StepOutcome:
        t0 = time.perf_counter()
        res = self.solver.solve(p.eta, p.omega, p.eta_ref, p.T_r, p.u_prev, p.Omega_alpha_sq)
        t1 = time.perf_counter()
        tm = res.timing
        return StepOutcome(
            ok=res.ok, status=res.status, iterations=res.iterations, u=np.array(res.u),
            total_ms=1e3 * (t1 - t0), update_ms=1e3 * tm.update_s, solve_ms=1e3 * tm.solve_s,
            load_ms=1e3 * tm.load_s,
        )  # fmt: skip


def default_ipopt() -> IpoptSettings:
    """IPOPT settings of the paper's scenario (config defaults)."""
    return IpoptSettings()
