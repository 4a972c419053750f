"""A run is whole or clearly not: stops, output folders, outcomes (issue 9).

Subprocess tests send real signals to ``python -m quadftc_pyomo run``; the
in-process ones check the same rules through :func:`quadftc_pyomo.runner.run`.
"""

import contextlib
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
import time
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from quadftc_pyomo import stops
from quadftc_pyomo.atomic import finite_json
from quadftc_pyomo.errors import UserError
from quadftc_pyomo.outcome import Outcome, exit_code, grade
from quadftc_pyomo.run_folder import OutputError
from quadftc_pyomo.runner import WriteError, run
from quadftc_pyomo.scenario import dump_scenario, load_scenario
from quadftc_pyomo.simulation import simulate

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


def _start(scenario: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([PY, "-m", "quadftc_pyomo", "run", str(scenario), "--out", str(out),
                             "--no-figures", "--quiet", *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_running(out: Path, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    """Until the run holds its lock and has started flying (its staging folder exists)."""
    t0 = time.monotonic()
    while not list(out.parent.glob(f".{out.name}.staging-*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


# ------------------------------------------------------------------ stops
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_at_random_points_ends_the_run_marked_interrupted(tmp_path, sig, code):
    scenario = _long_scenario(tmp_path)
    rng = random.Random(sig)
    for k in range(2):
        out = tmp_path / f"out{k}"
        proc = _start(scenario, out)
        _wait_running(out, proc)
        time.sleep(1.0 + rng.uniform(0.0, 1.5))  # after model building, inside the flight
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == code, err
        assert "Traceback" not in err and "interrupted" in err
        s = _strict(out / "summary.json")
        assert s["outcome"] == "interrupted" and s["t_end_s"] < 30.0
        # an interrupt is never counted as a solver failure
        assert s["nmpc"]["healthy"]["solver_failures"] == 0
        assert (out / "log.csv").read_text().count("\n") == 1 + s["nmpc"]["healthy"]["n"]


def test_a_second_signal_while_writing_destroys_nothing(tmp_path):
    scenario = _long_scenario(tmp_path, duration=60.0)
    out = tmp_path / "out"
    proc = _start(scenario, out)
    _wait_running(out, proc)
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    for _ in range(5):  # more Ctrl-C's while it stops and writes
        time.sleep(0.02)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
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
        t0 = time.perf_counter()
        statuses = []
        with pytest.raises(stops.StopRequested) as info:
            for _ in range(200):  # each solve stops at max_iter or the signal
                solver(x0=np.linspace(0, 3, 300), lbg=-1, ubg=1)
                statuses.append(solver.stats()["return_status"])
                stops.check()
        assert info.value.signum == signal.SIGINT
        assert time.perf_counter() - t0 < 20.0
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
def test_two_runs_cannot_share_a_folder(tmp_path):
    scenario = _long_scenario(tmp_path)
    out = tmp_path / "shared"
    first = _start(scenario, out)
    try:
        _wait_running(out, first)
        second = subprocess.run([PY, "-m", "quadftc_pyomo", "run", str(scenario), "--out",
                                 str(out), "--quiet"], cwd=ROOT, capture_output=True, text=True,
                                timeout=60)
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "another run is writing" in lines[0]
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert _strict(out / "summary.json")["scenario"] == "long"


@pytest.mark.parametrize("case", ["file", "under_file", "foreign", "empty_string"])
def test_unusable_out_is_refused_before_simulating(tmp_path, case):
    target = {"file": tmp_path / "f.txt", "under_file": tmp_path / "f.txt" / "sub",
              "foreign": tmp_path / "mine", "empty_string": ""}[case]
    (tmp_path / "f.txt").write_text("keep me")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("keep me too")
    t0 = time.perf_counter()
    proc = subprocess.run([PY, "-m", "quadftc_pyomo", "run", str(NOMINAL), "--out", str(target),
                           "--quiet"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert time.perf_counter() - t0 < 15.0  # refused at once, not after the flight
    assert (tmp_path / "f.txt").read_text() == "keep me"
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "keep me too"
    assert not list(tmp_path.glob(".*staging*"))


@contextlib.contextmanager
def _tmpfs(path: Path, options: str):
    """A tmpfs mounted at ``path`` for the block (root only; the test is skipped otherwise)."""
    path.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs",
                                           str(path)], capture_output=True).returncode != 0:
        pytest.skip(f"cannot mount a tmpfs ({options}) here")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


def test_read_only_filesystem_is_refused(tmp_path):
    with _tmpfs(tmp_path / "ro", "ro,size=64k") as ro:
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
    import quadftc_pyomo.run_folder as rf

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(rf.shutil, "disk_usage", lambda p: usage._replace(free=10_000))
    with pytest.raises(OutputError, match="not enough free space"):
        run(load_scenario(NOMINAL), tmp_path / "out", duration=0.05)


def test_full_small_disk_keeps_the_data_and_warns_for_the_figures(tmp_path, monkeypatch):
    # the figures fail with ENOSPC: a warning, and every data file is there
    import quadftc_pyomo.figures as figs

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(figs, "run_figures", full)
    res = run(load_scenario(NOMINAL), tmp_path / "out", duration=0.05)
    assert any("No space left" in w for w in res.warnings)
    assert _strict(tmp_path / "out" / "summary.json")["outcome"] == "completed"


def test_real_full_filesystem_gives_one_line_and_keeps_what_was_written(tmp_path):
    with _tmpfs(tmp_path / "small", "size=3200k") as small:
        (small / "ballast").write_bytes(b"\0" * 200_000)  # leave less than the figures need
        proc = subprocess.run([PY, "-m", "quadftc_pyomo", "run", str(NOMINAL), "--out",
                               str(small / "out"), "--duration", "0.5", "--quiet"], cwd=ROOT,
                              capture_output=True, text=True, timeout=120)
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
    proc = subprocess.run([PY, "-m", "quadftc_pyomo", "run", str(path), "--out",
                           str(tmp_path / "o"), "--no-figures", "--quiet"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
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
    from quadftc_pyomo.ftc import FaultTolerantController
    from quadftc_pyomo.modes import Mode

    ctrl = FaultTolerantController.from_scenario(load_scenario(NOMINAL))
    solver = ctrl.attitude._solver("healthy")
    real = solver.solve

    def cut_short(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # the handler runs between these bytecodes
                time.sleep(0.001)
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
    proc = subprocess.run([PY, "-m", "quadftc_pyomo", "run", str(NOMINAL), "--duration", "0.001",
                           "--out", str(tmp_path / "o")], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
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
            time.sleep(0.05)  # the handler runs: it only notes the signal
            assert stops.requested() == signal.SIGINT
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_drivers_of_many_runs_stop_on_an_interrupted_run(monkeypatch, capsys):
    import pickle

    from quadftc_pyomo import reproduce
    from quadftc_pyomo.simulation import raise_if_interrupted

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
