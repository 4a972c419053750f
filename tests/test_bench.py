"""Benchmark: every path solves the same NLP; the quick benchmark runs end to end.

No timing is asserted (machines are noisy): only agreement of the first-stage
torques, solver success and the shape of the written table.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.bench import report as rp
from quadftc_pyomo.bench.direct_casadi import DirectNMPC
from quadftc_pyomo.bench.paths import PackagePath
from quadftc_pyomo.bench.sequence import problems_from_log, random_problems, split
from quadftc_pyomo.config import IpoptSettings, fault_nmpc_defaults, healthy_nmpc_defaults
from quadftc_pyomo.params import QuadParams

P = QuadParams()
IPOPT = IpoptSettings()
SETTINGS = {"healthy": healthy_nmpc_defaults(), "fault": fault_nmpc_defaults()}
TOL = rp.U_TOL  # scaled torques; IPOPT tol is 1e-8


def _solve_all(solver, problems):
    out = []
    for pr in problems:
        solver.reset()  # random problems are unrelated: cold start each
        out.append(solver.solve(pr))
    return out


@pytest.fixture(scope="module", params=["healthy", "fault"])
def direct_and_problems(request):
    kind = request.param
    d = DirectNMPC(P, SETTINGS[kind], IPOPT, kind, rotor=4)
    problems = random_problems(P, kind, 4, seed=7)
    return kind, d, problems, _solve_all(d, problems)


def test_random_problems_are_feasible_and_solved(direct_and_problems):
    kind, _, problems, outs = direct_and_problems
    assert all(o.ok for o in outs), [o.status for o in outs]
    assert all(pr.kind == kind and pr.n_c == (3 if kind == "healthy" else 2) for pr in problems)


def test_direct_agrees_with_persistent(direct_and_problems):
    kind, _, problems, outs = direct_and_problems
    pp = PackagePath("persistent", P, SETTINGS[kind], IPOPT, kind, rotor=4)
    for ref, got in zip(outs, _solve_all(pp, problems), strict=True):
        assert got.ok
        np.testing.assert_allclose(got.u, ref.u, atol=TOL)


def test_direct_agrees_with_dompc(direct_and_problems):
    pytest.importorskip("do_mpc")
    from quadftc_pyomo.bench.dompc_nlp import DompcNMPC

    kind, _, problems, outs = direct_and_problems
    m = DompcNMPC(P, SETTINGS[kind], IPOPT, kind, rotor=4)
    for ref, got in zip(outs, _solve_all(m, problems), strict=True):
        assert got.ok, got.status
        np.testing.assert_allclose(got.u, ref.u, atol=TOL)


def test_dompc_uses_previous_input_in_first_increment():
    """Only u(-1) changes: do-mpc and the direct NLP move u(0) the same way."""
    pytest.importorskip("do_mpc")
    from dataclasses import replace

    from quadftc_pyomo.bench.dompc_nlp import DompcNMPC

    m = DompcNMPC(P, SETTINGS["healthy"], IPOPT, "healthy")
    d = DirectNMPC(P, SETTINGS["healthy"], IPOPT, "healthy")
    base = random_problems(P, "healthy", 1, seed=3)[0]
    for u_prev in (np.zeros(3), np.array([0.3, -0.2, 0.4])):
        pr = replace(base, u_prev=u_prev)
        m.reset()
        d.reset()
        np.testing.assert_allclose(m.solve(pr).u, d.solve(pr).u, atol=TOL)


def test_direct_warm_start_shift_keeps_last_stage():
    idx = DirectNMPC._shift(4, 2)
    assert idx.tolist() == [2, 3, 4, 5, 6, 7, 6, 7]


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
    seqs = split(probs)
    assert [len(seqs["healthy"]), len(seqs["fault"])] == [1, 2]


def _quick(tmp_path, monkeypatch=None):
    from quadftc_pyomo.bench import bench_cli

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
    sc = df[df.section == "scenario"]
    assert sorted(zip(sc.path, sc.nmpc, strict=True)) == sorted(
        (p, k) for p in rp.PATH_ORDER for k in ("healthy", "fault")
    )
    ran = sc[sc.n > 0]
    assert (ran.n_failed == 0).all()
    assert (ran.max_du_vs_floor <= TOL).all(), ran[["path", "nmpc", "max_du_vs_floor"]]
    hz = df[df.section == "horizon"]
    assert set(hz.path) == {"persistent", "direct_casadi"} and set(hz.horizon) == {5, 8}


def test_quick_benchmark_without_dompc(tmp_path, monkeypatch):
    import quadftc_pyomo.bench.dompc_nlp as dn

    monkeypatch.setattr(dn, "dompc_version", lambda: None)
    df = _quick(tmp_path)
    rows = df[(df.section == "scenario") & (df.path == "do-mpc")]
    assert len(rows) == 2 and (rows.n == 0).all()
    assert rows.note.str.contains("do-mpc is not installed").all()
    assert "do-mpc is not installed" in (tmp_path / "timings.md").read_text()
