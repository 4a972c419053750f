"""Generate the key tables of ``docs/scenario.md`` from the schema declared in config.py.

The prose of docs/scenario.md is written by hand. Each table sits between
``<!-- keys: PATH -->`` and ``<!-- /keys -->`` (PATH a dotted section such as
``controller.healthy``, ``(top level)`` or ``(bounds)``) and is rewritten from
the declarations, so the docs cannot disagree with the validation.

``python -m quadftc_pyomo.docgen.scenario_doc [--check]`` writes (or checks) the file;
``make docs`` runs it.
"""

from __future__ import annotations

import re
import sys
from dataclasses import MISSING
from typing import Any

from ..atomic import REPO_ROOT
from ..spec.kinds import MAX_DURATION
from ..spec.scenario import MAX_FILE_BYTES, RUN_COSTS, SCHEMA
from ..spec.schema import Number, Row, walk
from ..spec.schema.yaml12 import MAX_DEPTH

BLOCK = re.compile(r"(<!-- keys: (?P<path>[^>]*?) -->\n)(?:.*?)(<!-- /keys -->)", re.S)
TOP, BOUNDS = "(top level)", "(bounds)"


def _yaml(value: Any) -> str:
    """A default as it would be written in YAML flow style."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float | int):
        return f"{value:g}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    return '""' if value == "" else str(value)


def _default(value: Any) -> str:
    if value in ("see below", "**required**") and isinstance(value, str):
        return value
    return "-" if value is None or value is MISSING else f"`{_yaml(value)}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")  # a pipe inside a cell would end it


def _table(rows: list[Row]) -> str:
    lines = ["| key | type | unit | default | allowed | meaning; source of default |",
             "|---|---|---|---|---|---|"]
    lines += [f"| `{r.key}` | {r.kind} | {r.unit or '-'} | {_default(r.default)} | "
              f"{_cell(r.allowed)} | {_cell(r.doc or '-')} |" for r in rows]
    return "\n".join(lines) + "\n"


def _bounds(tables: dict[str, list[Row]]) -> str:
    """Every sanity bound with its reason, then the limits of a file and of a run."""
    lines = ["| what | limit | why |", "|---|---|---|"]
    for path, rows in tables.items():
        for r in rows:
            num = getattr(r.check, "item", r.check)  # per-axis values and vectors: their items
            b = num.bound if isinstance(num, Number) else None
            if b is not None:
                key = f"{path}.{r.key}" if path != TOP else r.key
                rng = ", ".join(f"{op} {v:g}" for op, v in ((">=", b.lo), ("<=", b.hi))
                                if v is not None)
                lines.append(f"| `{key}` | {rng} {r.unit}".rstrip() + f" | {b.why} |")
    lines.append(f"| `duration` | <= {MAX_DURATION:g} s | flights of minutes (false-alarm "
                 "studies); see the run costs below |")
    lines += [f"| {what} ({formula}) | <= {most:.0e} | bound on a run's cost, below |"
              for what, formula, _, most in RUN_COSTS]
    lines.append(f"| file size | <= {MAX_FILE_BYTES} bytes | our files are ~2 KB |")
    lines.append(f"| nesting depth | <= {MAX_DEPTH} levels | our files use 4 |")
    return "\n".join(lines) + "\n"


def tables() -> dict[str, str]:
    """Markdown of every generated table, by the PATH of its marker."""
    rows = {(path or TOP): r for path, r in walk(SCHEMA, "", MISSING, {})}
    out = {path: _table(r) for path, r in rows.items()}
    out[BOUNDS] = _bounds(rows)
    return out


def render(text: str) -> str:
    """``text`` with every ``<!-- keys: PATH -->`` block regenerated."""
    known = tables()

    def fill(m: re.Match) -> str:
        path = m.group("path")
        if path not in known:
            raise KeyError(f"docs/scenario.md: no schema section {path!r}; "
                           f"known: {', '.join(known)}")
        return m.group(1) + known[path] + m.group(3)

    return BLOCK.sub(fill, text)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from .write import write_or_check

    target = REPO_ROOT / "docs" / "scenario.md"
    return write_or_check(target, render(target.read_text(encoding="utf-8")), argv, "make docs")


if __name__ == "__main__":
    sys.exit(main())
