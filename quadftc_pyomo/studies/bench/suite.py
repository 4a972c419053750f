"""The whole benchmark: one closed loop, the replays of its problems, the report files.

Steps of :func:`run_benchmark`: run the scenario once in closed loop
(persistent path) and rebuild its NMPC problems (:mod:`.sequence`); replay
them with every path at the scenario's horizons and with the persistent,
sqp and rti paths and the floor at other horizons (:mod:`.replay`); profile
the persistent and the sqp paths (:mod:`.path_profile`); fly whole runs on
the persistent, sqp and rti paths for the loop's time split (:mod:`.loop_split`); write
``timings.csv``, ``timings_steps.csv``, ``timings.md`` (:mod:`.report`) and
two figures (:mod:`.plots`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import pandas as pd

from ...atomic import atomic_write_text
from ...errors import UserError
from ...physics.params import QuadParams
from ...spec.config import ControllerSettings
from . import plots
from . import report as rp
from .loop_split import loop_split
from .loop_split import markdown as loop_markdown
from .paths import FLOOR, PATH_NAMES
from .replay import ROUNDS, Record, run_sequence
from .sequence import KINDS, Problem, problems_from_log, split

HORIZONS = (5, 8, 10, 20, 40)
"""Horizons of the scaling runs (both NMPCs, :data:`HORIZON_PATHS`)."""

QUICK_STEPS = 6
"""Problems per NMPC in ``--quick`` mode (tests)."""

QUICK_HORIZONS = (5, 8)

HORIZON_PATHS = ("persistent", "sqp", "rti", FLOOR)
DOMPC_MISSING = "skipped: do-mpc is not installed (`pip install -e '.[bench]'`, or `make timings`)"


@dataclass(frozen=True)
class ClosedLoopRun:
    """The closed-loop run the problems come from."""

    controller: ControllerSettings
    log: pd.DataFrame
    sequences: dict[str, list[Problem]]

    def settings(self, kind: str):
        return self.controller.healthy if kind == "healthy" else self.controller.fault


def closed_loop_problems(scenario_path: str, params: QuadParams) -> ClosedLoopRun:
    """Run the scenario once (persistent path); its log and problem sequences."""
    from ...loop.simulation import Outcome, raise_if_interrupted, simulate
    from ...spec.scenario import load_scenario

    sc = load_scenario(scenario_path)
    sc = replace(sc, controller=replace(sc.controller, solver="persistent"))
    res = raise_if_interrupted(simulate(sc, params=params))
    if res.outcome is not Outcome.COMPLETED:
        raise UserError(f"closed-loop run of {scenario_path} did not complete: "
                        f"{res.outcome.message}")  # fmt: skip
    return ClosedLoopRun(sc.controller, res.log, split(problems_from_log(res.log, params)))


def _scenario_rows(run: ClosedLoopRun, seqs, paths, params, rounds, echo):
    """Rows of every path at the scenario horizons, in-loop rows, per-step records."""
    rows, in_loop, records = [], [], []
    for kind in KINDS:
        seq, N = seqs[kind], run.settings(kind).horizon
        if not seq:
            rows += [rp.skipped_row("scenario", p, kind, N, "no step in this mode")
                     for p in PATH_NAMES]  # fmt: skip
            continue
        echo(f"bench: {kind} sequence, {len(seq)} steps, paths {', '.join(paths)} ...")
        recs = run_sequence(seq, kind, run.settings(kind), paths, params,
                            run.controller.ipopt, rounds=rounds)  # fmt: skip
        kind_rows = []
        for p in PATH_NAMES:
            if p in recs:
                kind_rows.append(rp.stats_row("scenario", recs[p], recs[FLOOR]))
                records.append(recs[p])
            else:
                kind_rows.append(rp.skipped_row("scenario", p, kind, N, DOMPC_MISSING))
        rows += kind_rows
        replayed = next(r for r in kind_rows if r["path"] == "persistent")
        in_loop.append(rp.in_loop_row(run.log, kind, N, replayed))
    return rows + in_loop, records


def _horizon_rows(run: ClosedLoopRun, seqs, horizons, params, rounds, echo) -> list[dict]:
    rows = []
    for kind in KINDS:
        if not seqs[kind]:
            continue
        for N in horizons:
            echo(f"bench: horizon {N}, {kind} ...")
            recs = run_sequence(seqs[kind], kind, run.settings(kind), list(HORIZON_PATHS),
                                params, run.controller.ipopt, N, rounds=rounds)  # fmt: skip
            rows += [rp.stats_row("horizon", recs[p], recs[FLOOR]) for p in HORIZON_PATHS]
    return rows


def _write(out: str, df: pd.DataFrame, records: list[Record], md: str) -> dict[str, str]:
    """Write the five result files atomically; their paths by role."""
    os.makedirs(out, exist_ok=True)
    files = {role: os.path.join(out, name) for role, name in (
        ("csv", "timings.csv"), ("steps", "timings_steps.csv"), ("md", "timings.md"),
        ("per_step", "timings_per_step.png"), ("horizon", "timings_horizon.png"))}  # fmt: skip
    atomic_write_text(files["csv"], df.to_csv(index=False, float_format="%.6g"))
    steps = rp.steps_frame(records)
    atomic_write_text(files["steps"], steps.to_csv(index=False, float_format="%.6g"))
    atomic_write_text(files["md"], md)
    plots.plot_per_step(steps, files["per_step"])
    plots.plot_horizon(df, files["horizon"])
    return files


def run_benchmark(scenario_path: str, out: str, quick: bool = False,
                  echo: Callable[[str], object] = print) -> dict:  # fmt: skip
    """Run the whole benchmark and write its files into ``out``.

    Returns
    -------
    dict
        ``table`` (DataFrame of timings.csv), ``files`` (written paths).
    """
    from .dompc_nlp import dompc_version
    from .path_profile import profile_persistent, profile_sqp

    params = QuadParams()
    rounds = 1 if quick else ROUNDS
    t0 = time.perf_counter()
    echo(f"bench: closed-loop run of {scenario_path} ...")
    run = closed_loop_problems(scenario_path, params)
    seqs = {k: v[:QUICK_STEPS] for k, v in run.sequences.items()} if quick else run.sequences
    have_dompc = dompc_version() is not None
    paths = [p for p in PATH_NAMES if have_dompc or p != "do-mpc"]
    rows, records = _scenario_rows(run, seqs, paths, params, rounds, echo)
    rows += _horizon_rows(run, seqs, QUICK_HORIZONS if quick else HORIZONS, params, rounds,
                          echo)  # fmt: skip
    echo("bench: profiling the persistent and sqp paths ...")
    settings = {k: run.settings(k) for k in KINDS}
    profile = profile_persistent(seqs, settings, params, run.controller.ipopt, quick=quick)
    sqp_profile = profile_sqp(seqs, settings, params, run.controller.ipopt, quick=quick)
    df = rp.table(rows)
    extra = {
        "command": "python -m quadftc_pyomo bench --scenario "
                   f"{scenario_path} --out {out}" + (" --quick" if quick else ""),
        "scenario": scenario_path, "quick": quick, "rounds": rounds,
        "n_healthy": len(seqs["healthy"]), "n_fault": len(seqs["fault"]),
        "profile": profile, "sqp_profile": sqp_profile, "targets": rp.targets(df),
    }  # fmt: skip
    echo("bench: whole closed-loop runs on the persistent, sqp and rti paths ...")
    loop = loop_split(scenario_path, rounds=1 if quick else 3, duration=0.3 if quick else None)
    md = rp.markdown(df, rp.machine_info(), extra) + "\n" + loop_markdown(loop)
    files = _write(out, df, records, md)
    files["loop"] = os.path.join(out, "timings_loop.csv")
    atomic_write_text(files["loop"], loop.to_csv(index=False, float_format="%.6g"))
    echo(md)
    echo(f"bench: done in {time.perf_counter() - t0:.1f} s; wrote {', '.join(files.values())}")
    return {"table": df, "files": files}


def bench_cli(args) -> int:
    """Entry point of ``python -m quadftc_pyomo bench`` (``args.scenario/.out/.quick``)."""
    if not os.path.exists(args.scenario):
        raise UserError(f"scenario file not found: {args.scenario}")
    run_benchmark(args.scenario, args.out, quick=bool(args.quick))
    return 0
