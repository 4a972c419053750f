"""Replay the problem sequences through every path, one path at a time.

Each path replays the whole sequence alone (path after path, in one
process), after an untimed warm-up replay of its first :data:`WARMUP`
problems: interleaving the paths step by step was tried first and made the
fast paths ~50 % slower (the ``rebuild`` path's NL writing and Pyomo objects
evict caches and load the allocator), which no single controller would see.
Every path sees the same warm-start history: it warm-starts from its own
previous solution, and all paths start cold at the same steps (first step of
a sequence, stuck-rotor change, gap in the sequence) and after the path's own
failure. Model building and solver creation are not timed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..config import IpoptSettings, NMPCSettings
from ..params import QuadParams
from .paths import PackagePath, StepOutcome, with_horizon
from .sequence import Problem, contiguous

WARMUP = 30
"""Problems replayed untimed by each path before its timed replay."""

ROUNDS = 5
"""Timed replays of the whole sequence by each fast path (see :func:`run_sequence`)."""

SINGLE_ROUND = ("rebuild",)
"""Paths timed on one replay only: ~25x slower than the rest, their ratio needs no more."""

FLOOR = "direct_casadi"
"""Reference path for the agreement check and the floor ratio."""


@dataclass
class Record:
    """All outcomes of one path on one sequence."""

    path: str
    kind: str
    horizon: int
    steps: list[Problem] = field(default_factory=list)
    outcomes: list[StepOutcome] = field(default_factory=list)
    du: list[float] = field(default_factory=list)  # |u - u_floor|_inf per step, NaN if n/a
    rounds: list[int] = field(default_factory=list)  # replay round of each outcome

    def array(self, attr: str) -> np.ndarray:
        return np.array([getattr(o, attr) for o in self.outcomes], dtype=float)


def path_factory(
    name: str, params: QuadParams, ipopt: IpoptSettings
) -> Callable[[NMPCSettings, str, int], object]:
    """Constructor ``(settings, kind, rotor) -> path`` for path ``name``."""
    if name in ("persistent", "rebuild"):
        return lambda st, kind, rotor: PackagePath(name, params, st, ipopt, kind, rotor)
    if name == "direct_casadi":
        from .direct_casadi import DirectNMPC

        return lambda st, kind, rotor: DirectNMPC(params, st, ipopt, kind, rotor)
    if name == "do-mpc":
        from .dompc_nlp import DompcNMPC

        return lambda st, kind, rotor: DompcNMPC(params, st, ipopt, kind, rotor)
    raise ValueError(f"unknown path {name!r}")


def run_sequence(
    problems: list[Problem],
    kind: str,
    settings: NMPCSettings,
    paths: list[str],
    params: QuadParams,
    ipopt: IpoptSettings,
    horizon: int | None = None,
    rounds: int = ROUNDS,
) -> dict[str, Record]:
    """Solve ``problems`` (one NMPC kind) with every path in ``paths``.

    Each fast path replays the whole sequence ``rounds`` times, the paths
    taking turns in a rotating order (round r starts with path r), so that a
    slow spell of the machine falls on every path alike and the ratios
    between paths, measured in the same run, stay meaningful. The paths of
    :data:`SINGLE_ROUND` replay once. Statistics pool all rounds.

    Parameters
    ----------
    problems : list of Problem
        The healthy or the fault sequence, in time order.
    kind : {"healthy", "fault"}
    settings : NMPCSettings
        Weights and default horizon of this NMPC.
    paths : list of str
        Path names; :data:`FLOOR` must be among them for the agreement check.
    horizon : int, optional
        Overrides the horizon (horizon-scaling runs).
    rounds : int
        Timed replays per fast path.

    Returns
    -------
    dict
        ``path name -> Record``.
    """
    st = with_horizon(settings, horizon)
    makers = {name: path_factory(name, params, ipopt) for name in paths}
    solvers: dict[tuple[str, int], object] = {}
    for pr in problems:  # build every model before timing anything
        for name, make in makers.items():
            if (name, pr.rotor) not in solvers:
                solvers[name, pr.rotor] = make(st, kind, pr.rotor or 4)
    recs = {name: Record(name, kind, int(st.horizon)) for name in paths}

    def timed(name: str, r: int) -> None:
        rec = recs[name]
        rec.steps += problems
        rec.outcomes += _replay(solvers, name, problems)
        rec.rounds += [r] * len(problems)

    for name in paths:
        _replay(solvers, name, problems[:WARMUP])  # warm-up, untimed
    for name in paths:
        if name in SINGLE_ROUND:
            timed(name, 0)
    fast = [name for name in paths if name not in SINGLE_ROUND]
    for r in range(max(1, rounds)):
        k = r % len(fast) if fast else 0
        for name in fast[k:] + fast[:k]:
            timed(name, r)
    floor = recs.get(FLOOR)
    n = len(problems)
    for rec in recs.values():
        for k, out in enumerate(rec.outcomes):
            ref = floor.outcomes[k % n] if floor is not None else None
            ok = out.ok and ref is not None and ref.ok
            rec.du.append(float(np.max(np.abs(out.u - ref.u))) if ok else float("nan"))
    return recs


def _replay(solvers: dict, name: str, problems: list[Problem]) -> list[StepOutcome]:
    """Solve ``problems`` in order with path ``name``; cold at the same steps for all."""
    outs: list[StepOutcome] = []
    prev: Problem | None = None
    cold = True
    for pr in problems:
        s = solvers[name, pr.rotor]
        if cold or not contiguous(prev, pr):
            s.reset()
        out = s.solve(pr)
        cold = not out.ok
        outs.append(out)
        prev = pr
    return outs
