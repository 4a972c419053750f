"""Campaigns that simulate: a killed worker, pool against Dask, campaign against `run`, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from quadftc_pyomo.studies.campaign.cases import expand
from quadftc_pyomo.studies.campaign.engine import run_campaign
from quadftc_pyomo.studies.campaign.metrics import TIMING_COLUMNS
from quadftc_pyomo.studies.campaign.spec import load_campaign
from quadftc_pyomo.studies.campaign.worker import run_case
from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "campaigns" / "tiny.yaml"


def _rows(run):
    """Rows without the columns that measure the machine, in case order."""
    return run.rows.drop(columns=list(TIMING_COLUMNS))


def test_a_killed_worker_is_one_failed_row_and_the_rest_complete(tmp_path):
    c = load_campaign(TINY)
    cases = expand(c)
    victim = cases[1].hash
    killed = []

    def on_start(h, pid):
        if h == victim and not killed:
            os.kill(pid, signal.SIGKILL)  # mid-case: the worker holds this case
            killed.append(pid)

    run = run_campaign(c, tmp_path, workers=1, on_start=on_start)  # 2 interpreters: 1 replaced
    assert killed
    assert len(run.rows) == len(cases)
    bad = run.rows[run.rows["outcome"] == "error"]
    assert list(bad["hash"]) == [victim]
    assert "SIGKILL" in bad["error"].iloc[0]
    assert (run.rows[run.rows["hash"] != victim]["outcome"] == "completed").all()
    assert run.n_crashed == 1


@pytest.mark.slow
def test_a_case_gives_the_summary_of_the_same_scenario_through_run(tmp_path):
    from quadftc_pyomo.runner import run
    from quadftc_pyomo.spec.scenario import scenario_from_dict

    case = expand(load_campaign(TINY))[2]
    row = run_case(case.scenario)
    res = run(scenario_from_dict(case.scenario), tmp_path / "run")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert row["outcome"] == s["outcome"] == res.outcome.value
    assert row["rms_m"] == s["tracking"]["rms_m"] and row["max_m"] == s["tracking"]["max_m"]
    f = s["faults"][0]
    assert (row["delay_s"], row["rotor_isolated"], row["alpha_error"]) == (
        f["delay_s"], f["rotor_isolated"], f["alpha_error"])
    assert row["max_yaw_rate_rad_s"] == s["yaw"]["max_abs_rate_rad_s"]
    assert row["solver_failures"] == sum(s["nmpc"][m]["solver_failures"]
                                         for m in ("healthy", "fault"))


@pytest.mark.extras
def test_pool_and_dask_local_cluster_give_identical_rows(tmp_path):
    import distributed

    c = load_campaign(TINY)
    pool = run_campaign(c, tmp_path / "pool", workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        dask = run_campaign(c, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert len(pool.rows) == len(expand(c))
    pd.testing.assert_frame_equal(_rows(pool), _rows(dask))  # NaN equals NaN here
    assert (pool.rows["outcome"] == "completed").all()


@pytest.mark.slow
def test_ctrl_c_keeps_finished_rows_and_a_rerun_finishes_the_campaign(tmp_path):
    out = tmp_path / "c"
    args = ["campaign", str(TINY), "--out", str(out), "--workers", "1", "--no-report"]
    cmd = [sys.executable, "-m", "quadftc_pyomo", *args]
    p = subprocess.Popen([sys.executable, "-m", "tests.support.paused_run", "rows=1", *args],
                         cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)  # fmt: skip
    rows = out / "rows.jsonl"
    while (line := p.stdout.readline()) and "paused after 1 rows" not in line:
        pass  # the campaign's own lines before the pause
    assert line, p.communicate()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate("\n", timeout=60)
    assert p.returncode == 130, err
    kept = [json.loads(x)["hash"] for x in rows.read_text().splitlines()]
    n = len(expand(load_campaign(TINY)))
    assert 1 <= len(kept) < n and "Traceback" not in err
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    done = [json.loads(x)["hash"] for x in rows.read_text().splitlines()]
    assert done[:len(kept)] == kept and len(done) == len(set(done)) == n
    assert f"{len(kept)} from before" in res.stdout


def test_rerun_one_case_by_its_hash_into_a_full_run_folder(tmp_path):
    case = expand(load_campaign(TINY))[0]
    res = run_cli("campaign", TINY, "--rerun", case.hash[:8], "--out", tmp_path / "one")
    assert res.returncode == 0, res.stderr
    for name in ("log.csv", "fdi.csv", "summary.json", "config.yaml"):
        assert (tmp_path / "one" / name).exists()
    s = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert s["faults"][0]["rotor"] == case.scenario["faults"][0]["rotor"]
    bad = run_cli("campaign", TINY, "--rerun", "ffffffffffff", "--out", tmp_path / "two")
    assert bad.returncode == 2 and "no case" in bad.stderr
