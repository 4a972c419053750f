"""Run a mutant's tests in this process with the mutant planted.

The tests run in a nested pytest session (``pytest.main``): fixtures, session flights
included, are made anew under the mutant, while the imported modules are the ones the
mutant was planted in. A mutant counts as killed when at least one of its tests fails
(not errors in collection) and its probe shows that the changed code ran.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from .planting import Mutant, planted

ROOT = Path(__file__).resolve().parents[2]


@dataclass(eq=False)  # hashable: pluggy keeps plugins in sets
class _Recorder:
    failed: list[str] = field(default_factory=list)
    passed: int = 0
    errors: list[str] = field(default_factory=list)

    def pytest_runtest_logreport(self, report):
        # an xfail test that passed: strict, it is reported failed (with no wasxfail)
        if hasattr(report, "wasxfail") or (report.failed and "xfail" in report.keywords):
            self.errors.append(f"{report.nodeid} (xpass)")
        elif report.failed and report.when == "call":
            self.failed.append(report.nodeid)
        elif report.failed:
            self.errors.append(f"{report.nodeid} ({report.when})")
        elif report.passed and report.when == "call":
            self.passed += 1

    def pytest_collectreport(self, report):
        if report.failed:
            self.errors.append(f"collection of {report.nodeid}")


@dataclass(frozen=True)
class KillResult:
    """What the mutant's tests did: exit code, failing tests, probe count."""

    name: str
    exit_code: int
    failed: tuple[str, ...]
    errors: tuple[str, ...]
    probe: int

    @property
    def killed(self) -> bool:
        return self.exit_code == 1 and bool(self.failed) and not self.errors and self.probe > 0

    def explain(self) -> str:
        if self.probe == 0:
            return f"{self.name}: planted but never ran (probe 0), exit {self.exit_code}"
        if self.errors:
            return f"{self.name}: errors, not failures: {list(self.errors)[:3]}"
        if not self.failed:
            return f"{self.name}: survived (exit {self.exit_code}, probe {self.probe})"
        return f"{self.name}: killed by {self.failed[0]} (probe {self.probe})"


def run_tests(tests, *, first_failure: bool = True) -> tuple[int, _Recorder]:
    """Run pytest node ids in this process; (exit code, recorder)."""
    rec = _Recorder()
    args = ["-q", "-p", "no:cacheprovider", "--no-header", "-o", "addopts=", "-m", "not slow",
            "-W", "ignore::DeprecationWarning", "--tb=no", "-p", "no:randomly",
            "--rootdir", str(ROOT)]  # fmt: skip
    if first_failure:
        args.append("-x")
    cwd, no_skip = os.getcwd(), os.environ.pop("QUADFTC_NO_SKIP", None)
    os.chdir(ROOT)  # a skip inside is a skip, not a failure (a kill must be a failure)
    try:
        code = pytest.main([*args, *tests], plugins=[rec])
    finally:
        os.chdir(cwd)
        if no_skip is not None:
            os.environ["QUADFTC_NO_SKIP"] = no_skip
    return int(code), rec


def kill(mutant: Mutant) -> KillResult:
    """Plant ``mutant``, run its tests here, take it out again."""
    with planted(mutant) as probe:
        code, rec = run_tests(mutant.tests)
    return KillResult(mutant.name, code, tuple(rec.failed), tuple(rec.errors), probe.count)
