"""A small pool of long-lived worker processes that attributes a worker's death to its case.

Why not the standard pools: when one worker of a
``concurrent.futures.ProcessPoolExecutor`` dies, the pool is "broken" and
every case in flight fails with it; ``multiprocessing.Pool`` replaces a dead
worker but never returns the task it held, so the caller waits forever.

Here each worker (a ``spawn`` process running
:func:`~quadftc_pyomo.studies.campaign.worker.pool_worker`) has its own pipe and runs
one case at a time, so the parent always knows which case a worker holds.
The parent multiplexes the pipes and the workers' sentinels with
:func:`multiprocessing.connection.wait`: a row arrives on a pipe; a sentinel
that fires with no row means the worker died (killed, out of memory), which
becomes that one case's failure, and a fresh worker takes its place. A worker
stopped by any signal (SIGKILL, SIGTERM, SIGINT, ...) while it holds a case is
that case's error row: every case gets a row or the campaign says why. Workers
stay alive across cases, so each builds its NMPC models once.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import wait

from .metrics import failed
from .worker import pool_worker

POLL_S = 0.2
"""[s] longest wait between two checks for a stop signal or a case's timeout."""

_NOTHING = object()  # no message on a worker's pipe


@dataclass
class _Worker:
    proc: mp.Process
    conn: object
    task: tuple | None = None  # (case id, started at, task)
    dead: mp.Process | None = None  # the process this slot held before its last restart


def _died(proc: mp.Process) -> str:
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = str(-code)
        how = " (killed, or out of memory)" if name == "SIGKILL" else ""
        return f"the worker process died while running this case: signal {name}{how}"
    return f"the worker process died while running this case: exit code {code}"


class LocalPool:
    """``n`` worker processes; :meth:`run` feeds them cases and reports each row.

    Parameters
    ----------
    n : int
        Number of worker processes.
    timeout_s : float, optional
        A case running longer is stopped (its worker is killed and replaced) and
        recorded as failed.
    """

    def __init__(self, n: int, timeout_s: float | None = None) -> None:
        self.n = int(n)
        self.timeout_s = timeout_s
        self._ctx = mp.get_context("spawn")
        self.workers: list[_Worker] = []

    def _start(self) -> _Worker:
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=pool_worker, args=(child,), daemon=True,
                                 name="quadftc-campaign-worker")
        proc.start()
        child.close()
        return _Worker(proc, parent)

    def run(self, tasks: Iterable[tuple[str, dict, str]],
            on_row: Callable[[str, dict | None], None],
            on_start: Callable[[str, int], None] | None = None,
            stop: Callable[[], bool] = lambda: False) -> bool:  # fmt: skip
        """Run every ``(case id, scenario, source)``; ``on_row(id, row)`` as each finishes.

        ``row`` is always a row: a worker that dies or is stopped by a signal gives
        an error row. ``on_start(id, pid)`` is called when a case is handed to a
        worker. Returns False if ``stop()`` became true first (the cases in flight are
        abandoned, their workers killed). An exception of ``on_row`` (the store could
        not be written) stops the pool and propagates.
        """
        queue = deque(tasks)
        self.workers = [self._start() for _ in range(min(self.n, len(queue)))]
        try:
            while True:
                if stop():
                    return False
                for w in self.workers:
                    if w.task is None and queue:
                        self._hand(w, queue.popleft(), on_start)
                busy = [w for w in self.workers if w.task is not None]
                if not busy:
                    return True
                ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], POLL_S)
                for w in busy:
                    self._collect(w, ready, on_row)
        finally:
            self.close()

    def _hand(self, w: _Worker, task: tuple, on_start) -> None:
        """Give ``task`` to ``w``; a worker that died while idle is replaced first."""
        case_id, scenario, source = task
        for attempt in (0, 1):
            try:
                w.conn.send((scenario, source))
                break
            except (OSError, ValueError):  # its pipe is closed: the idle worker is gone
                if attempt:
                    raise
                w.proc.join(1.0)
                self._replace(w)
        w.task = (case_id, time.monotonic(), task)
        if on_start is not None:
            on_start(case_id, w.proc.pid)

    def _collect(self, w: _Worker, ready: list, on_row) -> None:
        """Take ``w``'s row if it sent one; record its death or its timeout otherwise."""
        case_id, started, _ = w.task
        if w.conn in ready or w.proc.sentinel in ready:
            row = _NOTHING
            try:
                if w.conn.poll():
                    row = w.conn.recv()
            except (EOFError, OSError):
                row = _NOTHING
            if row is not _NOTHING:
                w.task = None
                if not isinstance(row, dict):
                    row = failed(f"the worker sent no row for this case (got {type(row).__name__})")
                on_row(case_id, row)  # outside the try: a store error stops the campaign
                return
            if w.proc.sentinel in ready or not w.proc.is_alive():
                w.proc.join(1.0)
                self._replace(w)
                on_row(case_id, failed(_died(w.dead)))  # any signal: an error row
            return
        if self.timeout_s is not None and time.monotonic() - started > self.timeout_s:
            w.proc.kill()
            w.proc.join(5.0)
            self._replace(w)
            on_row(case_id, failed(f"the case ran longer than timeout_s = {self.timeout_s:g} s "
                                   "and was stopped"))  # fmt: skip

    def _replace(self, w: _Worker) -> None:
        """A fresh worker in ``w``'s place (``w.dead`` keeps the old process for messages)."""
        w.conn.close()
        fresh = self._start()
        w.dead, w.proc, w.conn, w.task = w.proc, fresh.proc, fresh.conn, None

    def close(self) -> None:
        """Stop every worker: idle ones are told to exit, busy ones are killed."""
        for w in self.workers:
            try:
                if w.task is None:
                    w.conn.send(None)
                else:
                    w.proc.kill()
            except (OSError, ValueError):
                pass
        for w in self.workers:
            w.proc.join(5.0)
            if w.proc.is_alive():
                w.proc.kill()
                w.proc.join(1.0)
            w.conn.close()
        self.workers = []
