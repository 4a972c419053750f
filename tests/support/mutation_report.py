"""Write results/mutation.md from a finished ``mutmut run`` (``make mutants``).

Usage: ``python -m tests.support.mutation_report BUILD_DIR OUT.md``, where
BUILD_DIR is the folder ``mutmut run`` ran in (it holds ``mutants/``). Per module:

- *strict*: killed / checked, where checked is every mutant with a verdict; a
  timeout, a mutant without a covering test ("no tests") and a suspicious one count
  as not killed;
- *score*: (killed + timeout) / (checked - equivalent), mutmut's own count of caught
  mutants (a timeout ends the run of the suite) with the survivors argued equivalent
  in :data:`tests.support.mutation_notes.NOTES` (a note starting "equivalent:") set
  aside. This is the figure of the 95 % target (docs/testing.md).

Each mutant that is not killed gets its one-line note, or is flagged as not argued yet.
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
EQUIVALENT = "equivalent:"


def is_equivalent(name: str) -> bool:
    """True if the mutant is argued equivalent in the notes."""
    return NOTES.get(name, "").startswith(EQUIVALENT)


def scores(by_name: dict[str, str]) -> dict[str, float | int | None]:
    """Counts and the two scores of one module (see the module docstring)."""
    c = Counter(by_name.values())
    kill = sum(c[s] for s in KILLED)
    checked = kill + sum(c[s] for s in NOT_KILLED)
    equiv = sum(1 for n, s in by_name.items() if s in NOT_KILLED and s != "timeout"
                and is_equivalent(n))  # fmt: skip
    caught = kill + c["timeout"]
    return {
        "mutants": len(by_name), "killed": kill, "checked": checked, "equivalent": equiv,
        "strict": kill / checked if checked else None,
        "score": caught / (checked - equiv) if checked - equiv > 0 else None,
        **{s: c[s] for s in ("survived", "no tests", "timeout", "not checked")},
    }  # fmt: skip


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100.0 * x:.1f} %"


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
    total: dict[str, str] = {}
    for module, by_name in [*results.items(), ("all", None)]:
        if by_name is None:
            by_name = total
        else:
            total.update(by_name)
            survivors += [(module, n, s) for n, s in by_name.items() if s in NOT_KILLED]
        k = scores(by_name)
        name = f"**{module}**" if module == "all" else module
        rows.append(f"| {name} | {k['mutants']} | {k['killed']} | {k['timeout']} "
                    f"| {k['survived']} | {k['no tests']} | {k['equivalent']} "
                    f"| {k['not checked']} | {_pct(k['strict'])} | {_pct(k['score'])} |")
    lines = ["| module | mutants | killed | timeout | survived | no tests | of which equivalent "
             "| not checked | strict | score |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |", *rows, "",
             "## Mutants not killed", ""]  # fmt: skip
    for _module, name, status in survivors:
        note = NOTES.get(name, "**not argued yet**")
        lines.append(f"- `{name}` ({status}): `{_diff(build, name)}` -- {note}")
    stale = sorted(n for n in NOTES if total.get(n) not in NOT_KILLED)
    if stale:  # a note must describe a live mutant: killed or renamed ones are flagged
        lines += ["", "## Notes for mutants that are killed or unknown now", "",
                  *(f"- `{n}` ({total.get(n, 'unknown')})" for n in stale)]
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
