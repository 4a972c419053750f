"""Generate ``docs/equations.md``: each paper equation mapped to the code that implements it.

The map is read off the source, not written by hand: every comment or
docstring that cites an equation as ``(26)``, ``Table 1`` or ``Proposition 2``
ties it to the enclosing function or class. Under ``quadftc_pyomo/`` that is
the implementation; under ``tests/`` it is a test. An equation cited nowhere
shows as missing, so the table cannot claim more than the code does.

``python -m quadftc_pyomo.docgen.equations [--check]`` writes (or checks) the file.
"""

from __future__ import annotations

import ast
import io
import re
import sys
import tokenize
from collections import defaultdict
from pathlib import Path

from ..atomic import REPO_ROOT

TITLES = {
    "1a": "translation kinematics", "1b": "translation dynamics", "2": "R_3, 3rd column of R",
    "3a": "Euler-angle kinematics", "3b": "rotation dynamics", "4": "W(eta)",
    "5": "u = M Omega^2", "6": "configuration matrix M", "7": "rotor model (sat or stuck)",
    "8": "saturation", "9": "stuck value alpha Omega_max", "10": "stuck speed vector",
    "11": "u under nominal / stuck", "12": "M-hat_i, M-tilde_i", "13": "M-hat_!i",
    "14": "u-hat = [T, tau_phi, tau_theta]", "15": "Omega_r", "16": "Omega_r,!i",
    "17": "FL position controller limits", "18a": "Euler prediction of eta",
    "18b": "Euler prediction of omega (corrected, D2)", "19": "healthy NMPC",
    "20": "feasible set S(T_r)", "21": "healthy speed calculator", "22": "Omega = Omega_r",
    "23": "fault speed calculator", "24": "four references under fault",
    "25": "feasible set S_i(T_r)", "26": "uncontrolled yaw torque", "27": "u under fault",
    "28": "fault NMPC", "29": "normalised torques", "30": "FDI matrix W",
    "31": "normalised desired torque", "32": "torque observer", "33": "observer normalisation",
    "34": "residual d", "35": "E||d|| = 0 (healthy)", "36": "E||d|| case 2a",
    "37": "E||d|| case 2b", "38": "E[d]", "39": "E[d] = W_i dOmega_i^2",
    "40": "dOmega_i^2", "41": "detection test", "42": "threshold gamma",
    "43": "stuck-speed estimate", "44": "E[d_3] = (-1)^i dOmega_i^2",
    "Table 1": "stuck rotor identification", "Table 2": "NMPC parameters",
    "Proposition 1": "fault allocation and yaw torque", "Proposition 2": "fault detection",
    "Proposition 3": "isolation and estimation",
}
"""Every numbered item of the paper, with a short title."""

_EQ = re.compile(r"\((\d{1,2}[ab]?)\)")
_EQ_RANGE = re.compile(r"\((\d{1,2})\)\s*-\s*\((\d{1,2})\)")
_NAMED = re.compile(r"\b(Table [12]|Proposition [123])\b")


def _keys_in(text: str) -> set[str]:
    keys: set[str] = set()
    for a, b in _EQ_RANGE.findall(text):
        lo, hi = int(a), int(b)
        if 1 <= lo < hi <= 44 and hi - lo <= 12:
            keys.update(str(k) for k in range(lo, hi + 1))
    for k in _EQ.findall(text):
        keys.add(k)
    keys.update(_NAMED.findall(text))
    out = set()
    for k in keys:
        if k in TITLES:
            out.add(k)
        elif k in ("1", "3", "18"):  # un-suffixed citation of a two-part equation
            out.update(x for x in TITLES if x.rstrip("ab") == k)
    return out


def _scopes(tree: ast.AST) -> list[tuple[int, int, str]]:
    """(first line, last line, qualified name) of every function and class."""
    found = []

    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                found.append((child.lineno, child.end_lineno or child.lineno, name))
                walk(child, name + ".")

    walk(tree, "")
    return found


def _cited_texts(source: str, tree: ast.AST):
    """Yield (line, text) of comments and docstrings."""
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            yield tok.start[0], tok.string
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            val = body[0].value
            if isinstance(val, ast.Constant) and isinstance(val.value, str):
                yield body[0].lineno, val.value


def scan(root: Path, package: str) -> dict[str, set[str]]:
    """Map each equation key to the places citing it under ``root/package``.

    A place is ``module:function`` (or ``module`` for a module docstring).
    """
    hits: dict[str, set[str]] = defaultdict(set)
    for path in sorted((root / package).rglob("*.py")):
        if path.name == "equations.py":
            continue
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source)
        scopes = _scopes(tree)
        module = ".".join(path.relative_to(root).with_suffix("").parts)
        for line, text in _cited_texts(source, tree):
            inner = [s for s in scopes if s[0] <= line <= s[1]]
            where = max(inner, key=lambda s: s[0])[2] if inner else "(module)"
            for key in _keys_in(text):
                hits[key].add(f"{module}:{where}" if where != "(module)" else module)
    return hits


def _prefer_functions(names: set[str]) -> list[str]:
    """Function-level citations; module docstrings only where nothing finer cites it."""
    finer = sorted(n.replace(":", ".") for n in names if ":" in n)
    return finer or sorted(n for n in names if ":" not in n)


def _cell(names: list[str], most: int = 6) -> str:
    shown = "<br>".join(f"`{x}`" for x in names[:most])
    return shown + (f"<br>(+{len(names) - most} more)" if len(names) > most else "")


def render(root: Path) -> str:
    """The Markdown text of docs/equations.md."""
    impl = scan(root, "quadftc_pyomo")
    tests = scan(root, "tests")
    lines = [
        "# Paper equations in the code",
        "",
        "Generated by `python -m quadftc_pyomo.docgen.equations` (run by `make reproduce`) "
        "from the",
        "equation numbers cited in comments and docstrings; do not edit by hand. *Implemented",
        "in* lists package code citing the equation, *tested in* lists tests citing it.",
        "",
        "| item | what | implemented in | tested in |",
        "| --- | --- | --- | --- |",
    ]
    missing = []
    for key, title in TITLES.items():
        i = _prefer_functions(impl.get(key, set()))
        t = _prefer_functions(tests.get(key, set()))
        if not i:
            missing.append(key)
        cell_i = _cell(i) or "**not cited**"
        cell_t = _cell(t) or "—"
        label = key if not key[0].isdigit() else f"({key})"
        lines.append(f"| {label} | {title} | {cell_i} | {cell_t} |")
    lines += ["", f"Items not cited in the package code: {', '.join(missing) or 'none'}.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = REPO_ROOT
    from .write import write_or_check

    return write_or_check(root / "docs" / "equations.md", render(root), argv,
                          "python -m quadftc_pyomo.docgen.equations")


if __name__ == "__main__":
    sys.exit(main())
