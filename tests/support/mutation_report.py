"""Write results/mutation.md from a finished ``mutmut run`` (``make mutants``).

Usage: ``python -m tests.support.mutation_report BUILD_DIR OUT.md``, where
BUILD_DIR is the folder ``mutmut run`` ran in (it holds ``mutants/``). The score
per module counts killed / (killed + survived + timeout + suspicious); mutants
without a covering test ("no tests") count as survivors. Each survivor gets the
one-line reason of :data:`tests.support.mutation_notes.NOTES`, or is flagged
as not argued yet.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter, defaultdict
from pathlib import Path

from mutmut.stats import status_by_exit_code

from .mutation_notes import NOTES

KILLED = ("killed", "caught by type check", "segfault")
NOT_KILLED = ("survived", "no tests", "timeout", "suspicious")


def load(build: Path) -> dict[str, dict[str, str]]:
    """``{module: {mutant name: status}}`` from the ``.meta`` files of ``build/mutants``."""
    out: dict[str, dict[str, str]] = defaultdict(dict)
    for meta in sorted((build / "mutants").rglob("*.py.meta")):
        module = meta.relative_to(build / "mutants").as_posix()[: -len(".meta")]
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        for name, code in codes.items():
            out[module][name] = status_by_exit_code[code]
    return dict(out)


def _diff(build: Path, name: str) -> str:
    """The mutant's one changed line, from ``mutmut show``."""
    res = subprocess.run([sys.executable, "-m", "mutmut", "show", name], cwd=build,
                         capture_output=True, text=True)  # fmt: skip
    lines = [ln[1:].strip() for ln in res.stdout.splitlines()
             if ln.startswith("+") and not ln.startswith("+++")]  # fmt: skip
    return lines[0] if lines else "?"


def render(build: Path, results: dict[str, dict[str, str]]) -> str:
    """The Markdown report."""
    rows, survivors = [], []
    for module, by_name in results.items():
        c = Counter(by_name.values())
        kill, bad = sum(c[s] for s in KILLED), sum(c[s] for s in NOT_KILLED)
        score = f"{100.0 * kill / (kill + bad):.1f} %" if kill + bad else "-"
        rows.append(f"| {module} | {len(by_name)} | {kill} | {c['survived']} | {c['no tests']} "
                    f"| {c['timeout']} | {c['not checked']} | {score} |")  # fmt: skip
        survivors += [(module, n, s) for n, s in by_name.items() if s in NOT_KILLED]
    lines = ["| module | mutants | killed | survived | no tests | timeout | not checked | score |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |", *rows, "",
             "## Survivors", ""]  # fmt: skip
    for _module, name, status in survivors:
        note = NOTES.get(name, "**not argued yet**")
        lines.append(f"- `{name}` ({status}): `{_diff(build, name)}` -- {note}")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    build, out = Path(argv[0]), Path(argv[1])
    results = load(build)
    if not results:
        print(f"error: no mutmut results under {build / 'mutants'}", file=sys.stderr)
        return 2
    head = out.read_text().split("<!-- generated -->")[0] if out.exists() else "# Mutation\n\n"
    out.write_text(head + "<!-- generated -->\n" + render(build, results))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
