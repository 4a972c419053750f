"""docs/blocks.md maps every block of Figs. 1 and 2 to code that exists, and is kept up to date."""

import pytest

from quadftc_pyomo.docgen import blocks


def test_every_block_resolves_to_a_documented_object():
    for _, block, target in blocks.BLOCKS:
        obj = blocks.resolve(target)
        assert callable(obj), block
        assert (obj.__doc__ or "").strip(), f"{target} has no docstring"


def test_a_removed_object_fails_the_map(monkeypatch):
    gone = (("Fig. 2", "gone", "quadftc_pyomo.control.fdi:no_such"),)
    monkeypatch.setattr(blocks, "BLOCKS", gone)
    with pytest.raises(AttributeError):
        blocks.render()


def test_both_figures_and_every_fdi_block_are_mapped():
    names = " ".join(b for _, b, _ in blocks.BLOCKS)
    for eq in ("(32)", "(33)", "(34)", "(41)", "(42)", "Table 1", "(43)", "(17)", "(19)", "(28)",
               "(21)", "(26)"):
        assert eq in names
    assert {f for f, _, _ in blocks.BLOCKS} == {"Fig. 1", "Fig. 2"}


def test_committed_blocks_md_is_up_to_date():
    # regenerate with `make docs`
    assert blocks.main(["--check"]) == 0
