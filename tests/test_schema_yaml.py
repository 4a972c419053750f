"""Scenario files are YAML 1.2 core schema, on the C loader and the pure-Python one alike."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from quadftc_pyomo.spec.schema import LongInteger, yaml12

ROOT = Path(__file__).resolve().parents[1]
LOADERS = [yaml12.PyLoader] + ([yaml12.CLoader] if yaml12.CLoader is not None else [])

TYPING = [  # (written, read as) -- docs/scenario.md, "YAML 1.2 core schema"
    ("yes", "yes"), ("no", "no"), ("on", "on"), ("off", "off"), ("y", "y"), ("Yes", "Yes"),
    ("true", True), ("True", True), ("FALSE", False),
    ("null", None), ("~", None), ("", None), ("NULL", None),
    ("1:30", "1:30"), ("190:20:30", "190:20:30"),
    ("1e-8", 1e-8), ("1E5", 1e5), ("1.0e-6", 1e-6), (".5", 0.5), ("5.", 5.0), ("-2.5", -2.5),
    ("12", 12), ("+7", 7), ("-3", -3), ("017", 17), ("0o17", 15), ("0x1F", 31),
    ("1_000", "1_000"), ("0b101", "0b101"), ("-0o17", "-0o17"), ("0o18", "0o18"),
    ("2024-01-01", "2024-01-01"), ("=", "="), ("<<", "<<"),
]


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(("text", "value"), TYPING, ids=[t or "empty" for t, _ in TYPING])
def test_core_schema_typing(loader, text, value):
    got = yaml12.load(f"k: {text}\n", loader)["k"]
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_special_floats_and_negative_zero(loader):
    d = yaml12.load("a: .inf\nb: -.inf\nc: .nan\nd: -0.0\ne: .NaN\nf: +.Inf\n", loader)
    assert d["a"] == math.inf and d["b"] == -math.inf and d["f"] == math.inf
    assert math.isnan(d["c"]) and math.isnan(d["e"])
    assert d["d"] == 0.0 and math.copysign(1, d["d"]) == -1


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_long_integers_do_not_reach_the_int_parser(loader):
    d = yaml12.load("a: " + "9" * 5000 + "\nb: " + "1" * 4300 + "\n", loader)
    assert isinstance(d["a"], LongInteger) and d["a"].digits == 5000
    assert d["b"] == int("1" * 4300)


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("text", [
    "k: !!binary aGVsbG8=", "k: !!set {a, b}", "k: !!timestamp 2001-12-14", "k: !!omap [a: 1]",
    "k: !!python/object:os.system x", "k: !!python/name:os.system ''", "k: !custom 1",
    "k: !!float 1:30", "k: !!int 1_000", "k: !!bool yes", "k: !!null x", "k: !!int [1]",
    "k: !!map 1", "k: !!seq 1", "k: !!merge x", "a: 1\na: 2", "? [1, 2]\n: 3",
    "a: &x [*x]", "k: *undefined",
])
def test_refused_tags_and_structures(loader, text):
    with pytest.raises(yaml.YAMLError):
        yaml12.load(text + "\n", loader)


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_merge_keys_are_plain_keys(loader):
    d = yaml12.load("base: &b {x: 1}\nother:\n  <<: *b\n", loader)
    assert d["other"] == {"<<": {"x": 1}}


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_depth_limit_counts_aliases(loader):
    ok = "[" * yaml12.MAX_DEPTH + "]" * yaml12.MAX_DEPTH
    yaml12.load(f"{ok}\n", loader)
    with pytest.raises(yaml12.LimitError, match="nested deeper"):
        yaml12.load(f"[{ok}]\n", loader)
    chain = ["a0: &a0 1"] + [f"a{i}: &a{i} [*a{i - 1}]" for i in range(1, yaml12.MAX_DEPTH + 1)]
    with pytest.raises(yaml12.LimitError, match="through aliases"):
        yaml12.load("\n".join(chain) + "\n", loader)


def test_c_and_python_loaders_agree_on_every_scenario_file():
    if yaml12.CLoader is None:
        pytest.skip("PyYAML without libyaml")
    files = sorted((ROOT / "scenarios").glob("*.yaml"))
    assert files
    for path in files:
        text = path.read_text(encoding="utf-8")
        assert yaml12.load(text, yaml12.CLoader) == yaml12.load(text, yaml12.PyLoader), path
    typing = "\n".join(f"k{j}: {t}" for j, (t, _) in enumerate(TYPING)) + "\n"
    assert yaml12.load(typing, yaml12.CLoader) == yaml12.load(typing, yaml12.PyLoader)


def test_the_c_loader_is_used_when_available():
    assert yaml12.Loader is (yaml12.CLoader or yaml12.PyLoader)


@pytest.mark.parametrize("value", ["1e5", "0o17", "0x1F", "true", "null", "~", "", ".nan",
                                   "12", "yes", "1:30", "a: b", "- x", "#c", "\u2028", "\x85"])
def test_dumper_quotes_what_would_read_back_as_another_type(value):
    text = yaml.dump({"k": value}, Dumper=yaml12.Dumper, allow_unicode=True)
    for loader in LOADERS:
        assert yaml12.load(text, loader) == {"k": value}
