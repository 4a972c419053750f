"""The lag-aware controller driven through the public object by an independent lagged plant.

The plant here is not the package's: a rotation-matrix rigid body with
semi-implicit Euler at 1 kHz, each rotor a first-order lag integrated by
forward Euler on 0.1 ms sub-steps, one rotor stuck from ``t_fault``. The
controller only gets Measurements (no rotor speeds).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from quadftc_pyomo import FaultTolerantController, Measurement, QuadParams
from quadftc_pyomo.control.trajectory import make_trajectory
from quadftc_pyomo.physics.rotor_model import RotorModel
from quadftc_pyomo.spec.config import ControllerSettings, FDISettings, Rates
from quadftc_pyomo.spec.trajectories import TrajectorySettings
from quadftc_pyomo.studies.real_motors import LAG_HORIZON


def _euler_zyx(R):
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])])  # fmt: skip


def _hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _plant_step(s, ref, p, dt, tau, stuck):
    for _ in range(10):  # rotor lag, forward Euler on dt / 10
        s["Om"] = s["Om"] + dt / 10 / tau * (np.clip(ref, 0, p.Omega_max) - s["Om"])
    if stuck is not None:
        s["Om"][stuck[0] - 1] = stuck[1]
    sq = s["Om"] ** 2
    T, tau_b = p.K_T * sq.sum(), (p.M @ sq)[1:]
    J = np.diag([p.Jx, p.Jy, p.Jz])
    s["w"] = s["w"] + dt * np.linalg.solve(J, tau_b - np.cross(s["w"], J @ s["w"]))
    u, _, vt = np.linalg.svd(s["R"] @ (np.eye(3) + dt * _hat(s["w"])))
    s["R"] = u @ vt
    s["v"] = s["v"] + dt * (s["R"][:, 2] * T / p.m - np.array([0.0, 0.0, p.g]))
    s["p"] = s["p"] + dt * s["v"]


def _fly(tau_plant, tau_assumed, duration=1.5, t_fault=1.0, alpha=0.6):
    p = QuadParams()
    ctl = ControllerSettings()
    ctl = replace(ctl, healthy=replace(ctl.healthy, horizon=LAG_HORIZON))
    traj = make_trajectory(TrajectorySettings(), 4.0)  # the paper's path, first 2 s
    ctrl = FaultTolerantController(p, ctl, FDISettings(), Rates(), traj,
                                   rotor=RotorModel("lag", tau_assumed))  # fmt: skip
    dt = 1e-3
    s = {"p": traj(0.0).pos.copy(), "v": np.zeros(3), "R": np.eye(3), "w": np.zeros(3),
         "Om": np.full(4, p.Omega_hover)}  # fmt: skip
    errs = []
    for n in range(int(round(duration / dt))):
        t = n * dt
        ref = ctrl.step(Measurement(t, s["p"], s["v"], _euler_zyx(s["R"]), s["w"])).speeds_ref
        stuck = (4, alpha * p.Omega_max) if t >= t_fault else None
        _plant_step(s, ref, p, dt, tau_plant, stuck)
        errs.append(np.linalg.norm(s["p"] - traj(t + dt).pos))
    return ctrl, np.array(errs)


@pytest.mark.parametrize("tau_plant, tau_assumed", [(0.05, 0.05), (0.05, 0.075)])
def test_lag_aware_controller_on_an_independent_lagged_plant(tau_plant, tau_assumed):
    ctrl, err = _fly(tau_plant, tau_assumed)
    ev = ctrl.events
    assert ev, "the stuck rotor was not detected"
    assert all(e.t_detect >= 1.0 and e.rotor == 4 for e in ev)  # no false alarm, rotor 4
    assert abs(ev[-1].alpha_estimated - 0.6) < 0.01
    assert ev[0].t_detect - 1.0 < 0.05
    assert np.sqrt(np.mean(err**2)) < 0.05  # [m]


def test_paper_scheme_fails_on_the_same_plant():
    """Guards the point of the option: the instant-rotor controller diverges or alarms."""
    p = QuadParams()
    traj = make_trajectory(TrajectorySettings(), 4.0)
    ctrl = FaultTolerantController(p, ControllerSettings(), FDISettings(), Rates(), traj)
    s = {"p": traj(0.0).pos.copy(), "v": np.zeros(3), "R": np.eye(3), "w": np.zeros(3),
         "Om": np.full(4, p.Omega_hover)}  # fmt: skip
    bad = False
    for n in range(1200):
        ref = ctrl.step(Measurement(n * 1e-3, s["p"], s["v"], _euler_zyx(s["R"]), s["w"]))
        _plant_step(s, ref.speeds_ref, p, 1e-3, 0.05, None)
        if ctrl.events or np.linalg.norm(s["p"] - traj((n + 1) * 1e-3).pos) > 1.0:
            bad = True
            break
    assert bad
