"""Re-plant every curated mutant after a refactor: moved targets, renamed parameters.

``python -m tests.support.replant`` copies the tree to a temporary folder and there,
for every target of :data:`tests.support.curated_mutants.MUTANTS`:

- moves the top-level function or class that holds it to a new module of the same
  package (``_moved_<name>.py``), which the old module imports back under the old name
  (so the old import path still works, as a deprecation shim would);
- renames one parameter of the target function (one that the mutant's change names,
  where it names one), in the function and at every keyword call of it in the tree.

In that copy it then checks each mutant: its target now lives in the new module with
the new parameter name, its tests pass without it, and with it planted they fail and
its probe ran. It prints one line per mutant and exits 1 if any is not planted or not
killed. A slow test runs it (``make test-all``).
"""

from __future__ import annotations

import ast
import io
import os
import shutil
import subprocess
import sys
import tempfile
from collections import defaultdict
from contextlib import redirect_stdout
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COPIED = ("quadftc_pyomo", "tests", "scenarios", "campaigns", "examples", "docs", "results",
          "pyproject.toml", "README.md", "Makefile")  # fmt: skip
SUFFIX = "_renamed"


def _module_file(tree: Path, modname: str) -> Path:
    return tree.joinpath(*modname.split(".")).with_suffix(".py")


def _top_node(module: ast.Module, name: str):
    for node in module.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name == name:
            return node
    raise LookupError(name)


def _function_node(top, qual: list[str]):
    node = top
    for part in qual[1:]:
        node = next(n for n in node.body
                    if isinstance(n, ast.FunctionDef | ast.ClassDef) and n.name == part)
    return node


def _chosen_parameter(fn: ast.FunctionDef, mutants) -> str:
    """A parameter the mutants' changes name (they must survive its rename), else the first."""
    pos = [a.arg for a in (*fn.args.posonlyargs, *fn.args.args)]
    for m in mutants:  # prefer a parameter, other than self, that the change names
        if not hasattr(m.change, "old"):
            continue
        named = m.change.args.split()
        words = set(ast.dump(ast.parse(f"{m.change.old}\n", mode="exec")).split("'"))
        for i, name in enumerate(named[:len(pos)]):
            if name not in ("self", "cls") and name in words:
                return pos[i]
    others = [p for p in pos if p not in ("self", "cls")]
    return others[0] if others else pos[0]


class _Rename(ast.NodeTransformer):
    def __init__(self, old, new):
        self.old, self.new = old, new

    def visit_Name(self, node):
        if node.id == self.old:
            node.id = self.new
        return node

    def visit_arg(self, node):
        if node.arg == self.old:
            node.arg = self.new
        return node


def _rename_keyword_calls(tree: Path, func: str, old: str, new: str) -> int:
    """``func(..., old=...)`` and ``x.func(..., old=...)`` become ``new=`` everywhere.

    Not in ``x.__dict__.update(old=...)``: those keywords are attribute names (a method
    named ``update`` is a target)."""
    n = 0
    for path in list(tree.joinpath("quadftc_pyomo").rglob("*.py")) + list(
            tree.joinpath("tests").rglob("*.py")) + list(tree.joinpath("examples").rglob("*.py")):
        text = path.read_text()
        if f"{old}=" not in text:
            continue
        edits = []
        for node in ast.walk(ast.parse(text)):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "id", None) or getattr(node.func, "attr", None)
            if name != func:
                continue
            owner = getattr(node.func, "value", None)  # x.__dict__.update(t=...): attributes
            if isinstance(owner, ast.Attribute) and owner.attr == "__dict__":
                continue
            for kw in node.keywords:
                if kw.arg == old:
                    edits.append((kw.lineno, kw.col_offset))
        if not edits:
            continue
        lines = text.splitlines(keepends=True)
        for lineno, col in sorted(edits, reverse=True):
            line = lines[lineno - 1]
            assert line[col:col + len(old)] == old, (path, lineno)
            lines[lineno - 1] = line[:col] + new + line[col + len(old):]
            n += 1
        path.write_text("".join(lines))
    return n


def refactor(tree: Path, mutants) -> list[dict]:
    """Move each target's top-level object and rename one parameter; what was done."""
    by_top: dict[tuple[str, str], list] = defaultdict(list)
    for m in mutants:
        modname, qual = m.target.split(":")
        by_top[(modname, qual.split(".")[0])].append(m)
    done = []
    for k, ((modname, top_name), ms) in enumerate(sorted(by_top.items())):
        path = _module_file(tree, modname)
        text = path.read_text()
        module = ast.parse(text)
        top = _top_node(module, top_name)
        renames = []
        for qual in sorted({m.target.split(":")[1] for m in ms}):
            fn = _function_node(top, qual.split("."))
            old = _chosen_parameter(fn, [m for m in ms if m.target.endswith(":" + qual)])
            new = old + SUFFIX
            _Rename(old, new).visit(fn)
            renames.append((qual, fn.name, old, new))
        first = min([top.lineno, *(d.lineno for d in top.decorator_list)])
        lines = text.splitlines(keepends=True)
        newmod = f"_moved_{k}_{top_name.strip('_').lower()}"
        package = modname.rsplit(".", 1)[0]
        header = (f'"""{top_name} moved here from {modname} (tests.support.replant)."""\n'
                  "from __future__ import annotations\n\nimport sys as _sys\n\n"
                  f"globals().update({{k: v for k, v in vars(_sys.modules[{modname!r}]).items()"
                  " if not k.startswith('__')})\n\n\n")  # fmt: skip
        path.with_name(newmod + ".py").write_text(header + ast.unparse(top) + "\n")
        shim = f"from {package}.{newmod} import {top_name}  # moved by tests.support.replant\n"
        tail = (f"\nimport {package}.{newmod} as _moved_{k}  # noqa: E402\n"
                f"_moved_{k}.__dict__.update({{k: v for k, v in globals().items()"
                f" if not k.startswith('__') and k not in _moved_{k}.__dict__}})\n")  # fmt: skip
        path.write_text("".join(lines[:first - 1]) + shim + "".join(lines[top.end_lineno:]) + tail)
        for qual, fname, old, new in renames:
            calls = _rename_keyword_calls(tree, fname, old, new)
            done.append({"target": f"{modname}:{qual}", "module": f"{package}.{newmod}",
                         "param": f"{old} -> {new}", "keyword_calls": calls})
    return done


def check_here() -> int:
    """In a refactored copy (the working folder): each mutant planted and killed."""
    import inspect

    from tests.support.curated_mutants import MUTANTS
    from tests.support.killing import kill, run_tests
    from tests.support.planting import _function_of, resolve

    bad = 0
    for m in MUTANTS:
        _, _, raw = resolve(m.target)
        fn = _function_of(raw)
        params = list(inspect.signature(fn).parameters)
        moved = "._moved_" in fn.__module__ and any(p.endswith(SUFFIX) for p in params)
        with redirect_stdout(io.StringIO()):
            clean, _ = run_tests(m.tests, first_failure=False)
            res = kill(m)
        ok = moved and clean == 0 and res.killed
        bad += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {m.name:40s} {fn.__module__:45s} "
              f"clean exit {clean}; {res.explain()}", flush=True)
    print(f"{len(MUTANTS) - bad} of {len(MUTANTS)} mutants planted and killed after the refactor")
    return 1 if bad else 0


def main() -> int:
    from tests.support.curated_mutants import MUTANTS

    with tempfile.TemporaryDirectory(prefix="replant-") as tmp:
        tree = Path(tmp) / "tree"
        tree.mkdir()
        for name in COPIED:
            src = ROOT / name
            if src.is_dir():
                shutil.copytree(src, tree / name, ignore=shutil.ignore_patterns("__pycache__"))
            elif src.exists():
                shutil.copy2(src, tree / name)
        for row in refactor(tree, MUTANTS):
            print(f"moved {row['target']} to {row['module']}, parameter {row['param']}"
                  f" ({row['keyword_calls']} keyword calls)")  # fmt: skip
        env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
        return subprocess.run([sys.executable, "-c",
                               "import sys; from tests.support.replant import check_here;"
                               " sys.exit(check_here())"], cwd=tree, env=env).returncode


if __name__ == "__main__":
    sys.exit(main())
