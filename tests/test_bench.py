"""Benchmark: one contract for every solve path, the one replay, the quick run end to end.

No timing is asserted (machines are noisy): the interface of each path, agreement of
the first-stage torques with the floor, cold starts, reported status and the presence
of the timing split, the replay's cold-start rule, and the shape of the written table.
"""

from __future__ import annotations

import argparse
import inspect
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import (
    ControllerSettings,
    IpoptSettings,
    fault_nmpc_defaults,
    healthy_nmpc_defaults,
)
from quadftc_pyomo.studies.bench import report as rp
from quadftc_pyomo.studies.bench.direct_casadi import DirectNMPC, _shift
from quadftc_pyomo.studies.bench.interface import PathSpec, SolvePath, StepOutcome
from quadftc_pyomo.studies.bench.paths import FLOOR, PATH_NAMES, make_path
from quadftc_pyomo.studies.bench.replay import Record, replay
from quadftc_pyomo.studies.bench.sequence import problems_from_log, random_problems, split

from .support import ipopt_exe
from .support.attitude_loop import problems_of_run, simulate_attitude

P = QuadParams()
IPOPT = IpoptSettings()
SETTINGS = {"healthy": healthy_nmpc_defaults(), "fault": fault_nmpc_defaults()}
TOL = rp.U_TOL  # scaled torques; IPOPT tol is 1e-8
OA = (0.66 * P.Omega_max) ** 2  # paper: rotor 4 stuck at 0.66 Omega_max
REFS = {"healthy": np.tile([0.15, -0.1, 0.05], (4, 1)), "fault": np.tile([0.1, -0.05], (4, 1))}
CASES = ["persistent", "rebuild", pytest.param("rebuild-exe", marks=pytest.mark.slow), "sqp",
         "rti", FLOOR, pytest.param("do-mpc", marks=pytest.mark.extras)]
"""Every path that runs here; rebuild-exe is rebuild through an ``ipopt`` executable (an
interpreter start per solve: slow tier; tests/test_nmpc_executable.py keeps one in the fast
tier), do-mpc needs the ``bench`` extra (the extras tier, which CI runs)."""

AGREE_TOL = {"sqp": 1e-6, "rti": 5e-3}
"""|u - u_floor| per case where not :data:`TOL`: sqp to 1e-6 (docs/benchmark.md); rti is one SQP
iteration per step, not converged by design (up to 1.1e-3 measured on alpha_change,
docs/benchmark.md), and only its cold first step is converged."""

SOLVER_WORD = {"sqp": "sqpmethod", "rti": "sqpmethod"}
"""The NLP solver named in ``info["route"]`` where it is not IPOPT."""


def _spec(kind: str, rotor: int = 4) -> PathSpec:
    return PathSpec(P, SETTINGS[kind], IPOPT, kind, rotor)


# ------------------------------------------------------------------ contract over all paths
@pytest.fixture(scope="module", params=["healthy", "fault"])
def loop_problems(request):
    """A few problems of a closed loop of (3) under the controller, and the floor's answers."""
    kind = request.param
    ctrl = AttitudeController(P, ControllerSettings(solver="persistent"))
    rotor = None if kind == "healthy" else 4
    run = simulate_attitude(ctrl, REFS[kind], P.m * P.g, rotor, OA, eta0=[0.05, 0.0, 0.0])
    problems = problems_of_run(P, run, REFS[kind], P.m * P.g, rotor, OA)
    floor = make_path(FLOOR, _spec(kind))
    return kind, problems, replay({problems[0].rotor: floor}, problems)


@pytest.fixture(scope="module", params=CASES)
def case(request, tmp_path_factory):
    """``(case name, build)``: ``build(spec)`` makes a fresh path of this case."""
    name = request.param
    if name != "rebuild-exe":
        yield name, lambda spec: make_path(name, spec)
        return
    with ipopt_exe.ipopt_on_path(tmp_path_factory.mktemp("ipopt")):
        yield name, lambda spec: make_path("rebuild", spec)


def _timing_split_ok(out: StepOutcome) -> None:
    split_ms = np.array([out.update_ms, out.solve_ms, out.load_ms])
    assert np.all(np.isfinite(split_ms)) and np.all(split_ms >= 0.0), split_ms
    assert np.isfinite(out.total_ms) and split_ms.sum() <= out.total_ms * (1 + 1e-9) + 1e-9


def test_contract_interface(case, loop_problems):
    name, build = case
    kind = loop_problems[0]
    path = build(_spec(kind))
    assert isinstance(path, SolvePath)
    assert path.name in PATH_NAMES and path.name == name.removesuffix("-exe")
    assert path.kind == kind and path.horizon == SETTINGS[kind].horizon
    word = SOLVER_WORD.get(name, "ipopt")
    assert path.info["path"] == path.name and word in path.info["route"].lower()
    if name == "rebuild-exe":
        assert path.info["route"] == "Pyomo SolverFactory('ipopt') executable"
    elif name == "rebuild":
        assert "import_nl" in path.info["route"]
    assert list(inspect.signature(path.solve).parameters) == ["problem"]
    assert list(inspect.signature(path.reset).parameters) == []


def test_contract_agrees_with_floor_in_closed_loop(case, loop_problems):
    """Replayed with warm starts, every step's u(0) matches the floor's; status and split."""
    name, build = case
    kind, problems, floor = loop_problems
    outs = replay({problems[0].rotor: build(_spec(kind))}, problems)
    for k, (got, ref) in enumerate(zip(outs, floor, strict=True)):
        assert ref.ok and got.ok, (k, got.status)
        assert isinstance(got.status, str) and got.status
        assert got.u.shape == (2 if kind == "fault" else 3,)
        tol = TOL if k == 0 else AGREE_TOL.get(name, TOL)  # the first step is cold: converged
        np.testing.assert_allclose(got.u, ref.u, atol=tol, err_msg=f"{name} step {k}")
        _timing_split_ok(got)


def test_contract_reset_is_a_cold_start(case, loop_problems):
    """reset() then solve() gives what a fresh path gives on its first (cold) solve."""
    _, build = case
    kind, problems, _ = loop_problems
    path = build(_spec(kind))
    for pr in problems:  # warm-started chain: the path now holds a warm start
        path.solve(pr)
    path.reset()
    again = path.solve(problems[-1])
    fresh = build(_spec(kind)).solve(problems[-1])
    assert again.iterations == fresh.iterations
    np.testing.assert_allclose(again.u, fresh.u, atol=1e-10)


def test_contract_reports_failure(case, loop_problems):
    """A thrust outside the torque set (20)/(25): not ok, with the solver's status."""
    _, build = case
    kind, problems, _ = loop_problems
    out = build(_spec(kind)).solve(replace(problems[0], T_r=1.5 * P.T_max))
    assert not out.ok
    assert isinstance(out.status, str) and out.status not in ("Solve_Succeeded", "optimal")
    _timing_split_ok(out)


# ------------------------------------------------------------------ the one replay
class _Spy:
    """A path that records its calls and fails where told (no solver)."""

    name, horizon, info = "spy", 5, {"path": "spy", "route": "none"}

    def __init__(self, kind: str, log: list, fail_steps: tuple = ()) -> None:
        self.kind, self.log, self.fail_steps = kind, log, fail_steps

    def reset(self) -> None:
        self.log.append("reset")

    def solve(self, problem) -> StepOutcome:
        self.log.append((problem.rotor, problem.step))
        ok = problem.step not in self.fail_steps
        return StepOutcome(ok, "spy", 0, np.zeros(problem.n_c), 0.0, 0.0, 0.0, 0.0)


def test_replay_cold_starts_follow_the_controller():
    """Reset at the first step, after a failure, at a gap (another mode ran), at a rotor change."""
    base = random_problems(P, "fault", 1, seed=1)[0]
    steps = [(4, 0), (4, 1), (4, 2), (4, 3), (4, 6), (2, 7), (2, 8)]
    problems = [replace(base, rotor=r, step=s) for r, s in steps]
    log: list = []
    spy = _Spy("fault", log, fail_steps=(1,))
    assert isinstance(spy, SolvePath)
    replay({4: spy, 2: spy}, problems)
    assert log == ["reset", (4, 0), (4, 1), "reset", (4, 2), (4, 3), "reset", (4, 6),
                   "reset", (2, 7), (2, 8)]  # fmt: skip


def test_switch_steps_are_the_first_after_another_model():
    """Step 0 is no switch; a gap in the steps (another mode ran) and a rotor change are."""
    base = random_problems(P, "fault", 1, seed=1)[0]
    steps = [(4, 0), (4, 1), (4, 5), (4, 6), (2, 7), (2, 8)]
    rec = Record("spy", "fault", 5, steps=[replace(base, rotor=r, step=s) for r, s in steps])
    assert rp.switch_steps(rec).tolist() == [False, False, True, False, True, False]


def test_replay_of_synthetic_problems_is_all_cold():
    log: list = []
    replay({0: _Spy("healthy", log)}, random_problems(P, "healthy", 2, seed=2))
    assert log == ["reset", (0, -1), "reset", (0, -1)]


# ------------------------------------------------------------------ single paths
def test_random_problems_are_feasible_and_solved():
    for kind in ("healthy", "fault"):
        problems = random_problems(P, kind, 3, seed=7)
        assert all(pr.kind == kind and pr.n_c == (3 if kind == "healthy" else 2)
                   for pr in problems)  # fmt: skip
        outs = replay({problems[0].rotor: DirectNMPC(_spec(kind))}, problems)
        assert all(o.ok for o in outs), [o.status for o in outs]


def test_floor_resolve_at_optimum_takes_no_iteration():
    d = DirectNMPC(_spec("fault"))
    with pytest.raises(RuntimeError, match="previous accepted solve"):
        d.resolve_at_optimum()
    first = d.solve(random_problems(P, "fault", 1, seed=4)[0])
    again = d.resolve_at_optimum()
    assert first.ok and again.ok and first.iterations > 0 and again.iterations == 0
    np.testing.assert_allclose(again.u, first.u, atol=1e-9)
    assert again.solve_ms > 0.0


def test_path_spec_rejects_bad_arguments():
    with pytest.raises(ValueError, match="kind must be"):
        PathSpec(P, SETTINGS["healthy"], IPOPT, "faulty")
    with pytest.raises(ValueError, match="fault NMPC needs 2 weights"):
        PathSpec(P, SETTINGS["healthy"], IPOPT, "fault")
    with pytest.raises(ValueError, match="unknown solve path"):
        make_path("ipopt", _spec("healthy"))


@pytest.mark.extras
def test_dompc_uses_previous_input_in_first_increment():
    """Only u(-1) changes: do-mpc and the direct NLP move u(0) the same way."""
    m, d = make_path("do-mpc", _spec("healthy")), DirectNMPC(_spec("healthy"))
    base = random_problems(P, "healthy", 1, seed=3)[0]
    for u_prev in (np.zeros(3), np.array([0.3, -0.2, 0.4])):
        pr = replace(base, u_prev=u_prev)
        m.reset()
        d.reset()
        np.testing.assert_allclose(m.solve(pr).u, d.solve(pr).u, atol=TOL)


def test_direct_warm_start_shift_keeps_last_stage():
    assert _shift(4, 2).tolist() == [2, 3, 4, 5, 6, 7, 6, 7]


def test_problems_from_log_previous_torque():
    ts = P.torque_scale
    cols = {
        "t": [0.0, 0.01, 0.02], "phi": 0.0, "theta": 0.0, "psi": 0.0, "wx": 0.0, "wy": 0.0,
        "wz": 0.0, "phi_r": 0.1, "theta_r": -0.1, "psi_r": 0.0, "T_r": P.m * P.g,
        "tau_phi_r": [1e-3, 2e-3, 3e-3], "tau_theta_r": [0.0, -1e-3, 0.0],
        "tau_psi_r": [1e-4, 2e-4, 0.0], "mode_rotor": [0, 4, 4],
        "mode_alpha": [np.nan, 0.66, 0.66],
    }  # fmt: skip
    probs = problems_from_log(pd.DataFrame(cols), P)
    np.testing.assert_array_equal(probs[0].u_prev, np.zeros(3))
    np.testing.assert_allclose(probs[1].u_prev, [1e-3 / ts[0], 0.0])  # roll/pitch only
    np.testing.assert_allclose(probs[2].u_prev * ts[:2], [2e-3, -1e-3])
    assert probs[1].Omega_alpha_sq == pytest.approx((0.66 * P.Omega_max) ** 2)
    assert [p.key for p in probs] == ["healthy", 4, 4]
    seqs = split(probs)
    assert [len(seqs["healthy"]), len(seqs["fault"])] == [1, 2]


# ------------------------------------------------------------------ the quick benchmark
def _quick(tmp_path):
    from quadftc_pyomo.studies.bench import bench_cli

    args = argparse.Namespace(scenario="scenarios/alpha_change.yaml", out=str(tmp_path),
                              quick=True)  # fmt: skip
    assert bench_cli(args) == 0
    return pd.read_csv(tmp_path / "timings.csv")


@pytest.fixture(scope="module")
def quick_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    return out, _quick(out)


def test_quick_benchmark_writes_table(quick_table):
    out, df = quick_table
    assert list(df.columns) == rp.COLUMNS
    for f in ("timings.md", "timings_steps.csv", "timings_per_step.png", "timings_horizon.png"):
        assert (out / f).exists(), f
    md = (out / "timings.md").read_text()
    assert "{" not in md.split("```")[0], "unformatted placeholder in timings.md"
    sc = df[df.section == "scenario"]
    assert sorted(zip(sc.path, sc.nmpc, strict=True)) == sorted(
        (p, k) for p in PATH_NAMES for k in ("healthy", "fault")
    )
    ran = sc[sc.n > 0]
    assert (ran.n_failed == 0).all()
    conv = ran[ran.path != "rti"]  # rti: one iteration per step, not converged by design
    assert (conv.max_du_vs_floor <= TOL).all(), conv[["path", "nmpc", "max_du_vs_floor"]]
    hz = df[df.section == "horizon"]
    assert set(hz.path) == {"persistent", "sqp", "rti", "direct_casadi"}
    assert set(hz.horizon) == {5, 8}
    for col in ("share_over_period", "share_over_fast_period"):
        assert ran[col].between(0.0, 1.0).all(), col
    assert (ran.share_over_fast_period >= ran.share_over_period).all()
    assert ran.share_cpu_over_fast_period.between(0.0, 1.0).all()
    steps = pd.read_csv(out / "timings_steps.csv")
    for _, r in ran.iterrows():  # the worst step is the one of the largest time in the raw data
        mine = steps[(steps.path == r.path) & (steps.nmpc == r.nmpc)]
        assert mine.loc[mine.total_ms.idxmax(), "step"] == r.max_step, (r.path, r.nmpc)
        assert (mine.cpu_ms > 0).all() and np.isfinite(mine.cpu_ms).all()  # no timing bound
    fault = ran[ran.nmpc == "fault"]
    assert np.isfinite(fault.switch_max_ms).all() and (fault.switch_max_ms <= fault.max_ms).all()
    assert "> 2.5 ms" in md and "## SQP and RTI profile" in md


def test_quick_benchmark_reports_in_loop_times(quick_table):
    """The closed loop's own nmpc_ms by mode, beside the persistent replay, with their ratio."""
    out, df = quick_table
    loop = df[df.section == "in_loop"].set_index("nmpc")
    assert sorted(loop.index) == ["fault", "healthy"] and (loop.path == "persistent").all()
    log_n = {"healthy": 0, "fault": 0}
    assert (loop.n > 0).all() and (loop.n > 6).all(), loop.n  # the whole loop, not the subset
    replayed = df[(df.section == "scenario") & (df.path == "persistent")].set_index("nmpc")
    for kind in log_n:
        ratio = loop.at[kind, "median_ms"] / replayed.at[kind, "median_ms"]
        assert loop.at[kind, "in_loop_over_replay_median"] == pytest.approx(ratio, rel=1e-5)
    assert "## In the closed loop and in the replay" in (out / "timings.md").read_text()


def test_quick_benchmark_without_dompc(tmp_path, monkeypatch, quick_table):
    import quadftc_pyomo.studies.bench.dompc_nlp as dn

    if dn.dompc_version() is None:  # not installed: the module's run is already without it
        tmp_path, df = quick_table
    else:
        monkeypatch.setattr(dn, "dompc_version", lambda: None)
        df = _quick(tmp_path)
    rows = df[(df.section == "scenario") & (df.path == "do-mpc")]
    assert len(rows) == 2 and (rows.n == 0).all()
    assert rows.note.str.contains("do-mpc is not installed").all()
    assert "do-mpc is not installed" in (tmp_path / "timings.md").read_text()


def test_loop_split_reports_every_block_and_the_target():
    from quadftc_pyomo.studies.bench.loop_split import BLOCKS, LOOP_PATHS, loop_split, markdown

    df = loop_split("scenarios/alpha_change.yaml", rounds=1, duration=0.2)
    assert sorted(df["path"]) == sorted(LOOP_PATHS)
    assert (df[[f"{b}_s" for b in BLOCKS]] >= 0).all().all()
    # the attitude block holds the NMPC solves; what is outside it is the rest of the run
    assert (df["attitude_s"] >= df["nmpc_s"]).all()
    assert np.allclose(df["outside_s"] + df["attitude_s"], df["wall_s"])
    text = markdown(df)
    assert "Target (docs/benchmark.md)" in text and ("**met**" in text or "**not met**" in text)
