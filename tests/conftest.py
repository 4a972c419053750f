"""Shared test fixtures: flights computed once per session, the CLI run in this process.

Time budget (docs/testing.md): the fast tier (``make test``) runs in about 2 minutes
on 2 cores. A test that needs a flight takes it from :func:`flights`, which flies each
distinct resolved scenario once per session; a test that needs a new long flight
belongs to the slow tier. The command line is run in this process through
:func:`run_cli`; a real interpreter is started only where the contract is about the
process itself (a signal from outside, the ``python -m`` entry point).

``--fresh-flights`` (set by ``make mutants``) flies every request anew: mutmut maps a
mutated function to the tests that ran it, so a flight shared between tests would be
charged to the first of them only (docs/testing.md).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def pytest_addoption(parser):
    parser.addoption("--fresh-flights", action="store_true",
                     help="fly every flight a test asks for anew (mutation testing)")  # fmt: skip


class Flights:
    """Closed-loop flights keyed by the resolved scenario, the duration and the solve path."""

    def __init__(self, fresh: bool):
        self.fresh = fresh
        self._done: dict[str, object] = {}
        self.flown = 0

    def get(self, scenario, duration: float | None = None, **kwargs):
        """``simulate(scenario, duration, **kwargs)``, once per distinct input."""
        from quadftc_pyomo.loop.simulation import simulate
        from quadftc_pyomo.spec.scenario import scenario_to_dict

        key = json.dumps([scenario_to_dict(scenario), duration, sorted(kwargs.items())],
                         sort_keys=True, default=repr)  # fmt: skip
        if self.fresh or key not in self._done:
            self.flown += 1
            self._done[key] = simulate(scenario, duration=duration, **kwargs)
        return self._done[key]


@pytest.fixture(scope="session")
def _session_flights(request):
    return Flights(fresh=request.config.getoption("--fresh-flights"))


@pytest.fixture
def flights(_session_flights):
    """The session's :class:`Flights` (results are shared: do not mutate them)."""
    return _session_flights


@dataclass
class CliResult:
    """What a command printed and returned, as from :func:`subprocess.run`."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args) -> CliResult:
    """``python -m quadftc_pyomo ARGS`` in this process: exit code and printed text."""
    from quadftc_pyomo.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([os.fspath(a) for a in args])
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
    return CliResult(int(code), out.getvalue(), err.getvalue())


@contextlib.contextmanager
def tmpfs(path: Path, options: str):
    """A tmpfs mounted at ``path`` for the block (root only; the test is skipped otherwise)."""
    path.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs",
                                           str(path)], capture_output=True).returncode != 0:
        pytest.skip(f"cannot mount a tmpfs ({options}) here")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """With ``QUADFTC_NO_SKIP=1`` (CI) a skipped test fails: every path must run there."""
    outcome = yield
    report = outcome.get_result()
    no_skip = os.environ.get("QUADFTC_NO_SKIP") == "1"
    if no_skip and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped where no skip is allowed (QUADFTC_NO_SKIP=1): {report.longrepr}"
