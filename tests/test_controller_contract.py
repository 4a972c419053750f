"""What the attitude controller reports: counts, time split, the status of each step.

``AttitudeController.counts``, ``AttitudeCommand.timing`` and ``.status`` reach
``summary.json`` and the benchmark; every way a step can end is driven here (a
solve, an unconverged solve, a converged point rejected as infeasible, a solver
error, non-finite input, a pitch beyond the model's bound), some with a stand-in
solve that returns a chosen result.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.control.nmpc import cache
from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.control.nmpc.model import PITCH_BOUND
from quadftc_pyomo.control.nmpc.solvers import FEAS_TOL, SolveResult, SolveTiming
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.rotor_model import RotorModel
from quadftc_pyomo.spec.config import ControllerSettings, IpoptSettings

P = QuadParams()
T = P.m * P.g
OA = (0.66 * P.Omega_max) ** 2
ETA = np.array([0.05, -0.03, 0.1])
W = np.array([0.2, -0.1, 0.05])


def _ctrl(**ipopt):
    settings = ControllerSettings(solver="persistent", ipopt=IpoptSettings(**ipopt))
    return AttitudeController(P, settings)


def _timing_adds_up(cmd):
    tm = cmd.timing
    parts = np.array([tm.update_s, tm.solve_s, tm.load_s])
    assert np.all(parts >= 0.0) and tm.total_s > 0.0, tm
    assert parts.sum() == pytest.approx(tm.total_s, rel=1e-9, abs=1e-12), tm


def test_counts_of_solved_and_fallback_steps():
    ok = _ctrl()
    for _ in range(3):
        assert ok.healthy_step(ETA, W, np.zeros(3), T).ok
    assert ok.counts == {"steps": 3, "fallbacks": 0, "fallbacks_healthy": 0, "fallbacks_fault": 0}
    bad = _ctrl(max_iter=1)
    for _ in range(3):
        assert bad.healthy_step(ETA, W, np.zeros(3), T).fallback
    for _ in range(2):
        assert bad.fault_step(4, OA, ETA, W, np.zeros(2), T).fallback
    assert bad.counts == {"steps": 5, "fallbacks": 5, "fallbacks_healthy": 3,
                          "fallbacks_fault": 2}  # fmt: skip


def test_status_and_time_split_of_solved_and_unconverged_steps():
    cmd = _ctrl().healthy_step(ETA, W, np.zeros(3), T)
    assert cmd.ok and cmd.status == "Solve_Succeeded" and cmd.iterations > 0
    _timing_adds_up(cmd)
    cmd = _ctrl(max_iter=1).fault_step(4, OA, ETA, W, np.zeros(2), T)
    assert cmd.fallback and cmd.status == "Maximum_Iterations_Exceeded"  # no "rejected" part
    _timing_adds_up(cmd)


@pytest.mark.parametrize("eta, status", [
    (np.array([0.0, np.nan, 0.0]), "not solved: non-finite input"),
    (np.array([0.0, PITCH_BOUND, 0.0]), "not solved: |theta| beyond the model's bound"),
])  # fmt: skip
def test_steps_not_solved_say_why(eta, status):
    ctrl = _ctrl()
    cmd = ctrl.healthy_step(eta, W, np.zeros(3), T)
    assert cmd.fallback and cmd.status == status and cmd.iterations == -1
    _timing_adds_up(cmd)
    assert cmd.timing.solve_s == 0.0


def _stand_in(ctrl, monkeypatch, result=None, error=None):
    solver = ctrl._solver("healthy")

    def solve(*args, **kw):
        if error is not None:
            raise error
        return result

    monkeypatch.setattr(solver, "solve", solve)


def test_a_solver_error_is_a_fallback_naming_the_error(monkeypatch):
    ctrl = _ctrl()
    _stand_in(ctrl, monkeypatch, error=RuntimeError("boom"))
    cmd = ctrl.healthy_step(ETA, W, np.zeros(3), T)
    assert cmd.fallback and cmd.status == "solver error: RuntimeError: boom"
    _timing_adds_up(cmd)


def _result(converged, violation):
    return SolveResult(converged=converged, status="Solve_Succeeded" if converged else "stuck",
                       iterations=4, u=np.zeros(3), u_psi=None, violation=violation,
                       timing=SolveTiming(1e-9, 2e-9, 1e-9, 4e-9))  # fmt: skip


def test_a_converged_point_outside_the_constraints_is_rejected_and_says_so(monkeypatch):
    ctrl = _ctrl()
    _stand_in(ctrl, monkeypatch, _result(True, 1e-3))
    cmd = ctrl.healthy_step(ETA, W, np.zeros(3), T)
    assert cmd.fallback and cmd.iterations == 4
    assert cmd.status == (f"Solve_Succeeded; point rejected, constraint violation 1.00e-03 > "
                          f"{FEAS_TOL}")  # fmt: skip
    _timing_adds_up(cmd)
    assert cmd.timing.solve_s == 2e-9  # the solver's own split is kept
    _stand_in(ctrl, monkeypatch, _result(False, 1e-3))  # not converged: its status only
    assert ctrl.healthy_step(ETA, W, np.zeros(3), T).status == "stuck"
    _stand_in(ctrl, monkeypatch, _result(True, 0.1 * FEAS_TOL))  # accepted
    cmd = ctrl.healthy_step(ETA, W, np.zeros(3), T)
    assert cmd.ok and cmd.status == "Solve_Succeeded"


def test_instant_rotors_ignore_a_time_constant_they_carry():
    """The paper's scheme against lagged motors: RotorModel("instant", tau) keeps the
    paper's NMPC (the time constant is the vehicle's, not the controller's model)."""
    settings = ControllerSettings(solver="persistent")
    plain = AttitudeController(P, settings)
    carrying = AttitudeController(P, settings, RotorModel("instant", 0.05))
    a = plain.healthy_step(ETA, W, np.zeros(3), T)
    b = carrying.healthy_step(ETA, W, np.zeros(3), T)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not hasattr(carrying._solver("healthy").model, "u_act")


@pytest.fixture
def own_cache(monkeypatch):
    """An empty solver cache for this test; the process's own is put back afterwards."""
    monkeypatch.setattr(cache, "_cache", type(cache._cache)())
    monkeypatch.setattr(cache, "_owner", {})


def test_another_controller_on_other_solvers_leaves_the_warm_start_alone(own_cache):
    """A run is bit-identical whether or not another controller uses other cached solvers
    in between (docs/nmpc.md: per-process cache)."""
    refs = [np.array([0.02 * k, -0.01 * k, 0.0]) for k in range(6)]
    cache.clear()
    alone = _ctrl()
    solo = [alone.healthy_step(ETA, W, r, T).tau for r in refs]
    cache.clear()
    first, other = _ctrl(), _ctrl()
    mixed = []
    for r in refs:
        mixed.append(first.healthy_step(ETA, W, r, T).tau)
        other.fault_step(3, OA, ETA, W, np.zeros(2), T)  # its own, fault, solver
    cache.clear()
    for a, b in zip(solo, mixed, strict=True):  # own_cache restores the process's cache
        np.testing.assert_array_equal(a, b)
