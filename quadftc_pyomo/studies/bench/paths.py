"""The solve paths under benchmark, built by name (:func:`make_path`).

:class:`PackagePath` wraps the package's own ``persistent``, ``rebuild``,
``sqp`` and ``rti`` solvers (:mod:`quadftc_pyomo.control.nmpc.solvers`), which take
u(-1) directly, so
the benchmark needs no hook in the NMPC package. ``rebuild`` goes through an
``ipopt`` executable when one is on the PATH and through casadi's IPOPT
otherwise (its ``info["route"]`` says which). The direct CasADi floor and
do-mpc live in :mod:`.direct_casadi` and :mod:`.dompc_nlp`; all satisfy
:class:`~quadftc_pyomo.studies.bench.interface.SolvePath`.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ...control.nmpc.factory import make_solver
from ...control.nmpc.model import build_fault_model, build_healthy_model
from ...spec.config import NMPCSettings
from .interface import PathSpec, SolvePath, StepOutcome
from .sequence import Problem

FLOOR = "direct_casadi"
"""Reference path for the agreement check and the floor ratio."""

PACKAGE_PATHS = ("rebuild", "persistent", "sqp", "rti")
"""The package's own solve paths (:data:`quadftc_pyomo.control.nmpc.registry.PATHS`)."""

PATH_NAMES = ("rebuild", "persistent", "sqp", "rti", "do-mpc", FLOOR)
"""Every path, in the order of the report."""


def with_horizon(settings: NMPCSettings, horizon: int | None) -> NMPCSettings:
    """``settings`` with another horizon (unchanged if ``horizon`` is None)."""
    return settings if horizon is None else replace(settings, horizon=int(horizon))


class PackagePath:
    """One of the package's solve paths on one NMPC model.

    Parameters
    ----------
    path : one of :data:`PACKAGE_PATHS`
    spec : PathSpec
    """

    def __init__(self, path: str, spec: PathSpec) -> None:
        self.name = path
        self.kind = spec.kind
        self.horizon = spec.horizon
        if spec.fault:
            model = build_fault_model(spec.params, spec.settings, spec.rotor)
        else:
            model = build_healthy_model(spec.params, spec.settings)
        self.solver = make_solver(path, spec.params, model, spec.ipopt)
        self.info = dict(self.solver.info)

    def reset(self) -> None:
        """Forget the warm start: the next solve starts from the rollout guess."""
        self.solver.reset()

    def solve(self, problem: Problem) -> StepOutcome:
        """One controller solve of ``problem`` (scaled torques)."""
        p = problem
        t0 = time.perf_counter()
        res = self.solver.solve(p.eta, p.omega, p.eta_ref, p.T_r, p.u_prev, p.Omega_alpha_sq)
        t1 = time.perf_counter()
        tm = res.timing
        return StepOutcome(
            ok=res.ok, status=res.status, iterations=res.iterations, u=np.array(res.u),
            total_ms=1e3 * (t1 - t0), update_ms=1e3 * tm.update_s, solve_ms=1e3 * tm.solve_s,
            load_ms=1e3 * tm.load_s,
        )  # fmt: skip


def make_path(name: str, spec: PathSpec) -> SolvePath:
    """The path ``name`` (one of :data:`PATH_NAMES`) for the NMPC of ``spec``."""
    if name in PACKAGE_PATHS:
        return PackagePath(name, spec)
    if name == FLOOR:
        from .direct_casadi import DirectNMPC

        return DirectNMPC(spec)
    if name == "do-mpc":
        from .dompc_nlp import DompcNMPC

        return DompcNMPC(spec)
    raise ValueError(f"unknown solve path {name!r}; known: {', '.join(PATH_NAMES)}")
