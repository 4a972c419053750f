"""``log.csv`` under a stuck rotor: actual speeds and torques are the plant's, not the references.

Before the fault the actual speeds are the clipped references; after it the stuck
rotor turns at alpha Omega_max whatever it is sent, so the actual thrust and torques
(11) differ from what the references would give. Each column is recomputed here from
the others and from the fault that was injected.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import FaultEvent
from quadftc_pyomo.spec.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
P = QuadParams()
T_FAULT, ROTOR, ALPHA = 0.1, 2, 0.55


@pytest.fixture
def log(flights):  # the session's flight; flown per test under --fresh-flights (make mutants)
    sc = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    sc = replace(sc, faults=(FaultEvent(t=T_FAULT, rotor=ROTOR, alpha=ALPHA),))
    res = flights.get(sc, duration=0.25)
    assert res.outcome.value == "completed"
    return res.log


def _cols(log, fmt):
    return log[[fmt.format(j) for j in range(1, 5)]].to_numpy()


def test_actual_speeds_are_the_clipped_references_or_the_stuck_speed(log):
    speeds, refs = _cols(log, "Omega{}"), _cols(log, "Omega{}_r")
    after = (log["t"] >= T_FAULT).to_numpy()
    assert after.any() and (~after).any()
    np.testing.assert_allclose(speeds[~after], np.clip(refs[~after], 0.0, P.Omega_max))
    healthy = [k for k in range(4) if k != ROTOR - 1]
    np.testing.assert_allclose(speeds[after][:, healthy], refs[after][:, healthy])
    np.testing.assert_allclose(speeds[after][:, ROTOR - 1], ALPHA * P.Omega_max)
    assert np.max(np.abs(refs[after][:, ROTOR - 1] - ALPHA * P.Omega_max)) > 10.0  # not sent


def test_actual_thrust_and_torques_are_11_of_the_actual_speeds(log):
    speeds, refs = _cols(log, "Omega{}"), _cols(log, "Omega{}_r")
    u = log[["T", "tau_phi", "tau_theta", "tau_psi"]].to_numpy()
    np.testing.assert_allclose(u, (P.M @ (speeds**2).T).T, rtol=1e-12, atol=1e-15)
    after = (log["t"] >= T_FAULT).to_numpy()
    from_refs = (P.M @ (refs[after] ** 2).T).T
    assert np.max(np.abs(u[after, 3] - from_refs[:, 3])) > 1e-3 * P.torque_scale[2]


def test_fault_truth_columns(log):
    after = (log["t"] >= T_FAULT).to_numpy()
    assert (log.loc[after, "stuck_rotor_true"] == ROTOR).all()
    assert (log.loc[~after, "stuck_rotor_true"] == 0).all()
    np.testing.assert_allclose(log.loc[after, "stuck_alpha_true"], ALPHA, rtol=1e-12)
    assert log.loc[~after, "stuck_alpha_true"].isna().all()
    fault_mode = (log["mode_rotor"] > 0).to_numpy()
    assert fault_mode.any() and not fault_mode[~after].any()
    assert (log.loc[fault_mode, "mode_rotor"] == ROTOR).all()
    np.testing.assert_allclose(log.loc[fault_mode, "mode_alpha"], ALPHA, atol=5e-3)
    assert log.loc[~fault_mode, "mode_alpha"].isna().all()


def test_logged_residual_is_the_last_fdi_sample_of_the_step(log):
    """Each attitude step logs the residual (34) of the latest FDI sample (1 kHz: the sample
    taken at the step itself, before the NMPC)."""
    d = log[["d1", "d2", "d3"]].to_numpy()
    norm = log["norm_d"].to_numpy()
    np.testing.assert_allclose(norm[1:], np.linalg.norm(d[1:], axis=1), rtol=1e-12)
    assert np.all(norm[1:] > 0.0)  # an FDI sample at every step after the first
    after = (log["t"] > T_FAULT + 0.005).to_numpy()
    assert norm[after].max() > 1e3 * np.median(norm[~after][1:])  # the fault shows in it
