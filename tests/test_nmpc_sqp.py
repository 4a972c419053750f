"""The ``sqp`` and ``rti`` solve paths: agreement with IPOPT, the RTI acceptance rule, closed loop.

Tolerances: docs/benchmark.md asks the converged SQP for the first-stage torques of
IPOPT to 1e-6 (scaled units) on every step and for the same detections; RTI
is not converged by design and is held to feasibility of its linear rows only.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control import allocation as al
from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.control.nmpc.factory import make_solver
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model
from quadftc_pyomo.control.nmpc.solvers import FEAS_TOL
from quadftc_pyomo.control.nmpc.sqp import QPSOL, RTI_STATUS
from quadftc_pyomo.loop.simulation import Outcome, simulate
from quadftc_pyomo.physics.params import FaultAllocation, QuadParams
from quadftc_pyomo.spec.config import (
    ControllerSettings,
    FaultEvent,
    IpoptSettings,
    fault_nmpc_defaults,
    healthy_nmpc_defaults,
)
from quadftc_pyomo.spec.scenario import load_scenario
from quadftc_pyomo.studies.bench.paths import make_path
from quadftc_pyomo.studies.bench.replay import replay

from .support.attitude_loop import problems_of_run, simulate_attitude

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()
IP = IpoptSettings()
OA = (0.66 * P.Omega_max) ** 2
SQP_TOL = 1e-6  # docs/benchmark.md: first-stage torques within 1e-6 of IPOPT (scaled)
REFS = {"healthy": np.tile([0.15, -0.1, 0.05], (12, 1)), "fault": np.tile([0.1, -0.05], (12, 1))}
SETTINGS = {"healthy": healthy_nmpc_defaults(), "fault": fault_nmpc_defaults()}


def _model(kind: str):
    if kind == "healthy":
        return build_healthy_model(P, SETTINGS["healthy"])
    return build_fault_model(P, SETTINGS["fault"], 4)


@pytest.mark.parametrize("kind", ["healthy", "fault"])
def test_sqp_closed_loop_agrees_with_ipopt(kind):
    """The attitude loop flown on sqp; every step's u(0) is IPOPT's on the same problem."""
    from quadftc_pyomo.studies.bench.interface import PathSpec

    ctrl = AttitudeController(P, ControllerSettings(solver="sqp"))
    rotor = None if kind == "healthy" else 4
    run = simulate_attitude(ctrl, REFS[kind], P.m * P.g, rotor, OA, eta0=[0.05, -0.03, 0.0])
    assert all(c.ok for c in run.commands), [c.status for c in run.commands]
    assert ctrl.solver_info["path"] == "sqp" and ctrl.solver_info["qpsol"] == QPSOL
    problems = problems_of_run(P, run, REFS[kind], P.m * P.g, rotor, OA)
    ipopt = replay({problems[0].rotor: make_path("persistent", PathSpec(P, SETTINGS[kind], IP,
                                                                      kind))}, problems)
    ts = P.torque_scale[: problems[0].n_c]
    for k, (cmd, ref) in enumerate(zip(run.commands, ipopt, strict=True)):
        assert ref.ok, ref.status
        u = cmd.tau[: len(ts)] / ts
        np.testing.assert_allclose(u, ref.u, atol=SQP_TOL, rtol=0, err_msg=f"step {k}")


def test_sqp_failure_is_reported():
    """A thrust outside the torque set: sqpmethod fails, ok is False (D6 takes over)."""
    s = make_solver("sqp", P, _model("healthy"), IP)
    r = s.solve(np.zeros(3), np.zeros(3), np.zeros(3), 1.5 * P.T_max, np.zeros(3))
    assert not r.ok and not r.converged and r.status != "Solve_Succeeded"


def test_rti_checks_linear_rows_only():
    """Unchecked rows: the nonlinear ones of the prediction (18), every (18a) row among them.

    (18b) of the yaw rate is linear (J_x = J_y: no gyroscopic term), so it is checked.
    """
    s = make_solver("rti", P, _model("fault"), IP)
    gi = s.compiled.g_index
    dyn = set(gi["eta_dyn"].ravel()) | set(gi["omega_dyn"].ravel())
    assert set(gi["eta_dyn"].ravel()) <= set(s._nonlinear) <= dyn
    assert not set(gi["omega_dyn"][:, 2]) & set(s._nonlinear)
    checked = np.isfinite(s._lo_checked[: len(s._g)]) | np.isfinite(s._hi_checked[: len(s._g)])
    assert checked.sum() == len(s._g) - len(s._nonlinear)


def test_rti_warm_step_is_one_iteration_and_feasible():
    """Cold step converged; warm steps one iteration, marked so, torques inside (25)."""
    s = make_solver("rti", P, _model("fault"), IP)
    eta, omega, T_r = np.array([0.05, -0.02, 0.0]), np.zeros(3), P.m * P.g
    ref = np.array([0.1, -0.05])
    first = s.solve(eta, omega, ref, T_r, np.zeros(2), OA)
    assert first.converged and first.ok and not first.one_iteration
    u_prev = first.u.copy()
    A, c = al.fault_feasible_set(P, FaultAllocation.for_rotor(P, 4), T_r, OA)  # (25)
    for k in range(3):
        r = s.solve(eta + 0.01 * (k + 1), omega + 0.1, ref, T_r, u_prev, OA)
        assert r.one_iteration and not r.converged and r.ok, r.status
        assert r.status == RTI_STATUS and r.iterations == 1
        assert r.violation <= FEAS_TOL and np.isfinite(s.last_defect)
        assert np.all(A @ (r.u * P.torque_scale[:2]) <= c + FEAS_TOL * P.Omega_max_sq)
        u_prev = r.u.copy()


def _short_fault_run(solver: str):
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    sc = replace(sc, faults=(FaultEvent(t=0.5, rotor=2, alpha=0.62),),
                 controller=replace(sc.controller, solver=solver))  # fmt: skip
    res = simulate(sc, duration=1.2)
    assert res.outcome is Outcome.COMPLETED
    return res


def test_sqp_closed_loop_detects_as_persistent():
    """1.2 s, rotor 2 stuck at 0.5 s: same detections (times, rotors), estimates, tracking."""
    ref, got = _short_fault_run("persistent").summary, _short_fault_run("sqp").summary
    assert len(got["detections"]) == len(ref["detections"]) == 1
    for a, b in zip(got["detections"], ref["detections"], strict=True):
        assert (a["t"], a["rotor"], a["case"]) == (b["t"], b["rotor"], b["case"])
        assert a["alpha_estimated"] == pytest.approx(b["alpha_estimated"], abs=1e-6)
    assert got["tracking"]["rms_m"] == pytest.approx(ref["tracking"]["rms_m"], abs=1e-4)
    assert got["nmpc"]["fault"]["solver_failures"] == 0
    assert got["solver"]["path"] == "sqp"
