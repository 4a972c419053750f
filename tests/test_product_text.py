"""Product text speaks for the product: links stay in the repository, no tracker numbers."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
TRACKER = re.compile(r"\bissues?\s+#?\d", re.IGNORECASE)
OUTSIDE = ".." + "/shared"  # spelled apart, so that this file does not match itself
TEXT_DIRS = ("quadftc_pyomo", "docs", "results", "scenarios", "campaigns", "tests", "examples")
SUFFIXES = {".py", ".md", ".yaml", ".yml", ".json", ".csv", ".txt", ".toml"}


def _texts():
    yield from (ROOT / n for n in ("README.md", "Makefile", "pyproject.toml"))
    for d in TEXT_DIRS:
        for p in sorted((ROOT / d).rglob("*")):
            if p.suffix in SUFFIXES and p.is_file() and p.stat().st_size < 2_000_000:
                yield p


def test_every_relative_link_of_the_docs_resolves_inside_the_repository():
    for md in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in LINK.findall(md.read_text(encoding="utf-8")):
            if "://" in target or target.startswith("mailto:"):
                continue
            path = (md.parent / target).resolve()
            assert path.is_relative_to(ROOT), f"{md.name}: {target} leaves the repository"
            assert path.exists(), f"{md.name}: {target} does not exist"


def test_no_text_points_to_a_folder_beside_the_repository():
    for p in _texts():
        assert OUTSIDE not in p.read_text(encoding="utf-8", errors="replace"), p


def test_no_tracker_numbers_in_help_docs_results_messages_or_tests():
    found = []
    for p in _texts():
        rel = p.relative_to(ROOT).as_posix()
        text = p.read_text(encoding="utf-8", errors="replace")
        for m in TRACKER.finditer(text):  # \s+ also spans a line break
            k = text.count("\n", 0, m.start())
            found.append(f"{rel}:{k + 1}: {' '.join(m.group(0).split())}")
    assert not found, "\n".join(found)


def test_the_tracker_pattern_finds_what_it_should():
    word = "issue"  # spelled apart, so that this file does not match itself
    assert TRACKER.search(f"Target ({word} 12): a run") and TRACKER.search(f"{word}s 9 and 10")
    assert TRACKER.search(f"{word.title()} #3")
    assert TRACKER.search(f"the target of {word}\n12; next")  # split across lines
    assert not TRACKER.search(f"a known {word} with the solver")
    assert not TRACKER.search(f"t{word} 3")


def test_the_package_holds_only_python_files():
    files = [p for p in (ROOT / "quadftc_pyomo").rglob("*")
             if p.is_file() and "__pycache__" not in p.parts]
    others = [str(p.relative_to(ROOT)) for p in files if p.suffix != ".py"]
    assert files and not others, others[:5]
