"""Build a solve path by name: the one module that knows every solver class.

The names are those of :mod:`.registry`; the solver classes live in
:mod:`.solvers` (``persistent``), :mod:`.rebuild` and :mod:`.sqp`, which import
the base classes of :mod:`.solvers` and nothing of this module.
"""

from __future__ import annotations

import pyomo.environ as pyo

from ...physics.params import QuadParams
from ...spec.config import IpoptSettings
from .rebuild import RebuildSolver
from .registry import PATHS
from .solvers import NMPCSolver, PersistentSolver
from .sqp import RtiSolver, SqpSolver

SOLVERS = {"persistent": PersistentSolver, "rebuild": RebuildSolver, "sqp": SqpSolver,
           "rti": RtiSolver}
"""The class of each solve path of :data:`~.registry.PATHS`."""


def make_solver(
    path: str, params: QuadParams, model: pyo.ConcreteModel, ipopt: IpoptSettings
) -> NMPCSolver:
    """The solve path ``path`` (one of :data:`~.registry.PATHS`) for ``model``."""
    if path not in SOLVERS:
        raise ValueError(f"solver path must be one of {', '.join(PATHS)}; got {path!r}")
    return SOLVERS[path](params, model, ipopt)
