"""The results store of a campaign: one JSON line per finished case, appended as it finishes.

``<out>/rows.jsonl`` (``pandas.read_json(path, lines=True)`` reads it) holds
one strict-JSON object per line; each line is written with a single
``write`` and ``fsync``\\ ed, so an interrupted campaign loses only the cases
in flight. A line cut short by a hard kill is dropped when the store is
opened again (that case is then redone). A crashed case is a row with its
error, so it counts as finished; an interrupted case has no row. The store
is locked (``flock`` on ``<out>/.lock``) while a campaign writes it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

from ...atomic import finite_json, json_default
from ...errors import UserError
from ...outputs.run_folder import lock_file

ROWS = "rows.jsonl"
STORE_VERSION = 1
"""Version of the row columns (docs/campaign.md); written in ``campaign.json``."""


class Store:
    """The rows of one campaign folder, opened for appending.

    Parameters
    ----------
    out : path
        The campaign's output folder (created if missing).

    Raises
    ------
    UserError
        If the folder cannot be used or another campaign is writing it.
    """

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = Path(out)
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"--out {self.out}: cannot write there: {exc.strerror or exc}") \
                from None
        self._lock = lock_file(self.out / ".lock", f"--out {self.out}: another campaign is "
                               "writing this folder; wait for it or choose another --out",
                               UserError)  # fmt: skip
        self.path = self.out / ROWS
        self.rows = self._repair()
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def _repair(self) -> list[dict]:
        """The complete rows; a last line cut short by a hard kill is cut off the file."""
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        rows, good = [], 0
        for line in data.splitlines(keepends=True):
            try:
                row = json.loads(line)
            except ValueError:
                break
            if not line.endswith(b"\n") or not isinstance(row, dict):
                break
            rows.append(row)
            good += len(line)
        if good < len(data):
            os.truncate(self.path, good)
        return rows

    def finished(self) -> set[str]:
        """Hashes of the cases with a row (crashed cases included, interrupted ones not)."""
        return {r["hash"] for r in self.rows if "hash" in r}

    def append(self, row: dict) -> None:
        """Write one row durably (one ``write``, then ``fsync``)."""
        clean, _ = finite_json(row)
        line = json.dumps(clean, default=json_default, allow_nan=False) + "\n"
        os.write(self._fd, line.encode())
        os.fsync(self._fd)
        self.rows.append(clean)

    def frame(self) -> pd.DataFrame:
        """The rows as a DataFrame, the last row of a hash kept (one row per case)."""
        return rows_frame(self.rows)

    def close(self) -> None:
        for fd in (self._fd, self._lock):
            try:
                os.close(fd)
            except OSError:
                pass


def rows_frame(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame in case order, one per hash (the last written wins)."""
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    df = df.drop_duplicates("hash", keep="last")
    return df.sort_values("index", kind="stable").reset_index(drop=True)


def read_rows(out: str | os.PathLike) -> pd.DataFrame:
    """The store of a campaign folder, read without locking (for reports and notebooks)."""
    path = Path(out) / ROWS
    if not path.exists():
        return pd.DataFrame()
    return rows_frame(pd.read_json(path, lines=True, dtype=False).to_dict("records"))
