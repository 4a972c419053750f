"""Solver-timing benchmark against the paper (``python -m quadftc_pyomo bench``).

One closed-loop run of a scenario gives the sequence of NMPC problems
(:mod:`.sequence`); the same problems are then solved, in one process, one
path after another (:mod:`.replay`), by the package's ``rebuild`` and
``persistent`` paths (:mod:`.paths`), by do-mpc (:mod:`.dompc_nlp`, optional)
and by the NLP written directly in CasADi (:mod:`.direct_casadi`, the floor),
all behind one interface (:class:`~.interface.SolvePath`). The loop's own NMPC
times are reported beside the replay's. Results: ``timings.csv``,
``timings.md``, ``timings_steps.csv`` (:mod:`.report`) and two figures
(:mod:`.plots`); the whole run: :mod:`.suite`. Method: docs/benchmark.md.
"""

from .suite import bench_cli, run_benchmark

__all__ = ["bench_cli", "run_benchmark"]
