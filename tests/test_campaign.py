"""Campaign files, case expansion and hashing, the store, resuming (no simulation here)."""

import json
from pathlib import Path

import pytest

from quadftc_pyomo.studies.campaign import engine
from quadftc_pyomo.studies.campaign.cases import case_hash, expand
from quadftc_pyomo.studies.campaign.spec import CampaignError, campaign_from_dict, load_campaign
from quadftc_pyomo.studies.campaign.store import Store, read_rows

ROOT = Path(__file__).resolve().parent.parent
BASE = {"name": "t", "duration": 1.0, "trajectory": {"kind": "paper"}}


def _campaign(axes, **top):
    return campaign_from_dict({"name": "t", "base": dict(BASE), "axes": axes, **top}, "c.yaml")


def _cli(*args):
    from tests.conftest import run_cli

    return run_cli("campaign", *args)


def test_product_of_axes_with_a_range_and_a_zip():
    c = _campaign({"rotor": [1, 2], "alpha": {"start": 0.0, "stop": 1.0, "step": 0.05},
                   "fault_time": [0.3, 0.6], "seed": [1, 2]}, zip=[["fault_time", "seed"]],
                  duration_after_fault=0.2)
    cases = expand(c)
    assert len(cases) == 2 * 21 * 2  # fault_time and seed vary together
    alphas = sorted({x.scenario["faults"][0]["alpha"] for x in cases})
    assert alphas[3] == 0.15 and alphas[-1] == 1.0 and len(alphas) == 21
    pairs = {(x.scenario["faults"][0]["t"], x.scenario["noise"]["seed"]) for x in cases}
    assert pairs == {(0.3, 1), (0.6, 2)}
    assert {x.scenario["duration"] for x in cases} == {0.5, 0.8}  # fault time + 0.2 s
    assert len({x.hash for x in cases}) == len(cases)


def test_second_event_variant_and_dotted_axes():
    c = _campaign({"rotor": [4], "alpha": [0.6], "fault_time": [0.4],
                   "second_event": ["none", {"after": 0.2, "rotor": 2}],
                   "variant": {"paper": {}, "inv": {"controller.position.inversion": "attitude"}},
                   "controller.fault.horizon": [6, 8]})
    cases = expand(c)
    assert len(cases) == 2 * 2 * 2
    second = [x for x in cases if len(x.scenario["faults"]) == 2][0].scenario["faults"][1]
    assert second == {"t": 0.6, "rotor": 2, "alpha": 0.6}  # alpha inherited from the first
    assert {x.scenario["controller"]["position"]["inversion"] for x in cases} == {
        "position", "attitude"}
    assert {x.key["variant"] for x in cases} == {"paper", "inv"}


def test_hash_follows_the_resolved_scenario_not_its_spelling():
    a = _campaign({"alpha": [0.5], "rotor": [1], "fault_time": [0.5]})
    b = campaign_from_dict({"name": "other", "base": {**BASE, "rates": {"plant_hz": 1000}},
                            "axes": {"rotor": [1], "alpha": [0.5], "fault_time": [0.5]}}, "b")
    (ca,) = expand(a)
    (cb,) = expand(b)
    assert ca.hash == cb.hash  # same run: default written out, name and axis order aside
    changed = campaign_from_dict({"name": "t", "base": {**BASE, "controller": {
        "fault": {"horizon": 9}}}, "axes": {"rotor": [1], "alpha": [0.5], "fault_time": [0.5]}},
        "c")
    (cc,) = expand(changed)
    assert cc.hash != ca.hash  # a changed base reruns
    assert case_hash(ca.scenario) == ca.hash


def test_baselines_map_to_fdi_mode():
    cases = expand(_campaign({"baseline": ["paper", "no_ftc", "oracle"],
                                       "rotor": [1], "alpha": [0.5], "fault_time": [0.5]}))
    assert [x.scenario["fdi"]["mode"] for x in cases] == ["paper", "observe", "oracle"]
    assert [engine.scenario_columns(x)["baseline"] for x in cases] == ["paper", "no_ftc",
                                                                         "oracle"]


@pytest.mark.parametrize("axes, top, words", [
    ({"rotr": [1]}, {}, ["axes.rotr", "rotor"]),
    ({"rotor": []}, {}, ["axes.rotor", "empty"]),
    ({"rotor": [1, 5], "alpha": [0.5], "fault_time": [0.5]}, {},
     ["axes.rotor", "case 1", "rotor=5", "faults[0].rotor"]),
    ({"alpha": {"start": 0.0, "stop": 1.0}}, {}, ["axes.alpha.step"]),
    ({"baseline": ["ftc"]}, {}, ["axes.baseline[0]", "paper"]),
    ({"rotor": [1, 2], "alpha": [0.5]}, {"zip": [["rotor", "alpha"]]}, ["zip[0]", "as many"]),
    ({"rotor": [1, 1], "alpha": [0.5], "fault_time": [0.5]}, {}, ["same scenario"]),
    ({"controller.nope": [1]}, {}, ["axes.controller.nope", "case 0"]),
])
def test_bad_campaigns_name_the_axis_and_the_case(axes, top, words):
    with pytest.raises(CampaignError) as err:
        expand(_campaign(axes, **top))
    msg = str(err.value)
    assert msg.startswith("c.yaml: ") and "\n" not in msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("text, words", [
    ("name: x\nbase: {name: x, duration: 1}\naxes: {stuck_rotor: [1]}\n", ["stuck_rotor"]),
    ("name: x\nbase: {name: x, duration: 1}\naxes: {rotor: []}\n", ["axes.rotor", "empty"]),
    ("name: x\nbase: {name: x, duration: 1}\n"
     "axes: {rotor: [1], alpha: [0.5, 1.5], fault_time: [0.5]}\n",
     ["axes.alpha", "case 1", "alpha=1.5"]),
    ("name: x\nbase: nowhere.yaml\naxes: {rotor: [1]}\n", ["nowhere.yaml", "not found"]),
    ("name: x\nbase: {name: x, duration: 1}\naxes: [1]\n", ["axes", "mapping"]),
])
def test_cli_refuses_a_malformed_file_with_one_line_and_exit_2(tmp_path, text, words):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    res = _cli(str(f), "--out", str(tmp_path / "out"))
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert not (tmp_path / "out").exists()  # refused before any case ran


@pytest.mark.extras
def test_unreachable_scheduler_fails_fast(tmp_path):
    res = _cli(ROOT / "campaigns/tiny.yaml", "--scheduler", "tcp://127.0.0.1:9", "--out",
               str(tmp_path / "o"))
    assert res.returncode == 2 and "cannot reach the Dask scheduler" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_store_moves_a_line_cut_short_aside_and_keeps_the_rest(tmp_path):
    a, b = "a" * 16, "b" * 16
    s = Store(tmp_path)
    s.append({"hash": a, "index": 0, "outcome": "completed", "x": float("nan")})
    s.close()
    with open(tmp_path / "rows.jsonl", "a") as fh:
        fh.write(f'{{"hash": "{b}", "index": 1, "outco')  # a hard kill in the middle of a write
    s = Store(tmp_path)
    assert s.finished() == {a}
    assert [e["line"] for e in s.rejected] == [2]  # moved aside, not lost
    s.append({"hash": b, "index": 1, "outcome": "error"})
    s.close()
    df = read_rows(tmp_path)  # pandas reads the store directly
    assert list(df["hash"]) == [a, b] and df["x"].isna().all()
    for line in (tmp_path / "rows.jsonl").read_text().splitlines():
        json.loads(line)  # strict JSON, one object per line


def test_a_second_campaign_cannot_write_the_same_folder(tmp_path):
    s = Store(tmp_path)
    try:
        with pytest.raises(Exception, match="another campaign is writing"):
            Store(tmp_path)
    finally:
        s.close()


class _FakeExecutor:
    """Rows without simulating; stops after ``limit`` rows (as Ctrl-C would)."""

    def __init__(self, limit=None):
        self.limit, self.seen = limit, []

    def run(self, tasks, on_row, on_start=None, stop=lambda: False):
        for h, _, _ in tasks:
            if self.limit is not None and len(self.seen) >= self.limit:
                return False  # the case in flight is abandoned: no row
            self.seen.append(h)
            on_row(h, {"outcome": "completed", "loss_of_control": False, "wall_s": 0.0})
        return True


def test_resume_neither_reruns_nor_duplicates_and_redoes_the_interrupted(tmp_path, monkeypatch):
    c = load_campaign(ROOT / "campaigns" / "tiny.yaml")
    cases = expand(c)
    first = _FakeExecutor(limit=3)
    monkeypatch.setattr(engine, "_executor", lambda *a: first)
    r1 = engine.run_campaign(c, tmp_path)
    assert r1.n_run == 3 and len(r1.rows) == 3
    second = _FakeExecutor()
    monkeypatch.setattr(engine, "_executor", lambda *a: second)
    r2 = engine.run_campaign(c, tmp_path)
    assert not set(second.seen) & set(first.seen)  # finished cases are not rerun
    assert cases[3].hash in second.seen  # the one in flight when stopped is redone
    assert r2.n_done_before == 3 and len(r2.rows) == len(cases)
    lines = (tmp_path / "rows.jsonl").read_text().splitlines()
    assert len(lines) == len(cases) == len({json.loads(x)["hash"] for x in lines})


def _stub_feasibility(monkeypatch):
    """quadftc_pyomo/studies/feasibility.py with a known answer (tests the plumbing, not the
    analysis)."""
    from quadftc_pyomo.studies import feasibility

    monkeypatch.setattr(feasibility, "alpha_range", lambda params, traj, rotor, t0, t1:
                        (0.4, 0.8) if rotor == 1 else None)
    monkeypatch.setattr(feasibility, "harmless", lambda params, traj, rotor, alpha, t, beta:
                        abs(alpha - 0.67) < 0.02)


def test_classes_and_disagreements_with_their_causes(monkeypatch):
    import pandas as pd

    from quadftc_pyomo.studies.campaign.analysis import classify, disagreements

    _stub_feasibility(monkeypatch)
    c = _campaign({"rotor": [1, 2], "alpha": [0.3, 0.6, 0.67], "fault_time": [0.5]})
    cases = expand(c)
    rows = pd.DataFrame([{"hash": x.hash, "rotor": x.scenario["faults"][0]["rotor"],
                          "alpha_true": x.scenario["faults"][0]["alpha"], "t_fault": 0.5,
                          "baseline": "paper", "outcome": "completed", "t_end_s": 1.0,
                          "detected": True, "rotor_isolated": 1, "delay_s": 0.01,
                          "alpha_error": 0.0, "solver_failures": 0, "t_loss_s": None,
                          "beta_for_window": 0.5, "loss_of_control": False, "max_m": 0.1,
                          "max_tilt_deg": 12.0} for x in cases])
    rows.loc[1, "rotor_isolated"] = 3  # rotor 1 at 0.6: recoverable, but the wrong rotor
    cls = classify(rows, {x.hash: x.scenario for x in cases})
    rows = rows.merge(cls, on="hash")
    assert list(rows["fault_class"]) == ["unrecoverable", "recoverable", "harmless",
                                         "unrecoverable", "unrecoverable", "harmless"]
    dis = disagreements(rows, beta=0.01).set_index(["rotor", "alpha_true"])
    assert dis.loc[(1, 0.6), "cause"] == "isolated rotor 3 instead of rotor 1"
    # unrecoverable but kept control: listed with the analysis's range
    assert dis.loc[(1, 0.3), "cause"].startswith("saturated but within the bounds: alpha = "
                                                 "0.300 is outside [0.400, 0.800]")
    assert dis.loc[(2, 0.6), "cause"].startswith("saturated but within the bounds")
    assert len(dis) == 4  # the harmless cases are not misses
    assert not (dis["cause"] == "unknown").any()


def test_timeout_with_a_scheduler_is_refused_not_ignored():
    from quadftc_pyomo.errors import UserError
    from quadftc_pyomo.studies.campaign.engine import _executor

    with pytest.raises(UserError, match="timeout_s applies to the local pool only"):
        _executor(2, "tcp://127.0.0.1:1", 5.0)
