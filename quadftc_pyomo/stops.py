"""Ctrl-C and SIGTERM during a run: honoured at the next step, never taken for a solver failure.

Python runs signal handlers only between C calls, and most of a run is spent
inside IPOPT. CasADi checks for pending Python signals inside its IPOPT
callbacks; when the handler raises there, CasADi swallows the exception and
makes IPOPT return early (``NonIpopt_Exception_Thrown`` or
``User_Requested_Stop``). Python's default Ctrl-C handler therefore lost the
interrupt: the run took the early return for a failed solve and flew on.

:class:`StopGuard` installs handlers for SIGINT and SIGTERM that record the
signal and, while the run steps (between :func:`arm` and :func:`disarm`),
raise :class:`StopRequested` on the first one. Raised inside a solve, it only
cuts the solve short; every solve is therefore followed by :func:`check`,
which raises again from Python, where it ends the run. Signals after the
first, and any signal once the run has stopped stepping (its results are
being computed and written), are recorded and never raised, so they cannot
break a write half way.
"""

from __future__ import annotations

import os
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
"""Exit code of a run stopped by each signal (128 + signal number, the shell's convention)."""


class StopRequested(BaseException):  # noqa: N818 -- like KeyboardInterrupt, not an error
    """A stop signal arrived. A BaseException, so that ``except Exception`` never eats it."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    def __reduce__(self):  # picklable: a worker process's stop reaches its parent
        return (StopRequested, (self.signum,))


def exits_on_stop(main):
    """Decorate the ``main`` of a command that makes many runs: a stop signal (or Ctrl-C)
    ends it with one line and exit code 130 (SIGINT) or 143 (SIGTERM), no traceback."""
    import functools
    import sys

    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        try:
            return main(*args, **kwargs)
        except (StopRequested, KeyboardInterrupt) as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
            print(f"interrupted by {signal.Signals(signum).name}; finished runs are kept",
                  file=sys.stderr)
            return EXIT_CODES.get(signum, 130)

    return wrapper


_pending: list[int] = []  # signals received in the current guard, in order
_armed = [False]  # raise on the first signal (set while a run steps)
_acted = [False]  # a StopRequested was raised for the signals received


def _handler(signum, frame) -> None:
    _pending.append(signum)
    if _armed[0] and len(_pending) == 1:  # only the first: the run is already stopping
        _acted[0] = True
        raise StopRequested(signum)


def requested() -> int | None:
    """The first stop signal received in this guard, or None."""
    return _pending[0] if _pending else None


def check() -> None:
    """Raise :class:`StopRequested` if a stop signal has arrived (call after each solve)."""
    if _pending and _armed[0]:
        _acted[0] = True
        raise StopRequested(_pending[0])


def arm() -> None:
    """From now on the first signal raises; raise at once if one came before (model building)."""
    _armed[0] = True
    check()


def disarm() -> None:
    """From now on signals are only recorded (the run is over: its results are being made)."""
    _armed[0] = False


class StopGuard:
    """Context manager: SIGINT and SIGTERM stop the run instead of killing or being lost.

    Guards nest: only the outermost installs the handlers and forgets the
    signals received when it is left, so a runner can guard the simulation and
    the writing of its results as one. Outside the main thread (where handlers
    cannot be installed) it does nothing and the default behaviour stays.
    """

    _depth = 0
    _saved: dict[int, object] = {}

    def __enter__(self) -> StopGuard:
        cls = StopGuard
        if cls._depth == 0:
            _pending.clear()
            _armed[0] = _acted[0] = False
            if threading.current_thread() is threading.main_thread():
                cls._saved = {sig: signal.signal(sig, _handler) for sig in SIGNALS}
        cls._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        cls = StopGuard
        cls._depth -= 1
        if cls._depth == 0:
            for sig, old in cls._saved.items():
                signal.signal(sig, old)
            unacted = _pending[0] if _pending and not _acted[0] else None
            cls._saved = {}
            _armed[0] = _acted[0] = False
            _pending.clear()
            if unacted is not None:  # came after the run, while its results were made:
                os.kill(os.getpid(), unacted)  # honour it now, with the caller's handler

    @property
    def signum(self) -> int | None:
        """The first stop signal received, or None."""
        return requested()

    def consume(self) -> int | None:
        """The first stop signal received, taken as handled by the caller: it is not
        re-delivered when the guard is left (the caller reports it and exits)."""
        if _pending:
            _acted[0] = True
        return requested()


def startup_handlers() -> None:
    """SIGTERM raises :class:`StopRequested` from now on (the command line's start-up), as
    SIGINT raises KeyboardInterrupt: a stop before any run is one line, not a silent death."""

    def stop(signum, frame):
        raise StopRequested(signum)

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, stop)
