"""The same cases on an existing Dask distributed cluster (``--scheduler tcp://host:port``).

Needs the optional extra ``pip install 'quadftc-pyomo[dask]'`` here and the
package installed on every worker. Each case is one task running
:func:`~quadftc_pyomo.studies.campaign.worker.run_case`; Dask workers are long-lived
processes, so each builds its NMPC models once. A worker thread runs one case
at a time (the solver cache is per process): start workers with
``--nthreads 1`` and as many processes as cores. A task whose worker dies is
retried by the scheduler on another worker up to its ``allowed-failures``
(default 3); after that the case is a row with the scheduler's error.
"""

from __future__ import annotations

import socket
import sys
import time
from collections.abc import Callable, Iterable

from ...errors import UserError
from .metrics import failed
from .worker import run_case

CONNECT_TIMEOUT_S = 5.0
"""[s] to reach the scheduler before giving up with a message."""

POLL_S = 0.2
"""[s] longest wait between two checks for a stop signal."""


def scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of ``tcp://host:port`` (or ``host:port``); UserError naming the option."""
    from urllib.parse import urlsplit

    text = str(address).strip()
    bad = (f"--scheduler must be a Dask scheduler address such as tcp://host:8786; got "
           f"{text!r}")
    if not text or len(text) > 300 or any(c.isspace() for c in text):
        raise UserError(bad)
    try:  # urlsplit itself refuses some addresses ("tcp://[::1:8786": not IPv6)
        parts = urlsplit(text if "://" in text else f"tcp://{text}")
        port = parts.port
    except ValueError:
        raise UserError(bad) from None
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None:
        raise UserError(bad)
    return parts.hostname, port


def _collect_quietly() -> None:
    """Collect garbage with the 'Exception ignored' messages of ``__del__`` silenced."""
    import gc

    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = hook


def _task(scenario: dict, source: str) -> dict | None:
    return run_case(scenario, source)


class DaskExecutor:
    """Runs cases on the Dask scheduler at ``address``.

    Raises
    ------
    UserError
        If ``dask[distributed]`` is not installed or the scheduler cannot be
        reached within :data:`CONNECT_TIMEOUT_S`.
    """

    def __init__(self, address: str) -> None:
        host, port = scheduler_address(address)
        try:
            from distributed import Client
        except ImportError:
            raise UserError("--scheduler needs Dask: pip install 'quadftc-pyomo[dask]' "
                            "(dask[distributed])") from None
        try:  # first a plain TCP connection: a failed Client prints a traceback when collected
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
        except OSError as exc:
            raise UserError(f"--scheduler {address}: cannot reach the Dask scheduler within "
                            f"{CONNECT_TIMEOUT_S:g} s ({exc.strerror or exc})") from None
        why = None
        try:
            self.client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s",
                                 set_as_default=False)  # fmt: skip
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if why is not None:
            _collect_quietly()  # the half-made Client, outside the except: no traceback left
            raise UserError(f"--scheduler {address}: cannot reach the Dask scheduler "
                            f"within {CONNECT_TIMEOUT_S:g} s ({why})")

    def run(self, tasks: Iterable[tuple[str, dict, str]],
            on_row: Callable[[str, dict | None], None],
            on_start: Callable[[str, int], None] | None = None,
            stop: Callable[[], bool] = lambda: False) -> bool:  # fmt: skip
        """As :meth:`~quadftc_pyomo.studies.campaign.pool.LocalPool.run` (``on_start`` is not
        called)."""
        pending = {}
        try:
            for case_id, scenario, source in tasks:
                fut = self.client.submit(_task, scenario, source, pure=False)
                pending[fut] = case_id
            while pending:
                if stop():
                    return False
                done = [f for f in pending if f.done()]
                if not done:
                    time.sleep(POLL_S)
                for fut in done:
                    case_id = pending.pop(fut)
                    try:
                        row = fut.result()
                    except Exception as exc:  # a worker that died too often, a lost task
                        row = failed(f"{type(exc).__name__}: {exc}")
                    on_row(case_id, row)
            return True
        finally:
            for fut in pending:
                fut.cancel()
            self.close()

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster itself stays up)."""
        self.client.close()
