"""Running one case, in whatever process executes it (local pool worker or Dask worker).

A worker process runs many cases one after the other; the NMPC solvers are
cached per process (:mod:`quadftc_pyomo.control.nmpc.cache`), so each distinct model
is built once per worker, and a run gives the same numbers with or without
the cache. :func:`run_case` runs one case through
:func:`quadftc_pyomo.runner.run`, the same path as ``python -m quadftc_pyomo run``.
"""

from __future__ import annotations

import os
import signal
import threading
import time
import traceback

from .metrics import failed, metrics

_one_at_a_time = threading.Lock()  # a Dask worker with several threads: the cache is per process


def run_case(scenario: dict, source: str = "<campaign case>") -> dict:
    """Run one resolved scenario; the metric columns of its row (never raises an Exception).

    Returns ``None`` for a case interrupted by SIGINT or SIGTERM: an interrupted
    case is not a finished case (docs/outputs.md, Campaigns).
    """
    from ...runner import run
    from ...spec.scenario import scenario_from_dict

    t0 = time.perf_counter()
    with _one_at_a_time:
        try:
            result = run(scenario_from_dict(scenario, source=source))
            row = metrics(result)
        except Exception:
            row = failed(traceback.format_exc())
            result = None
    if result is not None and result.outcome.value == "interrupted":
        return None
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    return row


def pool_worker(conn) -> None:
    """Main loop of a local pool worker: receive a scenario, send its row, until told to stop.

    The worker leaves the terminal's process group, so Ctrl-C reaches only the
    campaign, which then stops its workers; it exits when the pipe closes.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        os.setpgrp()
    except OSError:  # pragma: no cover - not allowed here: SIGINT stays ignored
        pass
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        scenario, source = task
        conn.send(run_case(scenario, source))
