"""A stop signal at the edges of a run: during the start-up imports, after the last step,
and a --duration override that the feasibility check sees."""

import contextlib
import io
import json
import os
import signal
import sys
import types
from pathlib import Path

import pytest

import quadftc_pyomo.runner as runner
from quadftc_pyomo import __main__ as entry_point
from quadftc_pyomo import stops
from quadftc_pyomo.cli import main

ROOT = Path(__file__).resolve().parent.parent
NOMINAL = ROOT / "scenarios" / "nominal.yaml"


def _main(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([*map(str, args)])
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_after_the_last_step_leaves_a_completed_run_and_exit_0(tmp_path, monkeypatch,
                                                                        sig, name):
    real = runner.write_results

    def signal_while_writing(*args, **kwargs):  # after the last step, before summary.json
        os.kill(os.getpid(), sig)
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "write_results", signal_while_writing)
    out = tmp_path / "run"
    code, stdout, err = _main("run", NOMINAL, "--duration", "0.05", "--out", out,
                              "--no-figures", "--quiet")
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0 and summary["outcome"] == "completed"  # the same story in both
    assert f"note: {name} arrived after the run's last step" in err and "Traceback" not in err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # guard left cleanly


def test_a_signal_before_the_last_step_is_interrupted_and_exit_130(tmp_path, monkeypatch):
    real = runner.simulate

    def stopped(sc, **kwargs):
        def stop(frac):
            os.kill(os.getpid(), signal.SIGINT)

        return real(sc, **{**kwargs, "progress": stop})

    monkeypatch.setattr(runner, "simulate", stopped)
    out = tmp_path / "run"
    code, _, err = _main("run", NOMINAL, "--duration", "0.05", "--out", out, "--no-figures",
                         "--quiet", "--force")
    summary = json.loads((out / "summary.json").read_text())
    assert code == 130 and summary["outcome"] == "interrupted" and "note:" not in err


@pytest.mark.parametrize("exc, code", [(KeyboardInterrupt(), 130),
                                       (stops.StopRequested(signal.SIGTERM), 143)])
def test_a_stop_while_the_command_line_imports_is_one_line(monkeypatch, capsys, exc, code):
    class Importing(types.ModuleType):
        def __getattr__(self, name):
            raise exc

    monkeypatch.setitem(sys.modules, "quadftc_pyomo.cli", Importing("quadftc_pyomo.cli"))
    monkeypatch.setattr(signal, "signal", lambda *a: None)  # keep the test's own handlers
    assert entry_point.entry() == code
    assert capsys.readouterr().err == "interrupted\n"


def test_sigterm_at_start_up_raises_a_stop_not_a_silent_death(monkeypatch):
    installed = {}
    monkeypatch.setattr(signal, "signal", lambda sig, h: installed.setdefault(sig, h))
    stops.startup_handlers()
    with pytest.raises(stops.StopRequested) as info:
        installed[signal.SIGTERM](signal.SIGTERM, None)
    assert info.value.signum == signal.SIGTERM


def test_a_stop_while_parsing_arguments_is_caught(monkeypatch, capsys):
    import quadftc_pyomo.cli as cli

    def parser():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", parser)
    assert cli.main(["validate", "x"]) == 130 and "interrupted" in capsys.readouterr().err


def test_a_duration_override_is_checked_for_feasibility_on_the_run_flown(tmp_path):
    from quadftc_pyomo.spec.scenario import dump_scenario, load_scenario, scenario_from_dict

    sc = scenario_from_dict({"name": "late", "duration": 1.0, "trajectory": {
        "kind": "steps", "params": {"start": [0, 0, 1], "moves": [
            {"axis": "x", "t0": 1.5, "T": 0.3, "D": 1.0}]}}})  # flyable only before 1.5 s
    path = tmp_path / "late.yaml"
    dump_scenario(sc, path)
    code, _, err = _main("run", path, "--duration", "3", "--out", tmp_path / "o", "--quiet")
    assert code == 2 and "--duration 3: trajectory: not flyable" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
    for bad in ("-inf", "inf", "nan", "0"):
        code, _, err = _main("run", path, f"--duration={bad}", "--out", tmp_path / "o")
        assert code == 2 and "--duration must be" in err
    assert load_scenario(path).duration == 1.0
