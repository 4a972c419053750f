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

    A run stopped by a signal to its worker process (SIGTERM, SIGINT) is an error
    row naming the signal, as a worker killed outright is (docs/campaign.md): a
    case either has a row or the campaign says why.
    """
    from ...runner import run
    from ...spec.scenario import scenario_from_dict

    t0 = time.perf_counter()
    with _one_at_a_time:
        try:
            result = run(scenario_from_dict(scenario, source=source))
            row = metrics(result) if result.outcome.value != "interrupted" else _stopped(result)
        except Exception:
            row = failed(traceback.format_exc())
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    return row


def _stopped(result) -> dict:
    """The error row of a run that a signal to its worker process stopped."""
    try:
        name = signal.Signals(result.stop_signal).name
    except (TypeError, ValueError):
        name = str(result.stop_signal)
    return failed(f"the worker process was stopped by signal {name} while running this case "
                  f"({result.detail})")


def watch_parent(sentinel, exit_now=os._exit) -> threading.Thread:
    """Exit at once, quietly, when the parent process is gone (``sentinel`` becomes ready).

    An orphaned worker (its campaign was killed) would otherwise finish its case
    and fail to send the row. ``exit_now`` (tests) is called with exit code 0.
    """
    from multiprocessing.connection import wait

    def watch() -> None:
        wait([sentinel])
        exit_now(0)

    t = threading.Thread(target=watch, name="quadftc-parent-watch", daemon=True)
    t.start()
    return t


def serve(conn) -> None:
    """Receive a case, send its row, until told to stop or the parent's end of the pipe is gone."""
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        scenario, source = task
        row = run_case(scenario, source)
        try:
            conn.send(row)
        except (BrokenPipeError, EOFError, OSError):  # the campaign is gone: nobody to tell
            return


def pool_worker(conn) -> None:
    """Main loop of a local pool worker: receive a scenario, send its row, until told to stop.

    The worker leaves the terminal's process group, so Ctrl-C reaches only the
    campaign, which then stops its workers; it exits when the pipe closes, and at
    once, without a message, when its parent process is gone.
    """
    import multiprocessing as mp

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        os.setpgrp()
    except OSError:  # pragma: no cover - not allowed here: SIGINT stays ignored
        pass
    parent = mp.parent_process()
    if parent is not None:
        watch_parent(parent.sentinel)
    serve(conn)
