"""A run's output folder is whole or clearly not (docs/outputs.md).

* Checked before simulating: the target is usable (not a file, not under a
  file, writable, not a non-empty folder of something else), the disk has
  room for the estimated logs, and no other run holds the folder's lock.
* Written into a fresh staging folder beside the target, data files first
  (``log.csv``, ``fdi.csv``, ``config.yaml``, ``manifest.json``,
  ``summary.json``), figures after (a figure that fails is a warning); then
  moved into place in one rename, replacing a previous run of this package
  as a whole.
* A run that did not complete never replaces a completed one unless
  ``force``: its partial results go to ``<out>.<outcome>`` instead, beside it.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
from pathlib import Path

from ..errors import UserError

RUN_MARKER = "manifest.json"
"""File whose ``quadftc_pyomo`` key marks a folder as a run of this package."""

FIGURES_BYTES = 3_000_000
"""Room for the PNG figures of one run [bytes]."""

ROW_BYTES = {"log": 900, "fdi": 220}
"""Upper estimates of one CSV row of ``log.csv`` and ``fdi.csv`` [bytes]."""


class OutputError(UserError):
    """The output folder cannot be used (exit code 2)."""


def is_run_folder(path: Path) -> bool:
    """True if ``path`` is a folder written by this package."""
    try:
        manifest = json.loads((path / RUN_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(manifest, dict) and "quadftc_pyomo" in manifest


def completed_run(path: Path) -> bool:
    """True if ``path`` holds a run whose summary says it completed."""
    try:
        summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and summary.get("outcome") == "completed"


def estimate_bytes(duration: float, attitude_hz: float, fdi_hz: float) -> int:
    """Disk a run's files need at most [bytes]."""
    rows = duration * attitude_hz * ROW_BYTES["log"] + duration * fdi_hz * ROW_BYTES["fdi"]
    return int(rows) + FIGURES_BYTES


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


class RunFolder:
    """The output folder of one run: checked, locked and staged at creation.

    Parameters
    ----------
    out : path
        Where the run's results go.
    need_bytes : int
        Estimated size of the results (:func:`estimate_bytes`).
    force : bool
        Let a run that did not complete replace a completed one.

    Raises
    ------
    OutputError
        If the folder cannot be used; nothing has been simulated yet.
    """

    def __init__(self, out: str | os.PathLike, need_bytes: int, force: bool = False) -> None:
        text = os.fspath(out)
        if not text.strip():
            raise OutputError("--out must name a folder; got an empty string")
        self.out = Path(text).absolute()
        self.force = force
        self._check_target()
        parent = self.out.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the output folder's parent {parent}: "
                              f"{_why(exc)}") from None  # fmt: skip
        self._lock_fd = self._lock(parent / f".{self.out.name}.lock")
        try:
            self.staging = self._make_staging(parent)
            self._check_space(need_bytes)
        except BaseException:
            self.release()
            raise

    # ------------------------------------------------------------------ checks
    def _check_target(self) -> None:
        out = self.out
        for anc in out.parents:
            if anc.exists() and not anc.is_dir():
                raise OutputError(f"--out {out}: {anc} is a file, not a folder")
        if out.exists() or out.is_symlink():
            if not out.is_dir():
                raise OutputError(f"--out {out} exists and is not a folder")
            if any(out.iterdir()) and not is_run_folder(out):
                raise OutputError(f"--out {out} is a non-empty folder that is not a run of "
                                  "quadftc_pyomo; name an empty or new folder")  # fmt: skip

    @staticmethod
    def _lock(path: Path) -> int:
        return lock_file(path, f"another run is writing {path.parent / path.name[1:-5]} "
                               f"(lock {path}); wait for it or choose another --out")

    def _make_staging(self, parent: Path) -> Path:
        staging = parent / f".{self.out.name}.staging-{os.getpid()}"
        try:
            if staging.exists():
                shutil.rmtree(staging)
            staging.mkdir()
        except OSError as exc:
            raise OutputError(f"cannot write in {parent}: {_why(exc)}") from None
        return staging

    def _check_space(self, need: int) -> None:
        free = shutil.disk_usage(self.staging).free
        if free < need:
            raise OutputError(f"not enough free space for the results in {self.out.parent}: "
                              f"about {need / 1e6:.1f} MB needed, {free / 1e6:.1f} MB free")

    # ------------------------------------------------------------------ end
    def commit(self, outcome: str) -> Path:
        """Move the staged run into place; returns where it went."""
        dest = self.out
        if outcome != "completed" and not self.force and completed_run(self.out):
            dest = self.out.with_name(f"{self.out.name}.{outcome}")
            if dest.exists() and not is_run_folder(dest):
                raise OutputError(f"{dest} exists and is not a run of quadftc_pyomo; the "
                                  f"partial results stay in {self.staging}")  # fmt: skip
        if dest.exists() and any(dest.iterdir()) and not is_run_folder(dest):
            raise OutputError(f"{dest} was filled by something else during the run; it is left "
                              f"as it is and the results stay in {self.staging}")
        old = None
        if dest.exists():
            old = dest.with_name(f".{dest.name}.old-{os.getpid()}")
            os.replace(dest, old)
        os.replace(self.staging, dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return dest

    def release(self) -> None:
        """Drop the lock (the lock file stays; it is empty)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def discard(self) -> None:
        """Remove the staging folder (nothing was simulated)."""
        shutil.rmtree(self.staging, ignore_errors=True)


def lock_file(path: Path, busy: str, error: type[Exception] = OutputError) -> int:
    """Open ``path`` and hold an exclusive ``flock`` on it; the file descriptor.

    Raises ``error`` naming the folder if it cannot be written, or with ``busy`` if
    another process holds the lock (it is not waited for: the second run fails at once).
    """
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise error(f"cannot write in {path.parent}: {_why(exc)}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise error(busy) from None
    return fd


def is_disk_full(exc: OSError) -> bool:
    """True for 'no space left' and 'quota exceeded'."""
    return exc.errno in (errno.ENOSPC, errno.EDQUOT)
