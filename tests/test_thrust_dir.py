"""The thrust-direction fault controller (docs/thrust_direction.md).

(a) from a spinning state its fault NMPC predicts the yaw advancing by about r dt per
step and turns the body-frame tilt with it, where the paper's fault NMPC (references at
one yaw) lets the thrust turn with the spin; (b) it flies through ``run`` and a
``campaign``; (c) the persistent and sqp paths solve its models to the same answer.
(d) The paper's scheme, the default, is unchanged: tests/test_reproduce.py
``test_fresh_runs_reproduce_the_committed_claims`` reruns the paper's scenarios against
the committed claims.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from quadftc_pyomo.control.nmpc import cache
from quadftc_pyomo.control.thrust_dir import demanded_direction, horizontal_axis, hover_spin
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import IpoptSettings, ThrustDirSettings, fault_nmpc_defaults
from quadftc_pyomo.spec.scenario import scenario_from_dict
from quadftc_pyomo.studies.spin import drag_vehicle, equilibrium
from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
PARAMS = QuadParams()
R0 = 100.0  # [rad/s] the spin of test (a)
N_DES = np.array([0.15, 0.0])  # demanded horizontal thrust direction of test (a)
ALPHA = 0.3  # rotor 1 stuck at 0.3 Omega_max: a yaw torque that keeps the spin going


def _tilted_state(psi: float) -> np.ndarray:
    """Angles whose thrust points along N_DES at yaw ``psi`` (the inversion (17))."""
    nz = math.sqrt(1.0 - N_DES @ N_DES)
    phi = math.asin(N_DES[0] * math.sin(psi) - N_DES[1] * math.cos(psi))
    theta = math.atan((N_DES[0] * math.cos(psi) + N_DES[1] * math.sin(psi)) / nz)
    return np.array([phi, theta, psi])


def _predicted_eta(solver) -> np.ndarray:
    """The predicted angles (N+1, 3) of the solver's last solution."""
    return solver.last_x[solver.compiled.x_index["eta"]]


def _solve(path: str, settings, ref: np.ndarray):
    solver = cache.solver_for(path, PARAMS, settings, IpoptSettings(), 1)
    solver.reset()
    eta0 = _tilted_state(0.0)
    res = solver.solve(eta0, np.array([0.0, 0.0, R0]), ref, PARAMS.m * PARAMS.g,
                       np.zeros(2), (ALPHA * PARAMS.Omega_max) ** 2)  # fmt: skip
    assert res.ok, res.status
    return res, solver


def _world_error(eta: np.ndarray) -> float:
    """Mean distance of the predicted horizontal thrust direction from N_DES over s >= 1."""
    return float(np.mean([np.hypot(*(np.array(horizontal_axis(e)) - N_DES)) for e in eta[1:]]))


def test_from_a_spin_the_fault_nmpc_predicts_the_yaw_and_turns_the_tilt_with_it():
    td = ThrustDirSettings(period_steps=2, horizon=10)
    settings = td.nmpc(1e-3, "d4")
    _, solver = _solve("sqp", settings, N_DES)
    eta = _predicted_eta(solver)
    dpsi = np.diff(eta[:, 2])
    # the yaw is predicted: about r dt per step (the stuck rotor's torque changes r by
    # well under 10 % over 20 ms)
    assert np.allclose(dpsi, R0 * settings.dt, rtol=0.1), dpsi
    assert eta[-1, 2] == pytest.approx(R0 * settings.dt * settings.horizon, rel=0.1)
    # the body-frame tilt turns with it: the world thrust direction stays near N_DES ...
    td_error = _world_error(eta)
    # ... where the paper's fault NMPC (28), tracking the angles of the same direction at
    # the yaw of the step (psi frozen in its references), lets the thrust turn with the spin
    paper = replace(fault_nmpc_defaults(), horizon=settings.horizon, dt=settings.dt)
    _, frozen = _solve("sqp", paper, _tilted_state(0.0)[:2])
    frozen_error = _world_error(_predicted_eta(frozen))
    assert td_error < 0.5 * frozen_error, (td_error, frozen_error)
    # the body-frame reference turned: the pitch follows atan(n_x cos psi / n_z), negative
    # once the predicted yaw passes pi/2, where the frozen model's pitch stays positive
    frozen_eta = _predicted_eta(frozen)
    assert eta[-1, 2] > math.pi / 2
    assert eta[-1, 1] < 0.0 < frozen_eta[-1, 1]


@pytest.mark.parametrize("reference", ["direction", "inversion"])
def test_persistent_and_sqp_solve_the_thrust_direction_models_alike(reference):
    settings = ThrustDirSettings(reference=reference).nmpc(1e-3, "d4")
    a, _ = _solve("persistent", settings, N_DES)
    b, _ = _solve("sqp", settings, N_DES)
    assert np.allclose(a.u, b.u, atol=1e-5), (a.u, b.u)
    assert a.u_psi == pytest.approx(b.u_psi, abs=1e-5)


def test_demanded_direction_is_the_horizontal_part_of_v_plus_g_limited():
    v = np.array([1.0, -0.5, 0.3])
    n = demanded_direction(PARAMS, v, math.radians(30.0))
    a = v + np.array([0.0, 0.0, PARAMS.g])
    assert np.allclose(n, a[:2] / np.linalg.norm(a))
    big = demanded_direction(PARAMS, np.array([30.0, 0.0, 0.0]), math.radians(30.0))
    assert np.hypot(*big) == pytest.approx(0.5) and big[0] > 0.0  # sin 30 deg


def _scenario(tmp_path: Path, kind: str, **controller) -> Path:
    doc = {"name": "td", "duration": 0.9, "vehicle": {"physics": "realistic"},
           "controller": {"kind": kind, "solver": "sqp", **controller},
           "trajectory": {"kind": "hover", "params": {"position": [0.0, 0.0, 1.0]}},
           "faults": [{"t": 0.5, "rotor": 3, "alpha": 0.6}]}  # fmt: skip
    path = tmp_path / f"{kind}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_thrust_dir_flies_through_run_and_reports_its_checks(tmp_path):
    path = _scenario(tmp_path, "thrust_dir", model_terms=True)
    res = run_cli("run", path, "--out", tmp_path / "out")
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    text = json.dumps(summary)
    assert '"thrust_dir"' in text
    checks = summary["solver"]["isolation_checks"]
    assert checks and checks[0]["rotor"] == 3
    eq = equilibrium(_realistic(), 3, checks[0]["alpha_estimated"])
    assert checks[0]["flyable"] is eq.feasible
    assert checks[0]["r_star"] == pytest.approx(eq.r_star, rel=1e-9)
    assert isinstance(checks[0]["r_star_in_gyro_range"], bool)  # the preset has a gyro range
    log = pd.read_csv(tmp_path / "out" / "log.csv")
    fault = log[log.mode_rotor == 3]
    assert len(fault) > 10
    # under fault the attitude step runs every period_steps plant periods (2 ms)
    assert np.allclose(np.diff(fault.t.to_numpy()), 2e-3, atol=1e-9)
    assert np.isfinite(fault[["n_x", "n_y", "n_x_r", "n_y_r"]].to_numpy()).all()
    healthy = log[log.mode_rotor == 0]
    assert np.allclose(np.diff(healthy.t.to_numpy()), 1e-2, atol=1e-9)


def test_every_equation_of_the_page_is_cited_by_the_code_it_names():
    import importlib
    import inspect
    import re

    text = (ROOT / "docs" / "thrust_direction.md").read_text()
    table = text.split("## Equations in the code", 1)[1].split("##", 1)[0]
    rows = re.findall(r"^\| \((TD\d)\) \| (.+) \|$", table, flags=re.M)
    assert [r[0] for r in rows] == [f"TD{k}" for k in range(1, 9)]
    for item, cell in rows:
        for target in re.findall(r"`([\w.]+)`", cell):
            parts = target.split(".")
            for cut in range(len(parts), 0, -1):  # the longest importable module prefix
                try:
                    obj = importlib.import_module(".".join(parts[:cut]))
                    break
                except ModuleNotFoundError:
                    continue
            for name in parts[cut:]:
                obj = getattr(obj, name)
            assert f"({item})" in inspect.getsource(obj), (item, target)


def _realistic() -> QuadParams:
    return scenario_from_dict({"name": "v", "duration": 1.0,
                               "vehicle": {"physics": "realistic"}}).vehicle.params()


@pytest.mark.parametrize("rotor, alpha", [(1, 0.3), (2, 0.5), (3, 0.2), (4, 0.7), (1, 0.97)])
def test_hover_spin_is_the_spin_study_s_equilibrium(rotor, alpha):
    for params in (_realistic(), drag_vehicle()):
        eq = equilibrium(params, rotor, alpha)
        flyable, r_star = hover_spin(params, rotor, alpha)
        assert flyable is eq.feasible
        assert r_star == pytest.approx(eq.r_star, rel=1e-9, abs=1e-9)
    assert math.isnan(hover_spin(PARAMS, rotor, alpha)[1])  # no damping: no equilibrium


def test_thrust_dir_and_its_oracle_fly_through_a_campaign(tmp_path):
    camp = tmp_path / "c.yaml"
    camp.write_text(yaml.safe_dump({
        "name": "td", "base": {"name": "td", "duration": 1.0,
                               "controller": {"solver": "sqp"}},
        "duration_after_fault": 0.2,
        "axes": {"rotor": [3], "alpha": [0.6], "fault_time": [0.1],
                 "baseline": ["thrust_dir", "thrust_dir_oracle"]}}, sort_keys=False))
    res = run_cli("campaign", camp, "--out", tmp_path / "out", "--workers", "1", "--no-report")
    assert res.returncode == 0, res.stderr
    rows = [json.loads(x) for x in (tmp_path / "out" / "rows.jsonl").read_text().splitlines()]
    assert sorted(r["baseline"] for r in rows) == ["thrust_dir", "thrust_dir_oracle"]
    assert all(r["rotor_isolated"] == 3 for r in rows)  # the FDI isolated, or told
    assert all(r["outcome"] == "completed" for r in rows)


def _fault_alphas(offset: float) -> tuple[list[float], list[dict]]:
    """The stuck values alpha that the fault NMPC is given over a short oracle flight with
    ``alpha_offset``, and the flight's isolation checks (TD8)."""
    from quadftc_pyomo.loop.simulation import ClosedLoop

    sc = scenario_from_dict({
        "name": "off", "duration": 0.56, "vehicle": {"physics": "realistic"},
        "controller": {"kind": "thrust_dir_oracle", "solver": "sqp",
                       "thrust_dir": {"alpha_offset": offset}},
        "trajectory": {"kind": "hover", "params": {"position": [0.0, 0.0, 1.0]}},
        "faults": [{"t": 0.5, "rotor": 3, "alpha": 0.6}]})  # fmt: skip
    loop = ClosedLoop(sc)
    att, seen = loop.controller.td_attitude, []
    inner = att.fault_step

    def spy(rotor, omega_alpha_sq, *args, **kwargs):
        seen.append(math.sqrt(omega_alpha_sq) / loop.controller.params.Omega_max)
        return inner(rotor, omega_alpha_sq, *args, **kwargs)

    att.fault_step = spy
    loop.run()
    return seen, loop.controller.isolation_checks


@pytest.mark.parametrize("offset", [0.0, 0.02, -0.02])
def test_alpha_offset_reaches_the_fault_nmpc_and_not_the_fdi(offset):
    seen, checks = _fault_alphas(offset)
    assert len(seen) > 10  # the fault NMPC ran from the onset on (the oracle's mode)
    assert np.allclose(seen, 0.6 + offset, atol=1e-9), seen[:3]
    assert checks[0]["alpha_estimated"] == pytest.approx(0.6, abs=1e-9)  # the mode's own


def test_offset_mode_clips_to_the_rotor_range():
    from quadftc_pyomo.control.modes import Mode
    from quadftc_pyomo.control.thrust_dir import offset_mode

    m = Mode(2, (0.99 * PARAMS.Omega_max) ** 2)
    assert offset_mode(m, 0.0, PARAMS.Omega_max) is m
    assert offset_mode(m, 0.02, PARAMS.Omega_max).Omega_alpha_sq == pytest.approx(
        PARAMS.Omega_max**2)
    low = offset_mode(Mode(2, (0.01 * PARAMS.Omega_max) ** 2), -0.02, PARAMS.Omega_max)
    assert low.rotor == 2 and low.Omega_alpha_sq == 0.0
