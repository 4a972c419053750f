"""The package's import graph, read from the source: every import statement at any depth.

A function-level import is an edge like any other (a lazy import hides a
cycle, it does not remove it). ``from a.b import c`` is an edge to ``a.b.c``
when that is a module, else to ``a.b``; importing ``a.b.c`` also runs the
packages ``a.b`` and ``a``, so those are edges too, except the importer's own
parent packages (already being imported when it runs). Used by the no-cycle
test and by the module map of ``docs/architecture.md``.
"""

from __future__ import annotations

import ast
from pathlib import Path


def package_modules(pkg_dir: Path) -> dict[str, tuple[Path, bool]]:
    """Every module under ``pkg_dir``: dotted name -> (file, is a package)."""
    out = {}
    for path in sorted(pkg_dir.rglob("*.py")):
        parts = list(path.relative_to(pkg_dir.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def _targets(node: ast.AST, base: list[str]) -> list[tuple[str, list[str]]]:
    """(module named, names imported from it) of one import statement."""
    if isinstance(node, ast.Import):
        return [(a.name, []) for a in node.names]
    if node.level:  # from . import x, from ..a import y
        if node.level - 1 > len(base):
            raise ImportError(f"relative import beyond the top package: level {node.level}")
        up = base[:len(base) - (node.level - 1)]
        mod = ".".join(up + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    return [(mod, [a.name for a in node.names])]


_IMPORT_CALLS = ("import_module", "__import__")


def _call_targets(node: ast.AST, base: list[str]) -> list[tuple[str, list[str]]] | None:
    """(module, []) of ``importlib.import_module("m")`` / ``__import__("m")`` with a constant
    name (a relative one taken from this module's package); None for a name built at run
    time; [] when ``node`` is no such call."""
    if not isinstance(node, ast.Call):
        return []
    f = node.func
    fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
    if fname not in _IMPORT_CALLS or not node.args:
        return []
    arg = node.args[0]
    if not (isinstance(arg, ast.Constant) and isinstance(arg.value, str)):
        return None
    text = arg.value
    level = len(text) - len(text.lstrip("."))
    fake = ast.ImportFrom(module=text[level:] or None, names=[], level=level)
    return [(m, []) for m, _ in _targets(fake, base)] if level else [(text, [])]


def dynamic_imports(pkg_dir: Path) -> set[str]:
    """Modules that import a module whose name is built at run time (not in the graph)."""
    out = set()
    for name, (path, is_pkg) in package_modules(pkg_dir).items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        if any(_call_targets(n, base) is None for n in ast.walk(tree)):
            out.add(name)
    return out


def module_imports(name: str, path: Path, is_pkg: bool, known) -> set[str]:
    """The modules of ``known`` that module ``name`` imports, at any depth: import
    statements and ``import_module``/``__import__`` calls with a constant name. A name
    built at run time is not an edge: :func:`dynamic_imports` lists where that happens
    (the top package's lazy exports, which every module below it would otherwise close
    into a cycle through its parent, and the docs' block map)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    own = set(_ancestors(name))
    deps: set[str] = set()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            found += _targets(node, base)
        else:
            found += _call_targets(node, base) or []
    for mod, names in found:
        hits = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in known]
        if len(hits) < len(names) or not names:
            hits.append(mod)  # an attribute of mod, or a plain import
        for hit in hits:
            while hit and hit not in known:  # import a.b.attr -> a.b
                hit = hit.rpartition(".")[0]
            if hit:
                deps.update([hit, *(a for a in _ancestors(hit) if a not in own)])
    deps.discard(name)
    return deps


def import_graph(pkg_dir: Path) -> dict[str, set[str]]:
    """Module -> the package modules it imports (edges as in the module docstring)."""
    mods = package_modules(pkg_dir)
    return {m: module_imports(m, p, is_pkg, mods) for m, (p, is_pkg) in mods.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle ``[a, b, ..., a]``, or None when the graph is acyclic."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    for start in sorted(graph):
        if state.get(start):
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return None


def floors(graph: dict[str, set[str]]) -> dict[str, int]:
    """Import floor of each module: 0 imports nothing of the package, else 1 + the
    highest floor it imports (``graph`` must be acyclic)."""
    out: dict[str, int] = {}

    def floor(m: str) -> int:
        if m not in out:
            out[m] = 1 + max((floor(d) for d in graph[m]), default=-1)
        return out[m]

    for m in graph:
        floor(m)
    return out
