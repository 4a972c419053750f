"""The one replay of a problem sequence, and the timed rounds over all paths.

:func:`replay` solves a sequence in order with one path (one instance per
stuck rotor) and resets it where the controller would:
:func:`~quadftc_pyomo.control.nmpc.solvers.starts_cold` on the model key of the
previous step and on the path's own previous outcome (first step of a
sequence, a mode or stuck-rotor change, a gap in the sequence, after a
failure). Every path thus warm-starts from its own previous solution, with
the same cold starts as the controller.

:func:`run_sequence` times the paths one whole replay at a time, after an
untimed warm-up replay of the first :data:`WARMUP` problems: interleaving
the paths step by step was tried first and made the fast paths ~50 % slower
(the ``rebuild`` path's NL writing and Pyomo objects evict caches and load
the allocator), which no single controller would see. Model building and
solver creation are not timed.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from ...control.nmpc.solvers import starts_cold
from ...physics.params import QuadParams
from ...spec.config import IpoptSettings, NMPCSettings
from .interface import PathSpec, SolvePath, StepOutcome
from .paths import FLOOR, make_path, with_horizon
from .sequence import Problem, previous_key

WARMUP = 30
"""Problems replayed untimed by each path before its timed replay."""

ROUNDS = 5
"""Timed replays of the whole sequence by each fast path (see :func:`run_sequence`)."""

SINGLE_ROUND = ("rebuild",)
"""Paths timed on one replay only: ~25x slower than the rest, their ratio needs no more."""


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


def replay(paths: Mapping[int, SolvePath], problems: list[Problem]) -> list[StepOutcome]:
    """Solve ``problems`` in order, cold where the controller starts cold.

    Each outcome gets the thread's CPU time of its solve (``cpu_ms``).

    Parameters
    ----------
    paths : mapping
        Stuck rotor (0 for healthy) -> the path instance of that model, as
        :func:`build_paths` gives.
    problems : list of Problem
        One sequence, in time order.
    """
    outs: list[StepOutcome] = []
    prev: Problem | None = None
    prev_ok = False
    for pr in problems:
        path = paths[pr.rotor]
        if starts_cold(previous_key(prev, pr), pr.key, prev_ok):
            path.reset()
        c0 = time.thread_time()
        out = path.solve(pr)
        out = replace(out, cpu_ms=1e3 * (time.thread_time() - c0))
        outs.append(out)
        prev, prev_ok = pr, out.ok
    return outs


def build_paths(name: str, spec: PathSpec, problems: list[Problem]) -> dict[int, SolvePath]:
    """Path ``name`` once per model of ``problems`` (rotor -> path)."""
    out: dict[int, SolvePath] = {}
    for pr in problems:
        if pr.rotor not in out:
            out[pr.rotor] = make_path(name, replace(spec, rotor=pr.rotor or spec.rotor))
    return out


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
        Path names; :data:`~quadftc_pyomo.studies.bench.paths.FLOOR` must be among
        them for the agreement check.
    horizon : int, optional
        Overrides the horizon (horizon-scaling runs).
    rounds : int
        Timed replays per fast path.

    Returns
    -------
    dict
        ``path name -> Record``.
    """
    spec = PathSpec(params, with_horizon(settings, horizon), ipopt, kind)
    built = {name: build_paths(name, spec, problems) for name in paths}
    recs = {name: Record(name, kind, spec.horizon) for name in paths}

    def timed(name: str, r: int) -> None:
        rec = recs[name]
        rec.steps += problems
        rec.outcomes += replay(built[name], problems)
        rec.rounds += [r] * len(problems)

    for name in paths:
        replay(built[name], problems[:WARMUP])  # warm-up, untimed
    for name in paths:
        if name in SINGLE_ROUND:
            timed(name, 0)
    fast = [name for name in paths if name not in SINGLE_ROUND]
    for r in range(max(1, rounds)):
        k = r % len(fast) if fast else 0
        for name in fast[k:] + fast[:k]:
            timed(name, r)
    _agreement(recs, len(problems))
    return recs


def _agreement(recs: dict[str, Record], n: int) -> None:
    """Fill ``du``: |u(0) - u_floor(0)|_inf per outcome, NaN unless both were accepted."""
    floor = recs.get(FLOOR)
    for rec in recs.values():
        for k, out in enumerate(rec.outcomes):
            ref = floor.outcomes[k % n] if floor is not None else None
            ok = out.ok and ref is not None and ref.ok
            rec.du.append(float(np.max(np.abs(out.u - ref.u))) if ok else float("nan"))
