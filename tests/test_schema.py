"""The scenario schema is declared once (config.py field metadata) and everything follows."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import MISSING, dataclass, field
from pathlib import Path
from typing import Literal, get_args

import pytest
import yaml

from quadftc_pyomo.docgen import scenario_doc
from quadftc_pyomo.errors import ScenarioError
from quadftc_pyomo.spec import config, kinds, trajectories
from quadftc_pyomo.spec.config import Scenario
from quadftc_pyomo.spec.kinds import TrajectoryKind
from quadftc_pyomo.spec.scenario import (
    SCHEMA,
    SCHEMA_VERSION,
    dump_scenario,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)
from quadftc_pyomo.spec.schema import Bound, Checker, Choice, Number, PerAxis, Section, key, walk
from quadftc_pyomo.spec.trajectories import TRAJECTORY_PARAMS

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


def test_committed_scenario_md_tables_are_up_to_date():
    # regenerate with `make docs` (python -m quadftc_pyomo.docgen.scenario_doc)
    assert scenario_doc.main(["--check"]) == 0


def test_every_declared_key_has_a_row_in_the_docs():
    doc = (ROOT / "docs" / "scenario.md").read_text(encoding="utf-8")
    for path, rows in walk(SCHEMA, "", MISSING, {}):
        assert f"<!-- keys: {path or scenario_doc.TOP} -->" in doc, path
        for r in rows:
            assert f"| `{r.key}` |" in scenario_doc.tables()[path or scenario_doc.TOP]


def test_every_dataclass_field_is_a_key_or_derived_or_source():
    # a field without a declaration would be silently neither read nor written
    seen = set()
    for sec in _sections(SCHEMA):
        for f in dataclasses.fields(sec.cls):
            seen.add((sec.cls.__name__, f.name))
            declared = "key" in f.metadata or "derive" in f.metadata
            assert declared or (sec.cls is Scenario and f.name == "source"), (sec.cls, f.name)
    assert ("NMPCSettings", "dt") in seen and ("FaultEvent", "alpha") in seen


def _sections(sec: Section):
    yield sec
    for _, k in sec.keys():
        inner = getattr(k.check, "item", k.check)
        if isinstance(inner, Section):
            yield from _sections(inner)


def test_literal_types_are_the_choices():
    fields = {f.name: f for f in dataclasses.fields(trajectories.TrajectorySettings)}
    assert fields["kind"].metadata["key"].check.options == get_args(TrajectoryKind)
    assert tuple(TRAJECTORY_PARAMS) == get_args(TrajectoryKind)  # every kind has its params
    pos = {f.name: f for f in dataclasses.fields(config.PositionGains)}
    assert pos["inversion"].metadata["key"].check.options == get_args(kinds.InversionRate)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_config_yaml_round_trip_with_schema_version(tmp_path, path):
    sc = load_scenario(path)
    d = scenario_to_dict(sc)
    assert next(iter(d)) == "schema_version" and d["schema_version"] == SCHEMA_VERSION
    assert scenario_from_dict(d, source=sc.source) == sc
    out = tmp_path / "config.yaml"
    dump_scenario(sc, out)
    text = out.read_text(encoding="utf-8")
    assert f"\nschema_version: {SCHEMA_VERSION}\n" in text
    again = load_scenario(out)
    assert again == dataclasses.replace(sc, source=os.fspath(out))
    assert again.source == os.fspath(out)


def test_schema_version_rule():
    base = {"name": "v", "duration": 1.0}
    assert scenario_from_dict(base) == scenario_from_dict({**base, "schema_version": 1})
    newer = rf"^<dict>: schema_version: the file is for schema version 9; .* up to {SCHEMA_VERSION}"
    with pytest.raises(ScenarioError, match=newer):
        scenario_from_dict({**base, "schema_version": 9, "a_key_of_version_9": 1})
    for bad in (0, 1.0, "1", True):
        with pytest.raises(ScenarioError, match="schema_version: must be an integer >= 1"):
            scenario_from_dict({**base, "schema_version": bad})


def test_strings_that_look_like_numbers_survive_config_yaml(tmp_path):
    # the dumper quotes what YAML 1.2 would read as another type
    for desc in ("1e5", "0o17", "0x1F", "true", "null", ".inf", "12", "yes", "1:30", "~"):
        sc = scenario_from_dict({"name": "s", "duration": 1.0, "description": desc})
        dump_scenario(sc, tmp_path / "c.yaml")
        assert load_scenario(tmp_path / "c.yaml").description == desc


def test_defaults_come_from_the_declarations():
    sc = scenario_from_dict({"name": "d", "duration": 2.0})
    d = scenario_to_dict(sc)
    assert d["rates"] == {"plant_hz": 1000.0, "attitude_hz": 100.0, "position_hz": 10.0,
                          "fdi_hz": 1000.0}
    assert d["controller"]["healthy"]["horizon"] == 5 and d["controller"]["fault"]["horizon"] == 8
    assert d["trajectory"] == {"kind": "paper"}  # no params key for the paper kind
    assert d["faults"] == []


# ------------------------------------------ a new section is a few declarations
Axis = Literal["x", "y", "z"]


@dataclass(frozen=True)
class _Vehicle:
    """A made-up section, as a later `vehicle` section would be declared."""

    mass: float = field(default=1.0, metadata=key(
        Number(0.0, lo_open=True, unit="kg", bound=Bound(None, 100.0, "a quadcopter")),
        unit="kg", doc="total mass"))
    inertia: tuple = field(default=(0.01, 0.01, 0.02), metadata=key(
        PerAxis(Number(0.0, lo_open=True), axes=("x", "y", "z")), unit="kg m^2"))
    frame: Axis = field(default="x", metadata=key(Choice.of(Axis)))


def test_a_new_section_needs_only_declarations():
    sec = Section(_Vehicle)
    c = Checker("v.yaml")
    v = sec.parse(c, "vehicle", {"mass": 2, "inertia": {"z": 0.05}}, MISSING, {})
    assert v == _Vehicle(mass=2.0, inertia=(0.01, 0.01, 0.05))
    assert sec.dump(v, {}) == {"mass": 2.0, "inertia": {"x": 0.01, "y": 0.01, "z": 0.05},
                               "frame": "x"}
    with pytest.raises(ScenarioError, match=r"^v.yaml: vehicle.mass: must be at most 100 kg"):
        sec.parse(c, "vehicle", {"mass": 1e3}, MISSING, {})
    with pytest.raises(ScenarioError, match=r"vehicle.inertia.w: unknown key; allowed keys: x"):
        sec.parse(c, "vehicle", {"inertia": {"w": 1}}, MISSING, {})
    (path, rows), = list(walk(sec, "vehicle", MISSING, {}))
    assert path == "vehicle" and [r.key for r in rows] == ["mass", "inertia", "frame"]
    assert rows[0].unit == "kg" and rows[0].allowed == "(0, inf), <= 100"


def test_dump_output_is_plain_yaml():
    d = scenario_to_dict(load_scenario(ROOT / "scenarios" / "alpha_change.yaml"))
    text = yaml.safe_dump(d)  # only plain types: the safe dumper accepts it
    assert "!!" not in text
