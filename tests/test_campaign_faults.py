"""Every case has a row or the campaign says why: signals to workers, dead and orphaned
workers, exit codes, bounds before work, one-line messages for bad campaign values."""

import json
import os
import select
import signal
import subprocess
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadftc_pyomo.cli import main
from quadftc_pyomo.loop.outcome import Outcome
from quadftc_pyomo.studies.campaign import command, engine, pool, spec, worker
from quadftc_pyomo.studies.campaign.cases import expand
from quadftc_pyomo.studies.campaign.spec import MAX_CASES, campaign_from_dict, load_campaign
from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "campaigns" / "tiny.yaml"
BASE = "name: x\nbase: {name: x, duration: 1.0, trajectory: {kind: paper}}\n"


def _cli(*args) -> tuple[int, str, str]:
    res = run_cli("campaign", *args)
    return res.returncode, res.stdout, res.stderr


class _Rows:
    """Rows without simulating: ``outcome`` per case, or no row at all for ``skip``."""

    def __init__(self, outcome="completed", skip=()):
        self.outcome, self.skip, self.seen = outcome, set(skip), []

    def run(self, tasks, on_row, on_start=None, stop=lambda: False):
        for h, _, _ in tasks:
            self.seen.append(h)
            if len(self.seen) - 1 not in self.skip:
                on_row(h, {"outcome": self.outcome, "loss_of_control": False, "wall_s": 0.0,
                           "error": "boom" if self.outcome == "error" else None})
        return True


# ------------------------------------------------------------------ a signal to a worker
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_run_stopped_inside_its_worker_is_an_error_row(monkeypatch, sig):
    import quadftc_pyomo.runner as runner

    stopped = SimpleNamespace(outcome=Outcome.INTERRUPTED, stop_signal=int(sig),
                              detail=f"stopped by signal {int(sig)} at t = 0.120 s")
    monkeypatch.setattr(runner, "run", lambda *a, **k: stopped)
    case = expand(load_campaign(TINY))[0]
    row = worker.run_case(case.scenario)
    assert row["outcome"] == "error" and signal.Signals(sig).name in row["error"]
    assert "t = 0.120 s" in row["outcome_detail"] and row["wall_s"] >= 0.0


class _FakeProc:
    def __init__(self, exitcode):
        self.exitcode, self.pid, self.sentinel = exitcode, 1, object()

    def is_alive(self):
        return False

    def join(self, timeout=None):
        pass

    def kill(self):
        pass


class _FakeConn:
    def __init__(self, fail_send=False):
        self.fail_send, self.sent = fail_send, []

    def poll(self):
        return False

    def send(self, obj):
        if self.fail_send:
            raise BrokenPipeError("the worker is gone")
        self.sent.append(obj)

    def close(self):
        pass


@pytest.mark.parametrize("code, name", [(-signal.SIGKILL, "SIGKILL"),
                                        (-signal.SIGTERM, "SIGTERM"),
                                        (-signal.SIGINT, "SIGINT"), (-signal.SIGHUP, "SIGHUP"),
                                        (-signal.SIGSEGV, "SIGSEGV"), (3, "exit code 3")])
def test_a_worker_that_dies_by_any_signal_is_its_case_s_error_row(monkeypatch, code, name):
    p = pool.LocalPool(1)
    monkeypatch.setattr(p, "_start", lambda: pool._Worker(_FakeProc(None), _FakeConn()))
    w = pool._Worker(_FakeProc(code), _FakeConn(), task=("h1", 0.0, None))
    got = []
    p._collect(w, [w.proc.sentinel], lambda h, row: got.append((h, row)))
    ((h, row),) = got
    assert h == "h1" and row["outcome"] == "error" and name in row["error"]
    assert w.task is None and w.dead.exitcode == code  # a fresh worker took the slot


def test_a_worker_that_died_while_idle_is_replaced_before_its_next_case(monkeypatch):
    p = pool.LocalPool(1)
    fresh = pool._Worker(_FakeProc(None), _FakeConn())
    monkeypatch.setattr(p, "_start", lambda: fresh)
    w = pool._Worker(_FakeProc(-signal.SIGTERM), _FakeConn(fail_send=True))
    started = []
    p._hand(w, ("h2", {"s": 1}, "src"), lambda h, pid: started.append(h))
    assert fresh.conn.sent == [({"s": 1}, "src")] and started == ["h2"] and w.task[0] == "h2"


def test_one_real_worker_stopped_by_sigterm_gives_an_error_row(tmp_path):
    # one worker process: SIGTERM as soon as it holds the case
    c = campaign_from_dict({"name": "one", "base": {"name": "one", "duration": 1.0,
                                                     "trajectory": {"kind": "paper"}},
                            "duration_after_fault": 0.05,
                            "axes": {"rotor": [1], "alpha": [0.55], "fault_time": [0.3]}},
                           "one.yaml")  # fmt: skip
    sent = []

    def on_start(h, pid):
        os.kill(pid, signal.SIGTERM)
        sent.append(h)

    run = engine.run_campaign(c, tmp_path, workers=1, on_start=on_start)
    assert sent and len(run.rows) == 1 and run.n_crashed == 1 and run.missing == 0
    assert "SIGTERM" in run.rows["error"].iloc[0]


# ------------------------------------------------------------------ orphaned workers
def test_an_orphaned_worker_exits_quietly(monkeypatch):
    r, wfd = os.pipe()  # the parent's sentinel: ready when its end closes
    exited = threading.Event()
    codes = []

    def exit_now(code):
        codes.append(code)
        exited.set()

    worker.watch_parent(r, exit_now)
    assert not exited.is_set()
    os.close(wfd)  # the parent is gone
    assert exited.wait(10) and codes == [0]
    os.close(r)

    class Gone:  # the campaign's end of the pipe is closed when the row is ready
        def __init__(self):
            self.tasks = [({"s": 1}, "src")]

        def recv(self):
            if self.tasks:
                return self.tasks.pop()
            raise EOFError

        def send(self, row):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(worker, "run_case", lambda s, src: {"outcome": "completed"})
    worker.serve(Gone())  # returns, no BrokenPipeError traceback


DRIVER = """
import sys
from quadftc_pyomo.studies.campaign.engine import run_campaign
from quadftc_pyomo.studies.campaign.spec import load_campaign
def on_start(h, pid):
    print(pid, flush=True)
run_campaign(load_campaign(sys.argv[1]), sys.argv[2], workers=2, on_start=on_start)
"""


@pytest.mark.slow
def test_workers_exit_quietly_when_their_campaign_is_killed(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", DRIVER, str(TINY), str(tmp_path / "c")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pids = [int(proc.stdout.readline()), int(proc.stdout.readline())]  # both hold a case
    fds = [os.pidfd_open(p) for p in pids]
    proc.kill()
    _, err = proc.communicate(timeout=60)  # EOF: the orphans, holding its stderr, are gone
    for fd in fds:
        assert select.select([fd], [], [], 30)[0], "an orphaned worker is still running"
        os.close(fd)
    assert "Traceback" not in err and "BrokenPipe" not in err, err


# ------------------------------------------------------------------ exit codes
def test_exit_codes_of_the_campaign(tmp_path, monkeypatch):
    for outcome, skip, code in (("completed", (), 0), ("error", (), 5),
                                ("completed", (3, 7), 7)):
        monkeypatch.setattr(engine, "_executor", lambda *a, o=outcome, s=skip: _Rows(o, s))
        got, out, err = _cli(TINY, "--out", tmp_path / f"{outcome}{len(skip)}", "--no-report",
                             "--quiet")
        assert got == code, err
        if code == 7:
            assert "2 of 12 cases have no row" in err and "10/12" in out
    assert command.EXIT_CODES == {"complete": 0, "bad input": 2, "crashed": 5,
                                  "store not written": 6, "incomplete": 7}


# ------------------------------------------------------------------ bounds before work
def test_the_case_count_is_refused_from_the_axes_sizes_before_anything_is_built(tmp_path,
                                                                                 monkeypatch):
    import itertools

    def never(*a):
        raise AssertionError("the product was built")

    monkeypatch.setattr(itertools, "product", never)
    f = tmp_path / "big.yaml"
    f.write_text(BASE + "axes:\n  alpha: {start: 0, stop: 0.9999, step: 0.0001}\n"
                 "  fault_time: {start: 0.1, stop: 1.0999, step: 0.0001}\n"
                 "  seed: {start: 0, stop: 9999, step: 1}\n")
    code, _, err = _cli(f, "--out", tmp_path / "o")
    assert code == 2 and f"1000000000000 cases; at most {MAX_CASES}" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_the_estimated_time_is_printed_and_refused_over_the_bound_without_yes(tmp_path,
                                                                              monkeypatch):
    ran = _Rows()
    monkeypatch.setattr(engine, "_executor", lambda *a: ran)
    code, out, _ = _cli(TINY, "--out", tmp_path / "a", "--no-report", "--workers", "2")
    assert code == 0 and "12 of 12 cases to run; estimated" in out and "on 2 worker(s)" in out
    est = engine.estimate_seconds(expand(load_campaign(TINY)), 2)
    monkeypatch.setattr(command, "MAX_ESTIMATE_S", est / 2)
    ran.seen.clear()
    code, out, err = _cli(TINY, "--out", tmp_path / "b", "--no-report", "--workers", "2")
    assert code == 2 and "pass --yes" in err and not ran.seen
    assert not (tmp_path / "b").exists()  # refused before the store was made
    code, _, _ = _cli(TINY, "--out", tmp_path / "b", "--no-report", "--workers", "2", "--yes")
    assert code == 0 and len(ran.seen) == 12
    # the estimate follows the cost of a case: a longer run, a longer estimate
    sc = expand(load_campaign(TINY))[0].scenario
    assert engine.case_seconds({**sc, "duration": 2 * sc["duration"]}) == pytest.approx(
        2 * engine.case_seconds(sc))


# ------------------------------------------------------------------ one line per bad value
BAD = {
    "set_list": (BASE + "set: [1, 2]\naxes: {rotor: [1]}\n", "set: must be a mapping"),
    "set_text": (BASE + "set: abc\naxes: {rotor: [1]}\n", "set: must be a mapping"),
    "set_number_key": (BASE + "set: {1: 2}\naxes: {rotor: [1]}\n", "set: keys must be"),
    "set_bad_key": (BASE + "set: {'a..b': 2}\naxes: {rotor: [1]}\n", "not a key name"),
    "set_long_key": (BASE + "set: {" + "a." * 150 + "b: 1}\naxes: {rotor: [1]}\n",
                     "longer than 200"),
    "variant_number_key": (BASE + "axes: {variant: {a: {1: 2}}}\n", "axes.variant.a: keys"),
    "zip_list_name": (BASE + "axes: {rotor: [1, 2], alpha: [0.1, 0.2]}\nzip: [[[1], rotor]]\n",
                      "is not an axis"),
    "axis_bad_dotted": (BASE + "axes: {'rates..x': [1]}\n", "not a key name"),
    "range_overflow": (BASE + "axes: {seed: {start: 0, stop: 1e308, step: 1e-300}}\n",
                       "at most 10000 per axis"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_campaign_values_are_one_line_and_exit_2(tmp_path, name):
    text, words = BAD[name]
    f = tmp_path / f"{name}.yaml"
    f.write_text(text)
    code, _, err = _cli(f, "--out", tmp_path / "o")
    assert code == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and f.name in lines[0], lines


@pytest.mark.parametrize("args, words", [
    (("--compare-workers", "-1"), "--compare-workers must be in [0, 12] (the cases of this "
                                  "campaign)"),
    (("--compare-workers", "13"), "--compare-workers must be in [0, 12] (the cases of this "
                                  "campaign)"),
    (("--workers", "0"), "--workers must be in [1, 1024]"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, args, words):
    code, _, err = _cli(TINY, "--out", tmp_path / "o", *args)
    assert code == 2 and err.strip().splitlines() == [f"error: {words}, got {args[1]}"], err
    assert not (tmp_path / "o").exists()


def test_integer_range_axes_give_integers():
    c = campaign_from_dict({"name": "t", "base": {"name": "t", "duration": 1.0},
                            "axes": {"rotor": {"start": 1, "stop": 4, "step": 1},
                                     "alpha": {"start": 0.5, "stop": 0.6, "step": 0.1},
                                     "fault_time": [0.5]}}, "c.yaml")
    rotors = c.axes[0].values
    assert rotors == (1, 2, 3, 4) and all(type(r) is int for r in rotors)
    assert c.axes[1].values == (0.5, 0.6)
    assert [x.scenario["faults"][0]["rotor"] for x in expand(c)][::2] == [1, 2, 3, 4]
    assert spec.count_cases(c.axes, c.zips) == 8


def test_a_stop_in_the_pool_is_not_an_error_row(tmp_path, monkeypatch):
    # Ctrl-C to the campaign: the cases in flight get no row (a re-run redoes them), exit 130
    class Stopped:
        def run(self, tasks, on_row, on_start=None, stop=lambda: False):
            os.kill(os.getpid(), signal.SIGINT)
            assert stop()
            return False

    monkeypatch.setattr(engine, "_executor", lambda *a: Stopped())
    code, _, err = _cli(TINY, "--out", tmp_path / "c", "--no-report", "--quiet")
    assert code == 130 and "interrupted" in err
    assert not (tmp_path / "c" / "rows.jsonl").read_text()
    json.loads((tmp_path / "c" / "campaign.json").read_text())


@pytest.mark.parametrize("address", ["", "garbage", "tcp://", "tcp://127.0.0.1:notaport",
                                     "udp://host:1", "tcp://a b:1"])
def test_a_bad_scheduler_address_is_one_line_before_anything_runs(tmp_path, address):
    code, out, err = _cli(TINY, "--out", tmp_path / "o", "--scheduler", address)
    assert code == 2 and err.strip().splitlines() == [
        f"error: --scheduler must be a Dask scheduler address such as tcp://host:8786; got "
        f"{address.strip()!r}"] and not out
    assert not (tmp_path / "o").exists()


def test_argument_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["campaign", str(TINY), "--workers", "1e3"])
    assert info.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        "error: python -m quadftc_pyomo campaign: argument --workers: invalid int value: "
        "'1e3' (see --help)"]


_VALID = {"name": "p", "base": {"name": "p", "duration": 1.0}, "set": {"rates.fdi_hz": 1000},
          "duration_after_fault": 0.2,
          "axes": {"rotor": [1, 4], "alpha": {"start": 0.5, "stop": 0.6, "step": 0.1},
                   "fault_time": [0.3], "baseline": ["paper", "no_ftc"],
                   "variant": {"a": {}, "b": {"controller.position.inversion": "attitude"}}},
          "zip": [["rotor", "baseline"]]}
_PATHS = [("name",), ("base",), ("base", "duration"), ("set",), ("set", "rates.fdi_hz"),
          ("duration_after_fault",), ("timeout_s",), ("axes",), ("axes", "rotor"),
          ("axes", "alpha"), ("axes", "alpha", "step"), ("axes", "alpha", "stop"),
          ("axes", "variant"), ("axes", "variant", "b"), ("axes", "second_event"),
          ("axes", "seed"), ("axes", "controller.fault.horizon"), ("zip",), ("axes", "x..y")]
_SCALAR = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.integers(),
                    st.integers(10**300, 10**400),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(["hold", "none", "paper", "a.b", "rotor", "x" * 300]))
_VALUE = st.recursive(_SCALAR, lambda kids: st.lists(kids, max_size=3)
                      | st.dictionaries(st.one_of(st.text(max_size=8), st.integers()), kids,
                                        max_size=3), max_leaves=8)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(_PATHS), value=_VALUE)
def test_generated_campaign_values_run_or_are_one_line(tmp_path_factory, path, value):
    import copy

    import yaml

    d = copy.deepcopy(_VALID)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    folder = tmp_path_factory.mktemp("gen")
    f = folder / "gen.yaml"
    f.write_text(yaml.safe_dump(d, allow_unicode=True))
    code, _, err = _cli(f, "--out", folder / "o", "--report-only", "--no-report")
    lines = [x for x in err.splitlines() if not x.startswith("warning:")]
    assert code in (0, 2, 7) and "Traceback" not in err, err
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith(f"error: {f}: "), lines
    assert not (folder / "o" / "rows.jsonl").exists()  # --report-only writes no store


def test_a_row_the_schema_refuses_is_an_error_row_not_a_crash(tmp_path, monkeypatch):
    class Odd:
        def run(self, tasks, on_row, on_start=None, stop=lambda: False):
            for h, _, _ in tasks:
                on_row(h, {"outcome": "completed", "rotor_isolated": "two", "wall_s": 1.0})
            return True

    monkeypatch.setattr(engine, "_executor", lambda *a: Odd())
    code, out, err = _cli(TINY, "--out", tmp_path / "c", "--no-report", "--quiet")
    assert code == 5 and "12/12 cases have a row" in out and "12 crashed" in out, err
    rows = [json.loads(x) for x in (tmp_path / "c" / "rows.jsonl").read_text().splitlines()]
    assert all("'rotor_isolated' is not an integer or null; got 'two'" in r["error"] for r in rows)


# ------------------------------------------------------------------ found by review
_HUGE = "9" * 400
_HUGE_VALUES = [
    f"axes: {{rotor: {{start: {_HUGE}, stop: 4, step: 1}}}}\n",
    f"axes: {{rotor: {{start: 1, stop: 4, step: {_HUGE}}}}}\n",
    f"axes: {{rotor: [1], fault_time: [0.3]}}\nduration_after_fault: {_HUGE}\n",
    f"axes: {{rotor: [1], fault_time: [0.3]}}\ntimeout_s: {_HUGE}\n",
    f"axes: {{rotor: [1], fault_time: [{_HUGE}]}}\nduration_after_fault: 0.2\n",
    f"axes: {{rotor: [1], fault_time: [0.3], second_event: [{{after: {_HUGE}}}]}}\n",
    f"axes: {{rotor: [1], alpha: [-{_HUGE}], fault_time: [0.3]}}\n",
]


@pytest.mark.parametrize("text", _HUGE_VALUES, ids=range(len(_HUGE_VALUES)))
def test_an_integer_beyond_a_double_is_one_line_and_exit_2(tmp_path, text):
    f = tmp_path / "c.yaml"
    f.write_text(BASE + text)
    code, _, err = _cli(f, "--out", tmp_path / "o", "--report-only")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "c.yaml" in err


def test_a_duration_after_fault_without_a_fault_time_names_the_cause(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(BASE + "axes: {rotor: [1], alpha: [0.5]}\nduration_after_fault: 0.2\n")
    code, _, err = _cli(f, "--out", tmp_path / "o", "--report-only")
    assert code == 2 and "duration_after_fault" in err and "fault_time" in err, err


@pytest.mark.parametrize("address", ["tcp://[::1:8786", "tcp://[zz]:1", "tcp://h:99999",
                                     "tcp://:1", "udp://h:1"])
def test_a_malformed_scheduler_address_is_one_line_and_exit_2(tmp_path, address):
    code, _, err = _cli(ROOT / "campaigns" / "tiny.yaml", "--out", tmp_path / "o",
                        "--scheduler", address)
    assert code == 2 and "--scheduler" in err and "Traceback" not in err, err
