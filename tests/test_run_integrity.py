"""A run is whole or clearly not: stops, output folders, outcomes.

One test sends a real signal from outside to ``python -m quadftc_pyomo run``, paused
at a known step by ``tests.support.paused_run``; the others send signals to this
process at a chosen step, run the command line in this process, or check the same
rules through :func:`quadftc_pyomo.runner.run`.
"""

import errno
import fcntl
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from quadftc_pyomo import stops
from quadftc_pyomo.atomic import finite_json
from quadftc_pyomo.errors import UserError
from quadftc_pyomo.loop.outcome import Outcome, exit_code, grade
from quadftc_pyomo.loop.simulation import simulate
from quadftc_pyomo.outputs.run_folder import OutputError
from quadftc_pyomo.runner import WriteError, run
from quadftc_pyomo.spec.scenario import dump_scenario, load_scenario
from tests.conftest import run_cli, tmpfs

ROOT = Path(__file__).resolve().parent.parent
NOMINAL = ROOT / "scenarios" / "nominal.yaml"
PY = sys.executable


def _strict(path: Path) -> dict:
    def bad(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(path.read_text(), parse_constant=bad)


def _long_scenario(tmp_path: Path, duration: float = 30.0) -> Path:
    sc = load_scenario(NOMINAL)
    path = tmp_path / "long.yaml"
    dump_scenario(replace(sc, name="long", duration=duration), path)
    return path


def _paused(scenario: Path, out: Path, step: int, *extra: str) -> subprocess.Popen:
    """``python -m quadftc_pyomo run`` in a real process, paused at plant step ``step``."""
    proc = subprocess.Popen([PY, "-m", "tests.support.paused_run", str(step), "run", str(scenario),
                             "--out", str(out), "--no-figures", "--quiet", *extra], cwd=ROOT,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    line = proc.stdout.readline()
    assert line.strip() == f"paused at step {step}", (line, proc.communicate())
    return proc


def _signal_at_step(sig: int, step: int):
    """A ``ClosedLoop.step`` that sends ``sig`` to this process at plant step ``step``."""
    from quadftc_pyomo.loop import simulation

    real = simulation.ClosedLoop.step

    def step_fn(self, n):
        if n == step:
            os.kill(os.getpid(), sig)
        return real(self, n)

    return step_fn


# ------------------------------------------------------------------ stops
def test_a_signal_from_outside_ends_a_real_run_marked_interrupted_and_holds_the_lock(tmp_path):
    # the one contract that needs a real process: SIGTERM sent by another process to
    # `python -m quadftc_pyomo run`, at a random step inside the flight; while it is
    # paused there, a second run into the same folder is refused at once
    scenario = _long_scenario(tmp_path)
    out = tmp_path / "shared"
    step = random.Random(15).randrange(100, 2000)
    proc = _paused(scenario, out, step)
    try:
        second = run_cli("run", scenario, "--out", out, "--quiet")
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "another run is writing" in lines[0]
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate("\n", timeout=120)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "interrupted" in err
    s = _strict(out / "summary.json")
    assert s["outcome"] == "interrupted" and s["scenario"] == "long"
    assert s["t_end_s"] == pytest.approx(step / 1000.0, abs=0.011)
    assert s["nmpc"]["healthy"]["solver_failures"] == 0  # never counted as a failure
    assert (out / "log.csv").read_text().count("\n") == 1 + s["nmpc"]["healthy"]["n"]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_at_random_steps_ends_the_run_marked_interrupted(tmp_path, monkeypatch, sig, code):
    from quadftc_pyomo.loop import simulation

    scenario = _long_scenario(tmp_path)
    rng = random.Random(sig)
    for k in range(2):
        step = rng.randrange(1, 400)
        monkeypatch.setattr(simulation.ClosedLoop, "step", _signal_at_step(sig, step))
        out = tmp_path / f"out{k}"
        res = run_cli("run", scenario, "--out", out, "--no-figures", "--quiet")
        assert res.returncode == code, res.stderr
        assert "Traceback" not in res.stderr and "interrupted" in res.stderr
        s = _strict(out / "summary.json")
        assert s["outcome"] == "interrupted" and s["t_end_s"] < 30.0
        assert s["t_end_s"] <= step / 1000.0 + 1e-9  # stopped at the step it came in
        # an interrupt is never counted as a solver failure
        assert s["nmpc"]["healthy"]["solver_failures"] == 0
        assert (out / "log.csv").read_text().count("\n") == 1 + s["nmpc"]["healthy"]["n"]
        monkeypatch.undo()


def test_a_second_signal_while_writing_destroys_nothing(tmp_path, monkeypatch):
    import quadftc_pyomo.runner as runner_mod
    from quadftc_pyomo.loop import simulation

    scenario = _long_scenario(tmp_path, duration=60.0)
    out = tmp_path / "out"
    monkeypatch.setattr(simulation.ClosedLoop, "step", _signal_at_step(signal.SIGINT, 150))
    real_write = runner_mod.atomic_write_text
    sent = []

    def write_under_fire(*args, **kwargs):  # more Ctrl-C's while it stops and writes
        os.kill(os.getpid(), signal.SIGINT)
        sent.append(args[0])
        return real_write(*args, **kwargs)

    monkeypatch.setattr(runner_mod, "atomic_write_text", write_under_fire)
    res = run_cli("run", scenario, "--out", out, "--no-figures", "--quiet")
    assert res.returncode == 130, res.stderr
    assert len(sent) >= 2  # signals did arrive during the writing
    s = _strict(out / "summary.json")
    assert s["outcome"] == "interrupted"
    for name in ("log.csv", "fdi.csv", "config.yaml", "manifest.json"):
        assert (out / name).stat().st_size > 0


def test_a_signal_inside_ipopt_cuts_the_solve_and_is_not_lost():
    # a long solve: CasADi checks for signals inside IPOPT's callbacks; the handler's
    # exception makes IPOPT return early, and check() raises the stop from Python
    x = ca.SX.sym("x", 300)
    g = ca.vertcat(*[x[i] * x[i + 1] for i in range(299)])
    nlp = {"x": x, "f": ca.sumsqr(x - 1) + ca.sum1(ca.sin(x) ** 4), "g": g}
    solver = ca.nlpsol("long", "ipopt", nlp, {"print_time": False, "error_on_fail": False,
                                              "ipopt": {"print_level": 0, "sb": "yes",
                                                        "max_iter": 100000, "tol": 1e-300}})
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    with stops.StopGuard():
        stops.arm()
        timer.start()
        statuses = []
        with pytest.raises(stops.StopRequested) as info:
            for _ in range(200):  # each solve stops at max_iter or the signal
                solver(x0=np.linspace(0, 3, 300), lbg=-1, ubg=1)
                statuses.append(solver.stats()["return_status"])
                stops.check()
        assert info.value.signum == signal.SIGINT
        assert len(statuses) < 200  # the signal ended the loop, not its count
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_stop_during_a_run_is_an_interrupt_not_a_failure():
    sc = load_scenario(NOMINAL)

    def signal_halfway(frac):
        if frac >= 0.5 and stops.requested() is None:
            os.kill(os.getpid(), signal.SIGTERM)

    res = simulate(sc, duration=0.4, progress=signal_halfway)
    assert res.outcome is Outcome.INTERRUPTED and res.stop_signal == signal.SIGTERM
    assert 0 < len(res.log) < 40 and not res.log["nmpc_fallback"].any()
    assert exit_code(res.outcome, res.stop_signal) == 143


# ------------------------------------------------------------------ run folders
@pytest.mark.parametrize("case", ["file", "under_file", "foreign", "empty_string"])
def test_unusable_out_is_refused_before_simulating(tmp_path, monkeypatch, case):
    target = {"file": tmp_path / "f.txt", "under_file": tmp_path / "f.txt" / "sub",
              "foreign": tmp_path / "mine", "empty_string": ""}[case]
    (tmp_path / "f.txt").write_text("keep me")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("keep me too")
    from quadftc_pyomo.loop import simulation

    def no_flight(self):
        raise AssertionError("flew before checking the output folder")

    monkeypatch.setattr(simulation.ClosedLoop, "run", no_flight)  # refused before the flight
    monkeypatch.chdir(tmp_path)
    proc = run_cli("run", NOMINAL, "--out", target, "--quiet")
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert (tmp_path / "f.txt").read_text() == "keep me"
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "keep me too"
    assert not list(tmp_path.glob(".*staging*"))


def test_read_only_filesystem_is_refused(tmp_path):
    with tmpfs(tmp_path / "ro", "ro,size=64k") as ro:
        with pytest.raises(OutputError, match="Read-only file system"):
            run(load_scenario(NOMINAL), ro / "out", duration=0.05)


def test_previous_run_is_replaced_whole_and_partial_runs_go_beside(tmp_path, monkeypatch):
    import quadftc_pyomo.runner as runner_mod

    sc = load_scenario(NOMINAL)
    out = tmp_path / "run"
    first = run(sc, out, duration=0.1, figures=False)
    assert first.folder == out.absolute()
    (out / "stale.png").write_text("from an earlier run")
    run(sc, out, duration=0.05, figures=False)  # completed: replaces the folder whole
    assert not (out / "stale.png").exists()
    assert _strict(out / "summary.json")["t_end_s"] == pytest.approx(0.04)

    def interrupted(*args, **kwargs):
        def stop(frac):
            raise KeyboardInterrupt

        return simulate(*args, **{**kwargs, "progress": stop})

    monkeypatch.setattr(runner_mod, "simulate", interrupted)
    # an interrupted re-run never replaces the completed run ...
    partial = run(sc, out, duration=0.1, figures=False)
    assert partial.outcome is Outcome.INTERRUPTED
    assert partial.folder == out.absolute().with_name("run.interrupted")
    assert _strict(partial.folder / "summary.json")["outcome"] == "interrupted"
    assert _strict(out / "summary.json")["outcome"] == "completed"
    # ... unless forced
    forced = run(sc, out, duration=0.1, figures=False, force=True)
    assert forced.folder == out.absolute()
    assert _strict(out / "summary.json")["outcome"] == "interrupted"


def test_no_space_for_the_logs_is_refused_before_simulating(tmp_path, monkeypatch):
    import quadftc_pyomo.outputs.run_folder as rf

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(rf.shutil, "disk_usage", lambda p: usage._replace(free=10_000))
    with pytest.raises(OutputError, match="not enough free space"):
        run(load_scenario(NOMINAL), tmp_path / "out", duration=0.05)


def test_full_small_disk_keeps_the_data_and_warns_for_the_figures(tmp_path, monkeypatch):
    # the figures fail with ENOSPC: a warning, and every data file is there
    import quadftc_pyomo.outputs.figures as figs

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(figs, "run_figures", full)
    res = run(load_scenario(NOMINAL), tmp_path / "out", duration=0.05)
    assert any("No space left" in w for w in res.warnings)
    assert _strict(tmp_path / "out" / "summary.json")["outcome"] == "completed"


def test_real_full_filesystem_gives_one_line_and_keeps_what_was_written(tmp_path):
    with tmpfs(tmp_path / "small", "size=3200k") as small:
        (small / "ballast").write_bytes(b"\0" * 200_000)  # leave less than the figures need
        proc = run_cli("run", NOMINAL, "--out", small / "out", "--duration", "0.5", "--quiet")
        assert "Traceback" not in proc.stderr
        if proc.returncode == 0:  # the data fitted, a figure did not
            assert "warning: figures not written" in proc.stderr
            assert _strict(small / "out" / "summary.json")["outcome"] == "completed"
        else:
            assert proc.returncode in (2, 5), proc.stderr
            assert len(proc.stderr.strip().splitlines()) == 1


def test_write_failure_of_data_is_an_error_naming_the_staging_folder(tmp_path, monkeypatch):
    import quadftc_pyomo.runner as runner_mod

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(runner_mod, "atomic_write_text", full)
    with pytest.raises(WriteError, match=r"disk full.*staging") as info:
        run(load_scenario(NOMINAL), tmp_path / "out", duration=0.05, figures=False)
    assert info.value.exit_code == 5 and isinstance(info.value, UserError)


# ------------------------------------------------------------------ outcomes
def test_strict_json_replaces_non_finite_values_with_the_reason():
    clean, undefined = finite_json({"a": 1.0, "b": {"c": math.nan, "d": [1.0, math.inf]},
                                    "e": np.float64("nan")})
    assert clean == {"a": 1.0, "b": {"c": None, "d": [1.0, None]}, "e": None}
    assert set(undefined) == {"b.c", "b.d[1]", "e"}
    json.dumps(clean, allow_nan=False)


def test_grade_marks_runs_that_fell_back_or_lost_the_residual():
    ok = np.zeros(100, bool)
    assert grade(ok, np.ones(10)) == (Outcome.COMPLETED, "")
    few = ok.copy()
    few[:5] = True  # exactly the documented 5 %: still completed
    assert grade(few, np.ones(10))[0] is Outcome.COMPLETED
    many = ok.copy()
    many[:6] = True
    assert grade(many, np.ones(10))[0] is Outcome.DEGRADED
    out, why = grade(ok, np.array([1.0, np.nan]))
    assert out is Outcome.DEGRADED and "not finite on 1 sample" in why


def test_degraded_run_exits_4_from_the_command_line(tmp_path):
    sc = load_scenario(NOMINAL)
    ctrl = replace(sc.controller, ipopt=replace(sc.controller.ipopt, max_iter=1))
    path = tmp_path / "bad_solver.yaml"
    dump_scenario(replace(sc, name="bad_solver", duration=0.2, controller=ctrl), path)
    proc = run_cli("run", path, "--out", tmp_path / "o", "--no-figures", "--quiet")
    assert proc.returncode == 4, proc.stderr
    s = _strict(tmp_path / "o" / "summary.json")
    assert s["outcome"] == "degraded" and "fell back" in s["outcome_detail"]


def test_exit_codes_are_distinct_per_outcome():
    codes = {exit_code(o, signal.SIGINT) for o in Outcome}
    assert len(codes) == len(Outcome)
    assert exit_code(Outcome.INTERRUPTED, signal.SIGTERM) == 143
    assert exit_code(Outcome.COMPLETED) == 0


def test_lock_is_released_after_a_run(tmp_path):
    out = tmp_path / "out"
    run(load_scenario(NOMINAL), out, duration=0.05, figures=False)
    fd = os.open(tmp_path / ".out.lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # would raise if still held
    finally:
        os.close(fd)


def test_controller_turns_a_solve_cut_short_by_a_signal_into_a_stop(monkeypatch):
    # what CasADi does when the signal lands inside IPOPT: the handler's exception is
    # swallowed and the solve returns a failure; the controller must stop, not fall back
    from quadftc_pyomo.control.ftc import FaultTolerantController
    from quadftc_pyomo.control.modes import Mode

    ctrl = FaultTolerantController.from_scenario(load_scenario(NOMINAL))
    solver = ctrl.attitude._solver("healthy")
    real = solver.solve

    def cut_short(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100_000):  # the handler runs between these bytecodes
                pass
        except stops.StopRequested:
            pass
        return real(*args, **kwargs)

    monkeypatch.setattr(solver, "solve", cut_short)
    with stops.StopGuard():
        stops.arm()
        with pytest.raises(stops.StopRequested):
            ctrl.attitude.step(Mode(), np.zeros(3), np.zeros(3), np.zeros(3), 0.27)
    assert ctrl.attitude.counts["fallbacks"] == 0


def test_duration_override_shorter_than_a_control_step_is_refused(tmp_path):
    proc = run_cli("run", NOMINAL, "--duration", "0.001", "--out", tmp_path / "o")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: --duration 0.001: must be at least one attitude period (1 / attitude_hz = "
        "0.01 s), or no control step is run; got 0.001"]
    assert not (tmp_path / "o").exists()


def test_a_signal_after_the_run_is_honoured_when_the_guard_is_left():
    # not armed (the run is over, its results are being made): noted, then re-delivered
    with pytest.raises(KeyboardInterrupt):
        with stops.StopGuard():
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100_000):  # the handler runs between bytecodes: it only notes it
                if stops.requested() is not None:
                    break
            assert stops.requested() == signal.SIGINT
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_drivers_of_many_runs_stop_on_an_interrupted_run(monkeypatch, capsys):
    import pickle

    from quadftc_pyomo import reproduce
    from quadftc_pyomo.loop.simulation import raise_if_interrupted

    def stop(frac):
        raise KeyboardInterrupt

    res = simulate(load_scenario(NOMINAL), duration=0.1, progress=stop)
    with pytest.raises(stops.StopRequested) as info:
        raise_if_interrupted(res)
    assert pickle.loads(pickle.dumps(info.value)).signum == signal.SIGINT  # crosses processes
    assert raise_if_interrupted(simulate(load_scenario(NOMINAL), duration=0.05)) is not None

    def interrupted_run_all(*args, **kwargs):
        raise stops.StopRequested(signal.SIGTERM)

    monkeypatch.setattr(reproduce, "run_all", interrupted_run_all)
    assert reproduce.main(["--out", "unused"]) == 143
    assert "interrupted by SIGTERM" in capsys.readouterr().err


def test_a_folder_filled_by_something_else_during_the_run_is_not_deleted(tmp_path, monkeypatch):
    import quadftc_pyomo.runner as runner_mod

    out = tmp_path / "out"
    real = runner_mod.simulate

    def meanwhile(*args, **kwargs):
        res = real(*args, **kwargs)
        out.mkdir()
        (out / "notes.txt").write_text("written by hand during the run")
        return res

    monkeypatch.setattr(runner_mod, "simulate", meanwhile)
    with pytest.raises(OutputError, match="filled by something else"):
        run(load_scenario(NOMINAL), out, duration=0.05, figures=False)
    assert (out / "notes.txt").read_text() == "written by hand during the run"
    staged = list(tmp_path.glob(".out.staging-*"))
    assert staged and (staged[0] / "summary.json").exists()  # the results are kept
