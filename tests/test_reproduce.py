"""results/claims.* are what `make reproduce` produces from the code (timings excepted)."""

import csv
import io
import json
from pathlib import Path

import pandas as pd
import pytest

from quadftc_pyomo.outputs.summary import SCHEMA_VERSION
from quadftc_pyomo.reproduce import log_checks, with_attitude_rate_inversion
from quadftc_pyomo.runner import run
from quadftc_pyomo.spec.scenario import load_scenario
from quadftc_pyomo.studies.claims.checks import paper_claims
from quadftc_pyomo.studies.claims.render import claims_csv
from quadftc_pyomo.studies.claims.targets import CLAIM_FIELDS
from quadftc_pyomo.studies.noise_study import clean_limits
from quadftc_pyomo.studies.sweeps.holds import load_holds

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
SCENARIOS = {p.stem: load_scenario(p) for p in sorted((ROOT / "scenarios").glob("*.yaml"))}
OTHERS = sorted(n for n in SCENARIOS if n != "alpha_change")
WITH_FAULT = sorted(n for n, sc in SCENARIOS.items() if sc.faults)


def _rows(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(text)))


def _committed() -> list[dict]:
    path = RESULTS / "claims.csv"
    if not path.exists():
        pytest.fail("results/claims.csv missing: run `make reproduce` and commit results/")
    return _rows(path.read_text())


def _non_timing(rows: list[dict]) -> list[dict]:
    # timing rows depend on the machine; the noise-study row has its own (slow) test
    return [r for r in rows if r["kind"] not in ("timing", "study")]


def _summary(name: str) -> dict:
    return json.loads((RESULTS / name / "summary.json").read_text())


def _checks() -> dict:
    path = RESULTS / "claim_checks.json"
    if not path.exists():
        pytest.fail("results/claim_checks.json missing: run `make reproduce` and commit results/")
    return json.loads(path.read_text())


def test_claims_table_has_its_columns_and_every_claim():
    rows = _committed()
    assert tuple(rows[0]) == CLAIM_FIELDS
    ids = {r["id"] for r in rows}
    assert {"C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9", "C10"} <= ids
    assert {"T1", "T2", "T3"} <= ids
    assert {"S1", "I1", "N1"} <= ids
    assert all(r["holds"] in ("yes", "no", "n/a") for r in rows)


def test_committed_summaries_carry_this_schema_version_first():
    paths = sorted(RESULTS.glob("*/summary.json"))
    assert paths, "no results/*/summary.json: run `make reproduce` and commit results/"
    for path in paths:
        summary = json.loads(path.read_text())
        assert next(iter(summary)) == "schema_version", path
        assert summary["schema_version"] == SCHEMA_VERSION, path
        assert set(summary["nmpc"]) == {"healthy", "fault"}, path


def test_committed_claims_follow_from_committed_summaries():
    rebuild = RESULTS / "alpha_change_rebuild" / "summary.json"
    rows = paper_claims(
        _summary("alpha_change"),
        json.loads(rebuild.read_text()) if rebuild.exists() else None,
        {name: _summary(name) for name in OTHERS},
        {name: _summary(f"{name}_d14") for name in WITH_FAULT},
        clean_limits(pd.read_csv(RESULTS / "noise_study.csv")),
        _checks(),
        load_holds(RESULTS / "sweeps"),
    )
    assert _rows(claims_csv(rows)) == _committed()


def test_committed_checks_cover_every_scenario_run():
    assert set(_checks()) == set(SCENARIOS)


def test_fresh_runs_reproduce_the_committed_claims(tmp_path):
    # guards against change: a fresh run of every scenario (persistent path)
    # must give the committed non-timing claims to the printed precision
    res = {n: run(SCENARIOS[n], solver="persistent") for n in SCENARIOS}
    main = res["alpha_change"].summary
    others = {n: res[n].summary for n in OTHERS}
    improved = {n: run(with_attitude_rate_inversion(SCENARIOS[n]), solver="persistent").summary
                for n in WITH_FAULT}
    checks = json.loads(json.dumps({n: log_checks(r) for n, r in res.items()}))
    fresh = _non_timing(_rows(claims_csv(paper_claims(main, None, others, improved, None,
                                                      checks, load_holds(RESULTS / "sweeps")))))
    assert fresh == _non_timing(_committed())
