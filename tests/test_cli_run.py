"""`python -m quadftc_pyomo run` (in this process): bad input, output files, atomic writes."""

import json
from pathlib import Path

import pandas as pd
import pytest

from quadftc_pyomo.atomic import atomic_write_text
from quadftc_pyomo.loop.simulation import LOG_COLUMNS
from quadftc_pyomo.spec.scenario import load_scenario
from tests.conftest import run_cli as _cli

ROOT = Path(__file__).resolve().parent.parent


def _plotted_share(png: Path) -> float:
    """Share of coloured pixels of a figure: its data lines (axes, ticks and text are grey).

    A figure without data (empty axes, a blank canvas, a file that is not an image)
    gives 0 or fails to load; one plotted line across an axis gives about 2e-3.
    """
    import matplotlib.image as mpimg
    import numpy as np

    rgb = mpimg.imread(png)[..., :3]
    assert rgb.shape[0] > 300 and rgb.shape[1] > 300, rgb.shape
    return float(np.mean(rgb.max(axis=-1) - rgb.min(axis=-1) > 0.2))


def test_run_on_a_bad_file_exits_2_with_a_message(tmp_path):
    bad = tmp_path / "typo.yaml"
    bad.write_text("name: typo\nduraton: 4.0\n")
    res = _cli("run", str(bad), "--out", str(tmp_path / "out"))
    assert res.returncode == 2
    assert "typo.yaml" in res.stderr and "duraton" in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()


def test_run_on_a_missing_file_exits_2(tmp_path):
    res = _cli("run", str(tmp_path / "nope.yaml"))
    assert res.returncode == 2
    assert "nope.yaml" in res.stderr and "Traceback" not in res.stderr


def test_run_bad_duration_override_exits_2(tmp_path):
    res = _cli("run", ROOT / "scenarios/nominal.yaml", "--duration", "-1", "--out", str(tmp_path))
    assert res.returncode == 2 and "duration" in res.stderr
    assert "Traceback" not in res.stderr


def test_run_writes_every_output_file(tmp_path):
    out = tmp_path / "run"
    res = _cli("run", ROOT / "scenarios/alpha_change.yaml", "--duration", "0.3", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "completed" in res.stdout
    log = pd.read_csv(out / "log.csv")
    assert list(log.columns) == LOG_COLUMNS
    assert len(log) == 30  # 0.3 s at 100 Hz: one row per control step
    fdi = pd.read_csv(out / "fdi.csv")
    assert len(fdi) == 300  # 1 kHz
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "completed"
    for key in ("detections", "tracking", "nmpc", "wall_s"):
        assert key in summary
    assert set(summary["tracking"]) >= {"rms_m", "max_m"}
    for mode in ("healthy", "fault"):
        assert set(summary["nmpc"][mode]) >= {
            "n", "mean_ms", "median_ms", "p95_ms", "p99_ms", "max_ms", "solver_failures"}
    assert summary["nmpc"]["healthy"]["n"] == 30
    # the report prints the per-solve p99 of summary.json (docs/thrust_direction.md, real time)
    assert f"p99 {summary['nmpc']['healthy']['p99_ms']:.2f} ms" in res.stdout
    resolved = load_scenario(out / "config.yaml")  # the resolved scenario loads back
    assert resolved.duration == pytest.approx(0.3)
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"pyomo", "casadi", "numpy", "git_revision", "solver"} <= set(manifest)
    for fig in ("fig3_rotor_speeds", "fig4_residuals", "fig5_torques", "fig6_position",
                "fig7_nmpc_time"):
        assert _plotted_share(out / f"{fig}.png") > 1e-3, fig
    assert not list(out.glob(".*.tmp")), "temporary files left behind"


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(TypeError):
        atomic_write_text(target, 123)  # type: ignore[arg-type]  # fails mid-write
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_result_files_are_readable_by_everyone(tmp_path):
    path = atomic_write_text(tmp_path / "x.csv", "a,b\n")
    assert path.stat().st_mode & 0o777 == 0o644


def test_run_with_a_failing_solver_warns_and_keeps_results(tmp_path):
    sc = tmp_path / "fail.yaml"
    sc.write_text("name: fail\nduration: 0.2\ncontroller:\n  ipopt: {max_iter: 1}\n")
    out = tmp_path / "out"
    res = _cli("run", str(sc), "--out", str(out), "--no-figures")
    assert "Traceback" not in res.stderr
    assert "NMPC solve(s) failed" in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["nmpc"]["healthy"]["solver_failures"] > 0
    assert (out / "log.csv").exists()
