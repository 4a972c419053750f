"""Solver-timing benchmark against the paper (``python -m quadftc_pyomo bench``).

One closed-loop run of a scenario gives the sequence of NMPC problems
(:mod:`.sequence`); the same problems are then solved, in one process, one
path after another (:mod:`.runner`), by the package's ``rebuild`` and
``persistent`` paths, by do-mpc (:mod:`.dompc_nlp`, optional) and by the NLP
written directly in CasADi (:mod:`.direct_casadi`, the floor). Results:
``timings.csv``, ``timings.md``, ``timings_steps.csv`` and two figures
(:mod:`.report`). Method: docs/benchmark.md.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

from ..atomic import atomic_write_text
from ..errors import UserError
from ..params import QuadParams
from . import report as rp
from .runner import FLOOR, ROUNDS, run_sequence
from .sequence import KINDS, problems_from_log, split

HORIZONS = (5, 8, 10, 20, 40)
"""Horizons of the scaling runs (both NMPCs, persistent and direct CasADi)."""

QUICK_STEPS = 6
"""Problems per NMPC in ``--quick`` mode (tests)."""

QUICK_HORIZONS = (5, 8)

SCENARIO_PATHS = ("rebuild", "persistent", "do-mpc", FLOOR)
HORIZON_PATHS = ("persistent", FLOOR)
DOMPC_MISSING = "skipped: do-mpc is not installed (`pip install -e '.[bench]'`, or `make timings`)"


def closed_loop_problems(scenario_path: str, params: QuadParams):
    """Run the scenario once (persistent path) and return its problem sequences."""
    from ..scenario import load_scenario
    from ..simulation import Outcome, simulate

    sc = load_scenario(scenario_path)
    sc = replace(sc, controller=replace(sc.controller, solver="persistent"))
    res = simulate(sc, params=params)
    if res.outcome is not Outcome.COMPLETED:
        raise UserError(f"closed-loop run of {scenario_path} did not complete: "
                        f"{res.outcome.message}")  # fmt: skip
    return sc, split(problems_from_log(res.log, params))


def run_benchmark(scenario_path: str, out: str, quick: bool = False, echo=print) -> dict:
    """Run the whole benchmark and write its files into ``out``.

    Returns
    -------
    dict
        ``table`` (DataFrame of timings.csv), ``files`` (written paths).
    """
    from .dompc_nlp import dompc_version
    from .profile import profile_persistent

    params = QuadParams()
    rounds = 1 if quick else ROUNDS
    t0 = time.perf_counter()
    echo(f"bench: closed-loop run of {scenario_path} ...")
    sc, seqs = closed_loop_problems(scenario_path, params)
    if quick:
        seqs = {k: v[:QUICK_STEPS] for k, v in seqs.items()}
    ipopt = sc.controller.ipopt
    settings = {"healthy": sc.controller.healthy, "fault": sc.controller.fault}
    have_dompc = dompc_version() is not None
    paths = [p for p in SCENARIO_PATHS if have_dompc or p != "do-mpc"]

    rows, step_records = [], []
    for kind in KINDS:
        seq = seqs[kind]
        N = int(settings[kind].horizon)
        if not seq:
            for p in SCENARIO_PATHS:
                rows.append(rp.skipped_row("scenario", p, kind, N, "no step in this mode"))
            continue
        echo(f"bench: {kind} sequence, {len(seq)} steps, paths {', '.join(paths)} ...")
        recs = run_sequence(seq, kind, settings[kind], paths, params, ipopt, rounds=rounds)
        for p in SCENARIO_PATHS:
            if p in recs:
                rows.append(rp.stats_row("scenario", recs[p], recs[FLOOR]))
                step_records.append(recs[p])
            else:
                rows.append(rp.skipped_row("scenario", p, kind, N, DOMPC_MISSING))
    for kind in KINDS:
        seq = seqs[kind]
        if not seq:
            continue
        for N in QUICK_HORIZONS if quick else HORIZONS:
            echo(f"bench: horizon {N}, {kind} ...")
            recs = run_sequence(seq, kind, settings[kind], list(HORIZON_PATHS), params, ipopt, N,
                                rounds=rounds)
            for p in HORIZON_PATHS:
                rows.append(rp.stats_row("horizon", recs[p], recs[FLOOR]))

    echo("bench: profiling the persistent path ...")
    profile = profile_persistent(seqs, settings, params, ipopt, quick=quick)
    df = rp.table(rows)
    info = rp.machine_info()
    extra = {
        "command": "python -m quadftc_pyomo bench --scenario "
                   f"{scenario_path} --out {out}" + (" --quick" if quick else ""),
        "scenario": scenario_path, "quick": quick, "rounds": rounds,
        "n_healthy": len(seqs["healthy"]), "n_fault": len(seqs["fault"]),
        "profile": profile, "targets": rp.targets(df),
    }  # fmt: skip
    os.makedirs(out, exist_ok=True)
    files = {
        "csv": os.path.join(out, "timings.csv"),
        "steps": os.path.join(out, "timings_steps.csv"),
        "md": os.path.join(out, "timings.md"),
        "per_step": os.path.join(out, "timings_per_step.png"),
        "horizon": os.path.join(out, "timings_horizon.png"),
    }
    atomic_write_text(files["csv"], df.to_csv(index=False, float_format="%.6g"))
    steps = rp.steps_frame(step_records)
    atomic_write_text(files["steps"], steps.to_csv(index=False, float_format="%.6g"))
    md = rp.markdown(df, info, extra)
    atomic_write_text(files["md"], md)
    rp.plot_per_step(steps, files["per_step"])
    rp.plot_horizon(df, files["horizon"])
    echo(md)
    echo(f"bench: done in {time.perf_counter() - t0:.1f} s; wrote {', '.join(files.values())}")
    return {"table": df, "files": files}


def bench_cli(args) -> int:
    """Entry point of ``python -m quadftc_pyomo bench`` (``args.scenario/.out/.quick``)."""
    if not os.path.exists(args.scenario):
        raise UserError(f"scenario file not found: {args.scenario}")
    run_benchmark(args.scenario, args.out, quick=bool(args.quick))
    return 0
