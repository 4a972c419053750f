"""Atomic file output: write to a temporary file beside the target, then rename.

An interrupted run therefore never leaves a truncated file that looks
complete: a reader sees the old file or the whole new one.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
"""The repository: ``docs/``, ``results/``, ``scenarios/`` (an editable install)."""

FILE_MODE = 0o644  # mkstemp creates 0600; results are for everyone to read


@contextmanager
def replacing(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary file is removed if the body raises, and the target is left
    as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with replacing(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_json(path: str | os.PathLike, data: dict) -> Path:
    """Write ``data`` as indented strict JSON (numpy scalars and arrays allowed).

    Strict: a NaN or infinity raises ``ValueError`` instead of writing a file
    that strict parsers refuse; pass the data through :func:`finite_json` first.
    """
    text = json.dumps(data, indent=2, default=json_default, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def finite_json(data, where: str = "", undefined: dict | None = None):
    """A copy of ``data`` with every non-finite float replaced by None.

    Returns ``(clean, undefined)``: ``undefined`` maps the dotted key of each
    replaced value to the reason (``"not finite (nan)"``).
    """
    import math

    import numpy as np

    undefined = {} if undefined is None else undefined
    if isinstance(data, dict):
        return {k: finite_json(v, f"{where}.{k}" if where else str(k), undefined)[0]
                for k, v in data.items()}, undefined
    if isinstance(data, list | tuple | np.ndarray):
        return [finite_json(v, f"{where}[{i}]", undefined)[0]
                for i, v in enumerate(data)], undefined
    if isinstance(data, float | np.floating) and not math.isfinite(float(data)):
        undefined[where] = f"not finite ({float(data)})"
        return None, undefined
    return data, undefined


def atomic_savefig(fig, path: str | os.PathLike, **kwargs) -> Path:
    """``fig.savefig`` to ``path`` atomically (format from the suffix of ``path``)."""
    path = Path(path)
    with replacing(path, suffix=path.suffix) as tmp:
        fig.savefig(tmp, **kwargs)
    return path


def json_default(obj):
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
