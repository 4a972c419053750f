"""docs/equations.md is read off the code's citations and kept up to date."""

import textwrap

from quadftc_pyomo.docgen import equations as eq


def _tree(tmp_path, files):
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))
    return tmp_path


def test_citations_map_to_enclosing_function(tmp_path):
    root = _tree(tmp_path, {
        "quadftc_pyomo/a.py": '''
            def f():
                """Speeds of (23)-(24)."""
                return 1  # (26) yaw torque

            def g():
                return np.zeros(3)  # a call, not a citation: shape (3,)
            ''',
        "tests/test_a.py": '''
            def test_f():
                # Proposition 1
                pass
            ''',
    })
    impl = eq.scan(root, "quadftc_pyomo")
    assert impl["23"] == {"quadftc_pyomo.a:f"}
    assert impl["24"] == {"quadftc_pyomo.a:f"}
    assert impl["26"] == {"quadftc_pyomo.a:f"}
    assert "3" not in impl and "3a" not in impl
    assert eq.scan(root, "tests")["Proposition 1"] == {"tests.test_a:test_f"}


def test_uncited_equation_is_reported_missing(tmp_path):
    root = _tree(tmp_path, {"quadftc_pyomo/a.py": "x = 1  # (6)\n", "tests/t.py": ""})
    text = eq.render(root)
    assert "| (6) | configuration matrix M | `quadftc_pyomo.a` |" in text
    assert "| (43) | stuck-speed estimate | **not cited** |" in text


def test_every_paper_item_has_a_title():
    numbered = [k for k in eq.TITLES if k[0].isdigit()]
    expected = {str(k) for k in range(1, 45)} - {"1", "3", "18"}
    expected |= {"1a", "1b", "3a", "3b", "18a", "18b"}
    assert set(numbered) == expected
    assert {"Table 1", "Table 2", "Proposition 1", "Proposition 2", "Proposition 3"} <= set(
        eq.TITLES
    )


def test_committed_equations_md_is_up_to_date():
    # regenerate with `python -m quadftc_pyomo.docgen.equations` (make reproduce does it)
    assert eq.main(["--check"]) == 0
