"""docs/architecture.md: its module map follows the code; the top level stays small."""

import pytest

from quadftc_pyomo.docgen import architecture as arch
from quadftc_pyomo.docgen.imports import package_modules

SHIMS = {"fdi", "nmpc", "plant", "scenario", "simulation"}  # old paths, one release


def test_committed_architecture_md_is_up_to_date():
    # regenerate with `make docs`
    assert arch.main(["--check"]) == 0


def test_every_module_is_in_the_map_under_its_folder():
    text = arch.render_map()
    mods = package_modules(arch.REPO_ROOT / arch.PACKAGE)
    for m, (_, is_pkg) in mods.items():
        if not is_pkg:
            assert f"| `{m.rpartition('.')[2]}` |" in text, m
    for _, role in arch.FOLDERS:
        assert role in text


def test_a_folder_without_a_role_fails_the_map(monkeypatch):
    monkeypatch.setattr(arch, "FOLDERS", tuple(f for f in arch.FOLDERS if f[0] != "physics"))
    with pytest.raises(RuntimeError, match="physics"):
        arch.render_map()


def test_lost_markers_fail_the_map():
    with pytest.raises(RuntimeError, match="markers"):
        arch.render("# a document without its map\n")


def test_at_most_twelve_modules_stay_at_the_top_level():
    mods = package_modules(arch.REPO_ROOT / arch.PACKAGE)
    top = {m.split(".")[1] for m, (_, is_pkg) in mods.items() if m.count(".") == 1 and not is_pkg}
    assert len(top - SHIMS) <= 12, sorted(top - SHIMS)


def test_the_layers_the_document_states_hold():
    from quadftc_pyomo.docgen.imports import import_graph

    graph = import_graph(arch.REPO_ROOT / arch.PACKAGE)
    uses = arch.folder_imports(graph, {f for f, _ in arch.FOLDERS if f and "." not in f})
    assert uses["physics"] <= {"spec"}
    assert uses["control"] <= {"", "physics", "spec"}
    assert not uses["studies"] & {"docgen"} and "studies" not in uses["control"]
    assert all("docgen" not in uses[f] for f in uses if f not in ("", "docgen"))
