"""The scoring of a new fault controller (quadftc_pyomo/studies/thrust_dir.py).

The scores are checked on rows built here with known answers, the matching across
stores on rows whose keys are spelled differently, the page writer on a tiny store
written here, and the command line on a bad store. The baselines are parameters: the
tests score ``oracle`` against ``paper`` (the new controller's names need not exist).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from quadftc_pyomo.atomic import REPO_ROOT
from quadftc_pyomo.errors import UserError
from quadftc_pyomo.loop.settle import BEYOND, KEPT, LOST, UNSETTLED
from quadftc_pyomo.studies import thrust_dir as td

CAMPAIGNS = REPO_ROOT / "campaigns"


def _row(baseline, verdict, rotor=1, alpha=0.5, t_fault=1.1, plant="realistic", rms=0.02,
         cls="recoverable", **extra) -> dict:  # fmt: skip
    return {"hash": f"{abs(hash((baseline, rotor, alpha, t_fault, plant))) % 16**16:016x}",
            "baseline": baseline, "case.plant": plant, "trajectory": "paper", "rotor": rotor,
            "alpha": alpha, "t_fault": t_fault, "t_fault2": None, "rotor2": None,
            "alpha2": None, "verdict": verdict, "rms_after_fault_m": rms, "fault_class": cls,
            "unisolated": 0, **extra}


def _cases(rows: list[dict], set_name: str = "grid") -> pd.DataFrame:
    return td.match(td.annotate(pd.DataFrame(rows), set_name, "x.yaml"))


def _scored_rows(new_keeps_lost: int) -> list[dict]:
    """Five cases paper loses (the new one keeps ``new_keeps_lost``), three it keeps (the
    new one loses one), two kept by both with RMS deltas +0.4 cm and +2 cm."""
    rows = []
    for k in range(5):  # paper loses: lost, beyond, unsettled all count as not kept
        v = (LOST, BEYOND, UNSETTLED, LOST, LOST)[k]
        rows += [_row("paper", v, alpha=0.1 * k),
                 _row("oracle", KEPT if k < new_keeps_lost else LOST, alpha=0.1 * k)]
    rows += [_row("paper", KEPT, rotor=2, rms=0.010), _row("oracle", LOST, rotor=2)]
    rows += [_row("paper", KEPT, rotor=3, rms=0.010), _row("oracle", KEPT, rotor=3, rms=0.014)]
    rows += [_row("paper", KEPT, rotor=4, rms=0.010), _row("oracle", KEPT, rotor=4, rms=0.030)]
    return rows


def test_figures_count_the_kept_share_regressions_and_rms():
    f = td.figures(_cases(_scored_rows(4)), "paper", "oracle")
    assert (f["cases"], f["ref_lost"], f["new_keeps"]) == (8, 5, 4)
    assert f["share"] == pytest.approx(0.8)
    assert f["regressions"] == 1 and f["both_kept"] == 2
    assert f["rms_delta_max_m"] == pytest.approx(0.020)
    assert f["rms_delta_median_m"] == pytest.approx(0.012)
    met = td.targets_met(f)
    assert met == {"share": True, "regressions": False, "rms": False, "events": True}


def test_a_share_under_the_target_is_missed():
    f = td.figures(_cases(_scored_rows(3)), "paper", "oracle")
    assert f["share"] == pytest.approx(0.6)
    assert td.targets_met(f)["share"] is False


def test_extra_events_are_counted_per_case():
    rows = [_row("paper", KEPT, n_detections=1, unisolated=0),
            _row("oracle", KEPT, n_detections=3, unisolated=0),
            _row("paper", KEPT, rotor=2, n_detections=2, unisolated=5),
            _row("oracle", KEPT, rotor=2, n_detections=1, unisolated=9)]
    f = td.figures(_cases(rows), "paper", "oracle")
    assert (f["compared_n_detections"], f["more_n_detections"]) == (2, 1)
    assert (f["compared_unisolated"], f["more_unisolated"]) == (2, 1)
    assert td.targets_met(f)["events"] is False


def test_no_case_gives_no_verdict_on_a_target():
    f = td.figures(_cases([_row("paper", KEPT), _row("oracle", KEPT)]), "paper", "oracle")
    met = td.targets_met(f)
    assert met["share"] is None and f["share"] is None  # nothing lost by paper
    assert met["regressions"] is True and met["rms"] is True


def test_matching_across_stores_by_plant_rotor_alpha_and_fault_time():
    ref = td.annotate(pd.DataFrame([_row("paper", LOST, alpha=0.15),
                                    _row("paper", KEPT, alpha=0.15, plant="paper")]),
                      "grid", "ref.yaml")  # fmt: skip
    # the same case spelled as a grid {start, stop, step} gives it: 0.15000000000000002
    new = td.annotate(pd.DataFrame([_row("oracle", KEPT, alpha=0.15000000000000002)]),
                      "grid", "new.yaml")
    cases = td.match(pd.concat([ref, new], ignore_index=True))
    assert len(cases) == 2  # the plants stay apart
    real = cases[cases["plant"] == "realistic"].iloc[0]
    assert (real["verdict:paper"], real["verdict:oracle"]) == (LOST, KEPT)
    assert (real["source:paper"], real["source:oracle"]) == ("ref.yaml", "new.yaml")
    other = cases[cases["plant"] == "paper"].iloc[0]
    assert pd.isna(other.get("verdict:oracle"))
    assert td.figures(cases, "paper", "oracle")["missing"] == 1


def test_two_stores_holding_one_case_of_a_baseline_are_refused():
    rows = td.annotate(pd.DataFrame([_row("paper", LOST), _row("paper", KEPT)]), "grid", "x")
    with pytest.raises(UserError, match="baseline paper has 2 rows for the same case"):
        td.match(rows)


def test_flyable_classes_and_the_cases_beyond_range():
    rows = [_row("paper", LOST, alpha=0.1, cls="recoverable"),
            _row("oracle", KEPT, alpha=0.1, cls="recoverable"),
            _row("paper", LOST, alpha=0.2, cls="beyond range"),
            _row("oracle", KEPT, alpha=0.2, cls="beyond range"),
            _row("paper", BEYOND, alpha=0.3, cls="recoverable"),
            _row("oracle", KEPT, alpha=0.3, cls="recoverable"),
            _row("paper", LOST, alpha=0.4, cls="unrecoverable"),
            _row("oracle", LOST, alpha=0.4, cls="unrecoverable"),
            _row("paper", KEPT, alpha=0.5, cls="harmless"),
            _row("oracle", LOST, alpha=0.5, cls="harmless")]
    cases = _cases(rows)
    assert td.flyable(cases).tolist() == [True, True, True, False, False]
    assert td.flyable(cases, ("recoverable",)).tolist() == [True, False, True, False, False]
    assert td.beyond(cases, "paper", "oracle").tolist() == [False, True, True, False, False]
    s = td.score(cases, "paper", "oracle").set_index("subset")
    assert s.loc["flyable", "ref_lost"] == 3 and s.loc["flyable", "regressions"] == 0
    assert s.loc["flyable, beyond range", "cases"] == 2
    assert s.loc["flyable, within range", "cases"] == 1


def test_pick_flight_is_a_flyable_case_paper_loses_and_the_new_one_keeps():
    rows = [_row("paper", LOST, t_fault=2.5, alpha=0.3), _row("oracle", KEPT, t_fault=2.5,
                                                              alpha=0.3),
            _row("paper", LOST, t_fault=1.1, alpha=0.6), _row("oracle", KEPT, t_fault=1.1,
                                                              alpha=0.6),
            _row("paper", LOST, t_fault=1.1, alpha=0.2, cls="unrecoverable"),
            _row("oracle", KEPT, t_fault=1.1, alpha=0.2, cls="unrecoverable"),
            _row("paper", LOST, t_fault=1.1, alpha=0.1), _row("oracle", LOST, t_fault=1.1,
                                                              alpha=0.1)]  # fmt: skip
    pick = td.pick_flight(_cases(rows), "paper", "oracle")
    assert (pick["t_fault"], pick["alpha"]) == ("1.1", "0.6")
    assert td.pick_flight(_cases(rows[-2:]), "paper", "oracle") is None


def _hover_log(scenario, **state) -> pd.DataFrame:
    """One logged step at t = 0 on the reference point (at rest), ``state`` changed."""
    from quadftc_pyomo.control.trajectory import make_trajectory

    ref = make_trajectory(scenario.trajectory, scenario.duration)(0.0)
    row = dict(zip(td.STATE_COLUMNS, [*ref.pos, *ref.vel, 0, 0, 0, 0, 0, 0], strict=True))
    row.update(state)
    return pd.DataFrame([{"t": 0.0, **row}])


def test_thrust_direction_and_its_reference():
    from quadftc_pyomo.spec.scenario import scenario_from_dict

    sc = scenario_from_dict({"name": "t", "duration": 1.0, "trajectory": {"kind": "paper"}})
    level = td.thrust_direction(_hover_log(sc, psi=0.7), sc).iloc[0]
    assert abs(level["nx"]) < 1e-12 and abs(level["nx_ref"]) < 1e-9
    assert level["error_deg"] == pytest.approx(0.0, abs=1e-6)
    # pitched by 0.1 rad at yaw pi/2: the thrust leans along +y (R e_z of (2))
    tilted = td.thrust_direction(_hover_log(sc, theta=0.1, psi=math.pi / 2), sc).iloc[0]
    assert tilted["ny"] == pytest.approx(math.sin(0.1)) and abs(tilted["nx"]) < 1e-12
    assert tilted["error_deg"] == pytest.approx(math.degrees(0.1), rel=1e-6)
    # 0.1 m too far along +x: the FL law asks for a thrust leaning back, along -x
    ref0 = _hover_log(sc).iloc[0]
    off = td.thrust_direction(_hover_log(sc, x=ref0["x"] + 0.1, psi=1.0), sc).iloc[0]
    assert off["nx_ref"] < -0.01 and abs(off["ny_ref"]) < 1e-9


# ------------------------------------------------------------------ a tiny store
def _write_store(folder: Path, verdicts: dict[str, list[str]]) -> None:
    """A store of campaigns/tiny.yaml's cases with the given verdicts per baseline (in case
    order), written as the campaign writes rows (each with its crc32)."""
    from quadftc_pyomo.studies.campaign.cases import expand
    from quadftc_pyomo.studies.campaign.spec import load_campaign
    from quadftc_pyomo.studies.campaign.store import encode_row

    folder.mkdir(parents=True)
    seen: dict[str, int] = {}
    lines = []
    for c in expand(load_campaign(CAMPAIGNS / "tiny.yaml")):
        b = c.key["baseline"]
        k = seen[b] = seen.get(b, -1) + 1
        f = c.scenario["faults"][0]
        v = verdicts[b][k]
        lines.append(encode_row({
            "hash": c.hash, "index": c.index, **{f"case.{a}": x for a, x in c.key.items()},
            "baseline": b, "trajectory": "paper", "t_fault": f["t"], "rotor": f["rotor"],
            "alpha": f["alpha"], "alpha_true": f["alpha"], "outcome": "completed",
            "loss_of_control": v == LOST, "verdict": v, "rms_after_fault_m": 0.01 + 0.001 * k,
            "unisolated": 0}))
    (folder / "rows.jsonl").write_bytes(b"".join(lines))


def test_page_from_a_tiny_store(tmp_path):
    store = tmp_path / "tiny"
    # tiny.yaml: rotors 1, 4 x alpha 0.55, 0.75: paper loses two, oracle keeps one of them
    _write_store(store, {"paper": [LOST, KEPT, LOST, KEPT], "oracle": [KEPT, KEPT, LOST, KEPT],
                         "no_ftc": [LOST] * 4})
    page = td.write_page([("grid", str(CAMPAIGNS / "tiny.yaml"), str(store))],
                         tmp_path / "out" / "thrust_dir.md", new="oracle", ref="paper",
                         classes=("recoverable", "unrecoverable", "harmless"), do_rerun=False,
                         plant="paper")  # tiny.yaml has no plant axis: the paper's
    text = page.read_text()
    assert (tmp_path / "out" / "thrust_dir.png").stat().st_size > 10_000
    line = next(x for x in text.splitlines() if x.startswith("| grid |") and "beyond" not in x
                and "within" not in x)  # fmt: skip
    cells = [c.strip() for c in line.split("|")[1:-1]]
    # cases 4; paper not kept 2; oracle keeps 1 of them (50 %); none lost; both keep 2
    assert cells[2:7] == ["4", "2", "1 = 50 %", "0", "2"]
    assert "**missed** / met / met / met" in cells[-1]
    assert "Not re-run" in text and "rotor 1 stuck at alpha = 0.55" in text


def test_a_bad_store_is_one_line_and_exit_2(tmp_path):
    missing = tmp_path / "nowhere"
    proc = subprocess.run([sys.executable, "-m", "quadftc_pyomo.studies.thrust_dir", "--set",
                           "grid", str(CAMPAIGNS / "tiny.yaml"), str(missing), "--page",
                           str(tmp_path / "p.md")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "not a campaign store" in lines[0]
    assert not (tmp_path / "p.md").exists()


def test_an_empty_folder_is_not_a_store(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    code = td.main(["--set", "grid", str(CAMPAIGNS / "tiny.yaml"), str(tmp_path / "empty"),
                    "--page", str(tmp_path / "p.md")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "holds no rows.jsonl" in err[0]


# ------------------------------------------------------------------ the campaign files
def _yaml(name: str) -> dict:
    return yaml.safe_load((CAMPAIGNS / name).read_text())


def _alphas(axis) -> list[float]:
    n = round((axis["stop"] - axis["start"]) / axis["step"]) + 1
    return [axis["start"] + k * axis["step"] for k in range(n)]


def test_grid_file_is_stuck_grid_plants_with_the_new_baselines():
    grid, ref = _yaml("thrust_dir_grid.yaml"), _yaml("stuck_grid_plants.yaml")
    assert grid["axes"].pop("baseline") == ["thrust_dir", "thrust_dir_oracle"]
    ref["axes"].pop("baseline")
    assert grid["axes"] == ref["axes"]
    for key in ("duration_after_fault", "settle"):
        assert grid[key] == ref[key]
    assert grid["base"].pop("controller") == {"solver": "sqp"}  # the new FTC's real-time path
    assert {k: v for k, v in grid["base"].items() if k != "name"} == \
        {k: v for k, v in ref["base"].items() if k != "name"}


def test_heldout_alphas_are_off_the_grid():
    held = _yaml("thrust_dir_heldout.yaml")
    alphas = np.array(_alphas(held["axes"]["alpha"]))
    assert len(alphas) == 20 and alphas[0] == pytest.approx(0.025)
    assert alphas[-1] == pytest.approx(0.975)
    on_grid = np.abs(alphas / 0.05 - np.round(alphas / 0.05)) < 1e-9
    assert not on_grid.any()
    assert held["axes"]["baseline"] == ["paper", "thrust_dir"]
    assert list(held["axes"]["plant"]) == ["realistic"]


def test_family_file_is_the_generated_one():
    on_disk = _yaml("thrust_dir_heldout_family.yaml")
    assert on_disk == td.family_campaign()
    assert len(on_disk["axes"]["trajectory"]) == 42


def test_the_campaign_files_expand_with_baselines_that_exist():
    """Every case of the three files is valid (schema, feasibility) once the names exist:
    checked here with the new names swapped for existing baselines."""
    from quadftc_pyomo.studies.campaign.cases import expand
    from quadftc_pyomo.studies.campaign.spec import campaign_from_dict

    swap = {"thrust_dir": "oracle", "thrust_dir_oracle": "no_ftc"}
    for name, n in (("thrust_dir_grid.yaml", 1008), ("thrust_dir_heldout.yaml", 480),
                    ("thrust_dir_heldout_family.yaml", 84)):
        data = _yaml(name)
        data["axes"]["baseline"] = [swap.get(b, b) for b in data["axes"]["baseline"]]
        assert len(expand(campaign_from_dict(data, str(CAMPAIGNS / name)))) == n


def test_the_flight_shown_is_rerun_from_its_store(tmp_path):
    """The case paper loses and the new one keeps is re-run from its campaign file (both
    rows), and its thrust direction comes from the run folders' log.csv."""
    store = tmp_path / "tiny"
    _write_store(store, {"paper": [LOST, KEPT, KEPT, KEPT], "oracle": [KEPT, KEPT, KEPT, KEPT],
                         "no_ftc": [LOST] * 4})
    page = td.write_page([("grid", str(CAMPAIGNS / "tiny.yaml"), str(store))],
                         tmp_path / "thrust_dir.md", new="oracle", ref="paper",
                         classes=("recoverable", "unrecoverable", "harmless"), plant="paper")
    folders = sorted(p.name for p in (tmp_path / "thrust_dir_flight").iterdir() if p.is_dir())
    assert [f.split("_")[0] for f in folders] == ["oracle", "paper"]
    text = page.read_text()
    assert "rotor 1 stuck at alpha = 0.55 at 0.3 s" in text
    lines = [x for x in text.splitlines() if "thrust-direction error after the fault" in x]
    assert len(lines) == 2 and all("detection(s)" in x for x in lines)
    d = td.flight_directions(tmp_path / "thrust_dir_flight" / folders[1])
    assert len(d) > 10 and d["error_deg"].notna().all()


def test_default_sets_not_run_yet_are_listed_not_read(tmp_path, monkeypatch):
    _write_store(tmp_path / "ran", {"paper": [LOST, KEPT, LOST, KEPT],
                                    "oracle": [KEPT] * 4, "no_ftc": [LOST] * 4})
    tiny = str(CAMPAIGNS / "tiny.yaml")
    monkeypatch.setattr(td, "SETS", (("grid", tiny, "ran"), ("held-out", tiny, "later")))
    monkeypatch.setattr(td, "REPO_ROOT", tmp_path)
    sets, skipped = td.default_sets()
    assert [s[0] for s in sets] == ["grid"] and [s[0] for s in skipped] == ["held-out"]
    page = td.write_page(sets, tmp_path / "p.md", new="oracle", ref="paper", do_rerun=False,
                         plant="paper", skipped=skipped)
    text = page.read_text()
    assert "`later`: **not run yet**" in text and "held-out |" not in text


def test_beyond_range_cases_are_scored_by_loss_of_control_too():
    rows = [_row("paper", LOST, alpha=0.1), _row("oracle", BEYOND, alpha=0.1),  # holds
            _row("paper", LOST, alpha=0.2), _row("oracle", LOST, alpha=0.2),
            _row("paper", LOST, alpha=0.3), _row("oracle", KEPT, alpha=0.3),    # holds
            _row("paper", BEYOND, alpha=0.4), _row("oracle", LOST, alpha=0.4),  # regression
            _row("paper", UNSETTLED, alpha=0.5), _row("oracle", BEYOND, alpha=0.5)]
    f = td.figures(_cases(rows), "paper", "oracle")
    assert (f["ref_loses"], f["new_holds"], f["hold_regressions"]) == (3, 2, 1)
    assert f["new_keeps"] == 1  # control kept only where the verdict says so
    line = td.score_table(td.score(_cases(rows), "paper", "oracle"), "oracle", "paper")[2]
    assert "| 3 | 2 = 67 % | 1 |" in line


def test_the_figure_of_a_family_set_with_hold_events_has_no_grid_cells(tmp_path):
    rows = [_row(b, KEPT, rotor=4, alpha="hold", t_fault=2.5) for b in ("paper", "oracle")]
    rows += [_row(b, LOST, rotor=4, alpha=0.5, t_fault=2.5) for b in ("paper", "oracle")]
    frame = td.annotate(pd.DataFrame(rows), "held-out", "x.yaml")
    path = td.write_figure(frame, tmp_path / "f.png", None, plant="realistic",
                           panels=("paper", "oracle"))
    assert path.stat().st_size > 5_000  # the hold rows are left out, not a ValueError
    only_hold = td.annotate(pd.DataFrame(rows[:2]), "held-out", "x.yaml")
    assert td.write_figure(only_hold, tmp_path / "g.png", None, plant="realistic",
                           panels=("paper", "oracle")).exists()
