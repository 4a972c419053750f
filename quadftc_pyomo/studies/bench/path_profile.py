"""Where the ``persistent`` and the ``sqp``/``rti`` paths spend their time (``timings.md``).

Three views of the same replay (:func:`~quadftc_pyomo.studies.bench.replay.replay`)
of the problem sequences:

* the path's own split (:class:`~quadftc_pyomo.control.nmpc.solvers.SolveTiming`):
  update (parameters, shifted warm start), solve (the ``nlpsol`` call), load
  (solution read back and feasibility check);
* IPOPT's fixed cost per call, measured on the direct-CasADi NLP by solving
  again from its own optimum
  (:meth:`~quadftc_pyomo.studies.bench.direct_casadi.DirectNMPC.resolve_at_optimum`,
  0 iterations), and the cost per iteration;
* ``cProfile``: the Python functions with the largest own time.

For ``sqp`` and ``rti``, :func:`profile_sqp` splits a step into the QP
solver, the derivative evaluations, the line search and the rest, from
``sqpmethod``'s own statistics.
"""

from __future__ import annotations

import cProfile
import io
import pstats

import numpy as np

from ...atomic import REPO_ROOT
from ...physics.params import QuadParams
from ...spec.config import IpoptSettings, NMPCSettings
from .interface import PathSpec, StepOutcome
from .paths import FLOOR
from .replay import build_paths, replay
from .sequence import Problem

PROFILE_STEPS = 150
"""Problems per NMPC replayed for the profile (the sequence is cut there)."""

QUICK_PROFILE_STEPS = 10
"""The same in ``--quick`` mode."""


def fixed_cost_ms(spec: PathSpec, problems: list[Problem], repeats: int = 30) -> float:
    """Median time of the floor's IPOPT call from its own optimum [ms].

    The first problem of ``problems`` is solved cold, then solved again
    ``repeats`` times from its optimum (0 iterations).
    """
    floor = build_paths(FLOOR, spec, problems[:1])[problems[0].rotor]
    floor.reset()
    floor.solve(problems[0])
    return float(np.median([floor.resolve_at_optimum().solve_ms for _ in range(repeats)]))


def _profiled(paths: dict, seq: list[Problem]) -> str:
    """cProfile of one replay: the rows of the 8 functions with the largest own time."""
    prof = cProfile.Profile()
    prof.enable()
    replay(paths, seq)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(8)
    body = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next((i for i, ln in enumerate(body) if ln.lstrip().startswith("ncalls")), 0)
    return "\n".join(ln.replace(f"{REPO_ROOT}/", "") for ln in body[start : start + 9])


def _split_row(kind: str, outs: list[StepOutcome], fixed_ms: float) -> str:
    """One table row: mean split of a timed replay, fixed cost, cost per iteration."""
    mean = {a: np.mean([getattr(o, a) for o in outs])
            for a in ("update_ms", "solve_ms", "load_ms", "total_ms", "iterations")}  # fmt: skip
    it = mean["iterations"]
    per_it = (mean["solve_ms"] - fixed_ms) / it if it > 0 else float("nan")
    return (f"| {kind} | {len(outs)} | {mean['update_ms']:.3f} | {mean['solve_ms']:.3f} | "
            f"{mean['load_ms']:.3f} | {mean['total_ms']:.3f} | {it:.2f} | {fixed_ms:.3f} | "
            f"{per_it:.3f} |")  # fmt: skip


def profile_persistent(
    seqs: dict[str, list[Problem]],
    settings: dict[str, NMPCSettings],
    params: QuadParams,
    ipopt: IpoptSettings,
    quick: bool = False,
) -> str:
    """Markdown text of the profile of the persistent path on ``seqs``."""
    lines = ["| NMPC | steps | update | solve (nlpsol call) | load | total | mean iter | "
             "IPOPT fixed cost (0 iter) | per iteration |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    prof_text = ""
    for kind, seq in seqs.items():
        seq = seq[: QUICK_PROFILE_STEPS if quick else PROFILE_STEPS]
        if not seq:
            continue
        spec = PathSpec(params, settings[kind], ipopt, kind)
        paths = build_paths("persistent", spec, seq)
        replay(paths, seq)  # touch every code path once
        if kind == "healthy":
            prof_text = _profiled(paths, seq)
        outs = replay(paths, seq)  # timed without the profiler
        lines.append(_split_row(kind, outs, fixed_cost_ms(spec, seq)))
    lines += ["", "Times in ms, mean per step. 'per iteration' = (solve - fixed cost) / "
              "iterations. cProfile of the healthy replay, own time per function (the IPOPT "
              "call through `Function.buffer()` is C code and counts in the caller's own "
              "time):", "", "```", prof_text, "```"]  # fmt: skip
    return "\n".join(lines)


SQP_PARTS = (("QP", ("QP",)), ("derivatives", ("nlp_jac_fg", "nlp_hess_l")),
             ("line search", ("linesearch",)))  # fmt: skip
"""Parts of an ``sqpmethod`` call read from its statistics (``t_wall_*`` keys)."""


def _sqp_split_row(name: str, kind: str, paths: dict, outs: list[StepOutcome]) -> str:
    """Mean time per step of each part of :data:`SQP_PARTS`, from the solvers' own stats."""
    stats = [st for p in paths.values() for st in p.solver.call_stats()]
    n = len(outs)
    parts = {label: 1e3 * sum(st[f"t_wall_{k}"] for st in stats for k in keys) / n
             for label, keys in SQP_PARTS}  # fmt: skip
    total = np.mean([o.total_ms for o in outs])
    rest = total - sum(parts.values())
    n_qp = sum(st["n_call_QP"] for st in stats) / n
    cells = [f"{parts[label]:.3f} ({100 * parts[label] / total:.0f} %)" for label, _ in SQP_PARTS]
    return (f"| {name} | {kind} | {n} | {total:.3f} | " + " | ".join(cells)
            + f" | {rest:.3f} ({100 * rest / total:.0f} %) | {n_qp:.2f} |")


def profile_sqp(
    seqs: dict[str, list[Problem]],
    settings: dict[str, NMPCSettings],
    params: QuadParams,
    ipopt: IpoptSettings,
    quick: bool = False,
) -> str:
    """Markdown text: where the ``sqp`` and ``rti`` paths spend a step, from sqpmethod's stats.

    Each path is built afresh and replays the cut sequence once, so its
    accumulated statistics (:meth:`~quadftc_pyomo.control.nmpc.solvers.CompiledSolver.call_stats`)
    are those of that replay.
    """
    lines = ["| path | NMPC | steps | total | QP (qrqp) | derivatives (Jacobian, Hessian) | "
             "line search | rest (sqpmethod, Python, checks) | QPs per step |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("sqp", "rti"):
        for kind, seq in seqs.items():
            seq = seq[: QUICK_PROFILE_STEPS if quick else PROFILE_STEPS]
            if seq:
                paths = build_paths(name, PathSpec(params, settings[kind], ipopt, kind), seq)
                lines.append(_sqp_split_row(name, kind, paths, replay(paths, seq)))
    return "\n".join(lines + ["", "Times in ms, mean per step (the first call of each solver "
                              "included), shares of the total step."])  # fmt: skip
