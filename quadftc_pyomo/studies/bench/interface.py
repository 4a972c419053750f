"""What every solve path under benchmark is: :class:`SolvePath`, its input and its outcome.

A path is built from a :class:`PathSpec` (vehicle, NMPC settings, IPOPT
settings, healthy or fault model, stuck rotor) and solves one
:class:`~quadftc_pyomo.studies.bench.sequence.Problem` per call. The paths are the
package's ``persistent`` and ``rebuild`` solvers (:mod:`.paths`), do-mpc
(:mod:`.dompc_nlp`) and the NLP written directly in CasADi
(:mod:`.direct_casadi`, the floor). Nothing here builds or solves an NLP:
the floor shares its arguments with the package's paths, never their
formulation. ``tests/test_bench.py`` checks every path against this contract.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np

from ...physics.params import FaultAllocation, QuadParams
from ...spec.config import IpoptSettings, NMPCSettings
from .sequence import Problem

Kind = Literal["healthy", "fault"]


@dataclass(frozen=True)
class PathSpec:
    """The arguments every path is built from.

    Attributes
    ----------
    params : QuadParams
    settings : NMPCSettings
        Horizon, weights and prediction step of this NMPC.
    ipopt : IpoptSettings
    kind : {"healthy", "fault"}
        Healthy NMPC (19)-(20) or NMPC under fault (28).
    rotor : int
        Stuck rotor (1-based) of the fault model; ignored for ``kind="healthy"``.
    """

    params: QuadParams
    settings: NMPCSettings
    ipopt: IpoptSettings
    kind: Kind
    rotor: int = 4

    def __post_init__(self) -> None:
        if self.kind not in ("healthy", "fault"):
            raise ValueError(f"kind must be 'healthy' or 'fault', got {self.kind!r}")
        if self.settings.n_axes != self.n_c:
            raise ValueError(f"{self.kind} NMPC needs {self.n_c} weights, "
                             f"got {self.settings.n_axes}")  # fmt: skip

    @property
    def fault(self) -> bool:
        return self.kind == "fault"

    @property
    def horizon(self) -> int:
        return int(self.settings.horizon)

    @property
    def n_c(self) -> int:
        """Decided torques: roll, pitch, yaw healthy; roll and pitch under fault."""
        return 2 if self.fault else 3

    @property
    def allocation(self) -> FaultAllocation | None:
        """Proposition 1's matrices of the stuck rotor (None for the healthy model)."""
        return FaultAllocation.for_rotor(self.params, self.rotor) if self.fault else None


@dataclass(frozen=True)
class StepOutcome:
    """Result of one benchmarked solve.

    Attributes
    ----------
    ok : bool
        Accepted IPOPT status (and, where the path checks it, feasible point).
    status : str
        The solver's own status text.
    iterations : int
        IPOPT iterations (-1 where the route does not report them).
    u : ndarray
        First-stage scaled torques u(0).
    total_ms : float
        Wall time of ``solve`` as seen by the benchmark [ms].
    update_ms, solve_ms, load_ms : float
        The path's own split [ms]: parameters and warm start; the solver call;
        reading (and checking) the solution.
    cpu_ms : float
        CPU time of this thread during ``solve`` [ms], set by the replay
        (NaN until then): the wall time less the time the machine gave to
        other processes.
    """

    ok: bool
    status: str
    iterations: int
    u: np.ndarray
    total_ms: float
    update_ms: float
    solve_ms: float
    load_ms: float
    cpu_ms: float = float("nan")


@runtime_checkable
class SolvePath(Protocol):
    """One way of solving the attitude NMPC, as the benchmark drives it.

    Attributes
    ----------
    name : str
        One of :data:`~quadftc_pyomo.studies.bench.paths.PATH_NAMES`.
    kind : {"healthy", "fault"}
    horizon : int
    info : dict
        At least ``path`` and ``route`` (how IPOPT is reached).
    """

    name: str
    kind: Kind
    horizon: int
    info: dict

    def reset(self) -> None:
        """Forget any warm start: the next :meth:`solve` starts cold."""
        ...

    def solve(self, problem: Problem) -> StepOutcome:
        """Solve ``problem``, warm-started from the previous solve unless reset."""
        ...
