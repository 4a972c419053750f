"""The controller seam: the Controller protocol, the registry, controllers named by import path.

The paper's controller flies through the protocol as before (its numbers are checked by
test_reproduce); the template ``examples/pd_controller.py`` flies through ``run`` and
``campaign``; a bad import path or a class without the protocol is one line naming the
file and key, exit code 2.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import get_args

import numpy as np
import pandas as pd
import pytest
import yaml

from quadftc_pyomo.control.ftc import PAPER_COLUMNS, FaultTolerantController
from quadftc_pyomo.control.protocol import LOOP_COLUMNS, MEMBERS, Controller, missing_members
from quadftc_pyomo.control.registry import CONTROLLERS, baseline_keys, baseline_of
from quadftc_pyomo.loop.simulation import simulate
from quadftc_pyomo.spec.config import FaultEvent
from quadftc_pyomo.spec.kinds import ControllerName
from quadftc_pyomo.spec.scenario import scenario_from_dict, scenario_to_dict
from tests.conftest import run_cli
from tests.support import controllers as tc

PD = "pd_controller:PDController"  # tests.support.controllers puts examples/ on sys.path
SUPPORT = "tests.support.controllers"


def _write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _scenario(kind: str, duration: float = 0.3, **extra) -> dict:
    return {"name": "seam", "duration": duration, "controller": {"kind": kind, **extra}}


def test_the_paper_controller_implements_the_protocol_and_fills_its_own_columns():
    sc = scenario_from_dict({"name": "p", "duration": 0.1})
    ctrl = FaultTolerantController.from_scenario(sc)
    assert isinstance(ctrl, Controller) and missing_members(ctrl) == []
    assert set(LOOP_COLUMNS) <= set(PAPER_COLUMNS)
    assert ctrl.fallback_column in PAPER_COLUMNS and not ctrl.receives_faults
    res = simulate(sc, duration=0.05)
    own = [c for c in PAPER_COLUMNS if c not in LOOP_COLUMNS and c != "mode_alpha"]
    assert list(res.log.columns) == list(PAPER_COLUMNS)
    assert not res.log[own].isna().any().any()  # each filled (mode_alpha: NaN when healthy)
    assert res.log["mode_alpha"].isna().all()


def test_the_registry_names_are_the_schema_choices_and_the_campaign_baselines():
    assert tuple(CONTROLLERS) == get_args(ControllerName)
    # the paper's baselines keep writing fdi.mode: the case hashes of stores stay
    assert baseline_keys("no_ftc") == {"fdi.mode": "observe"}
    assert baseline_keys(PD) == {"controller.kind": PD}
    base = scenario_to_dict(scenario_from_dict({"name": "b", "duration": 1.0}))
    # the thrust-direction baselines are new: they write controller.kind
    assert baseline_keys("thrust_dir") == {"controller.kind": "thrust_dir"}
    for name in CONTROLLERS:
        d = json.loads(json.dumps(base))
        for dotted, value in CONTROLLERS[name].keys.items():
            section, key = dotted.split(".")
            d[section][key] = value
        assert baseline_of(d) == name
    d["controller"]["kind"] = PD
    assert baseline_of(d) == PD


def test_named_configurations_fly_what_their_fdi_mode_flew():
    faults = (FaultEvent(t=0.05, rotor=2, alpha=0.55),)
    sc = scenario_from_dict({"name": "o", "duration": 0.1, "controller": {"kind": "oracle"}})
    ref = scenario_from_dict({"name": "o", "duration": 0.1, "fdi": {"mode": "oracle"}})
    from dataclasses import replace

    a = simulate(replace(sc, faults=faults))
    b = simulate(replace(ref, faults=faults))
    assert [e.t_detect for e in a.events] == [e.t_detect for e in b.events] == [0.05]
    pd.testing.assert_frame_equal(a.log.drop(columns=[c for c in a.log if "ms" in c]),
                                  b.log.drop(columns=[c for c in b.log if "ms" in c]))


def test_the_template_flies_through_run(tmp_path):
    path = _write(tmp_path / "pd.yaml", _scenario(PD, options={"wn": 18.0}))
    res = run_cli("run", path, "--out", tmp_path / "out")
    assert res.returncode == 0, res.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["controller"] == {"kind": PD, "options": {"wn": 18.0}}
    assert s["outcome"] == "completed" and s["nmpc"] is None and s["solver_path"] is None
    assert s["tracking"]["rms_m"] < 0.05 and s["false_alarms"] == 0
    assert set(s["time_split_s"]) >= {"fdi", "position", "attitude", "plant", "setup"}
    log = pd.read_csv(tmp_path / "out" / "log.csv")
    assert tuple(log.columns) == tc.PDController.log_columns
    assert len(log) == 30  # one row per attitude step
    assert len(pd.read_csv(tmp_path / "out" / "fdi.csv")) == 300  # the paper's FDI at 1 kHz
    assert not (tmp_path / "out" / "fig7_nmpc_time.png").exists()


def test_the_template_reports_what_its_fdi_detects():
    sc = scenario_from_dict(_scenario(PD, 0.2))
    from dataclasses import replace

    res = simulate(replace(sc, faults=(FaultEvent(t=0.1, rotor=3, alpha=0.6),)))
    assert res.events and res.events[0].rotor == 3
    assert abs(res.events[0].t_detect - 0.1) < 0.005
    assert res.summary["faults"][0]["detected"] and res.summary["false_alarms"] == 0


def test_the_fault_channel_reaches_only_a_controller_that_receives_faults():
    tc.Oracle.told.clear()
    sc = scenario_from_dict(_scenario(f"{SUPPORT}:Oracle", 0.1))
    from dataclasses import replace

    res = simulate(replace(sc, faults=(FaultEvent(t=0.05, rotor=4, alpha=0.5),)))
    assert res.outcome.value == "completed"
    (t, rotor, speed), = tc.Oracle.told
    assert (t, rotor) == (0.05, 4) and speed == pytest.approx(0.5 * res.params.Omega_max)


def test_the_grading_reads_the_controller_s_fallback_column():
    res = simulate(scenario_from_dict(_scenario(f"{SUPPORT}:AlwaysFallsBack", 0.1)))
    assert res.outcome.value == "degraded" and "fell back on 100.0 %" in res.detail
    assert res.log["fell_back"].all()


@pytest.mark.parametrize("kind, problem", [
    ("nosuch_pkg.mod:Ctl", "controller.kind: cannot import module 'nosuch_pkg.mod'"),
    ("tests.support.broken_controller:C", "importing module 'tests.support.broken_controller' "
                                          "failed: RuntimeError"),
    (f"{SUPPORT}:Missing", f"module '{SUPPORT}' has no 'Missing'"),
    (f"{SUPPORT}:EXAMPLES", "is not a class"),
    (f"{SUPPORT}:Incomplete", "does not implement the Controller protocol: lacks reads_due, "
                              "finish, inform_fault, log_fields"),
    (f"{SUPPORT}:LacksLoopColumns", "log_columns must contain every column the loop fills"),
    (f"{SUPPORT}:NoTimes", "lacks times of the Controller protocol"),
    ("pd controller", "must be one of paper, no_ftc, oracle, thrust_dir, thrust_dir_oracle or "
                      "an import path"),
    ("tests.support.exiting_controller:C", "importing module 'tests.support.exiting_controller' "
                                           "failed: SystemExit: 3"),
    (f"{SUPPORT}:RaisesInBuild", "RaisesInBuild.from_scenario failed: RuntimeError: no motors"),
])
def test_a_bad_controller_is_one_line_naming_file_and_key(tmp_path, kind, problem):
    path = _write(tmp_path / "bad.yaml", _scenario(kind, 0.05))
    res = run_cli("run", path, "--out", tmp_path / "out")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith(f"error: {path}: controller.kind: ") and problem in lines[0]


@pytest.mark.parametrize("controller, key, problem", [
    ({"kind": PD, "options": {"wn": -1}}, "controller.options", "wn must be a positive number"),
    ({"kind": PD, "options": {"gain": 1}}, "controller.options", "unknown option 'gain'"),
    ({"kind": "paper", "options": {"wn": 1}}, "controller.options", "paper takes no options"),
    ({"kind": PD, "options": [1, 2]}, "controller.options", "must be a mapping"),
    ({"kind": PD, "options": 12}, "controller.options", "must be a mapping"),
    ({"kind": PD, "options": {"wn": "fast"}}, "controller.options", "wn must be a positive"),
    ({"kind": PD, "options": {"wn": float("nan")}}, "controller.options.wn", "must be finite"),
    ({"kind": f"{SUPPORT}:OptionsCheckBreaks", "options": {"wn": 1.0}}, "controller.options",
     "OptionsCheckBreaks.check_options failed: AttributeError"),
])
def test_options_are_checked_by_the_controller_when_the_scenario_is_loaded(
        tmp_path, controller, key, problem):
    path = _write(tmp_path / "bad.yaml", {"name": "o", "duration": 0.05,
                                          "controller": controller})
    res = run_cli("validate", path)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert f"{path}: {key}: " in res.stderr and problem in res.stderr


def test_a_named_baseline_refuses_a_contradicting_fdi_mode(tmp_path):
    path = _write(tmp_path / "bad.yaml", {"name": "o", "duration": 0.05,
                                          "controller": {"kind": "no_ftc"},
                                          "fdi": {"mode": "oracle"}})
    res = run_cli("validate", path)
    assert res.returncode == 2 and f"{path}: fdi.mode: controller.kind no_ftc" in res.stderr


def test_config_yaml_round_trips_the_kind_and_options(tmp_path):
    sc = scenario_from_dict(_scenario(PD, options={"wn": 15, "zeta": 1.0}))
    back = scenario_from_dict(scenario_to_dict(sc))
    assert back == sc and back.controller.options == {"wn": 15, "zeta": 1.0}
    assert scenario_to_dict(scenario_from_dict({"name": "d", "duration": 1.0}))[
        "controller"]["kind"] == "paper"


def test_the_template_flies_through_a_campaign_in_pool_workers(tmp_path):
    camp = _write(tmp_path / "c.yaml", {
        "name": "pd", "base": {"name": "pd", "duration": 1.0},
        "duration_after_fault": 0.1,
        "axes": {"rotor": [1, 2], "alpha": [0.6], "fault_time": [0.1], "baseline": [PD]}})
    res = run_cli("campaign", camp, "--out", tmp_path / "out", "--workers", "2", "--no-report")
    assert res.returncode == 0, res.stderr
    rows = [json.loads(x) for x in (tmp_path / "out" / "rows.jsonl").read_text().splitlines()]
    assert len(rows) == 2 and {r["baseline"] for r in rows} == {PD}
    assert all(r["outcome"] in ("completed", "diverged") for r in rows)
    assert all(r["rotor_isolated"] == r["rotor"] for r in rows)  # its FDI isolated each
    assert all(np.isnan(r["nmpc_mean_ms"]) if isinstance(r["nmpc_mean_ms"], float)
               else r["nmpc_mean_ms"] is None for r in rows)


def test_a_campaign_refuses_a_baseline_that_is_neither_a_name_nor_an_import_path(tmp_path):
    camp = _write(tmp_path / "c.yaml", {
        "name": "pd", "base": {"name": "pd", "duration": 1.0},
        "axes": {"baseline": ["paper", "my controller"]}})
    res = run_cli("campaign", camp, "--out", tmp_path / "out", "--no-report")
    assert res.returncode == 2 and "axes.baseline[1]" in res.stderr
    assert "import path package.module:Class" in res.stderr


def test_every_member_of_the_protocol_is_documented():
    text = (Path(__file__).resolve().parent.parent / "docs" / "controllers.md").read_text()
    for name in MEMBERS:  # in the table of members: `name` or `name(...)`
        assert f"| `{name}` |" in text or f"| `{name}(" in text, name
    assert "runs code" in text and "PYTHONPATH" in text and "Dask" in text
