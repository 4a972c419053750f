"""``python -m quadftc_pyomo.outputs.figures DIR`` rebuilds a run's figures from its stored
files."""

import json
import shutil
from pathlib import Path

from quadftc_pyomo.outputs.figures import main
from quadftc_pyomo.outputs.summary import SCHEMA_VERSION

RUN = Path(__file__).resolve().parent.parent / "results" / "alpha_change"


def _stored_run(tmp_path: Path) -> Path:
    out = tmp_path / "run"
    out.mkdir()
    for name in ("log.csv", "fdi.csv", "summary.json"):
        shutil.copy(RUN / name, out / name)
    return out


def test_figures_are_rebuilt_from_stored_results(tmp_path, capsys):
    out = _stored_run(tmp_path)
    assert main([str(out)]) == 0
    written = {Path(line).name for line in capsys.readouterr().out.split()}
    assert written == {"fig3_rotor_speeds.png", "fig4_residuals.png", "fig5_torques.png",
                       "fig6_position.png", "fig7_nmpc_time.png", "attitude.png"}
    assert all((out / name).stat().st_size > 0 for name in written)


def test_a_summary_of_another_schema_version_is_one_clear_line(tmp_path, capsys):
    out = _stored_run(tmp_path)
    old = json.loads((out / "summary.json").read_text())
    del old["schema_version"]  # version 1 had no key and called the fault mode "faulty"
    old["nmpc"]["faulty"] = old["nmpc"].pop("fault")
    (out / "summary.json").write_text(json.dumps(old))
    assert main([str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "summary.json" in err
    assert f"schema_version 1, this package reads {SCHEMA_VERSION}" in err
