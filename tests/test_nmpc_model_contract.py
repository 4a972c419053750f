"""What every NMPC model promises whatever the data: right-hand sides, bounds, a fresh start.

``test_nmpc_model.py`` checks the bodies of the constraints at chosen points; a
constraint is ``lo <= body <= hi``, so these tests check the other half: every
equality of (18), (26), the initial conditions and the rotor lag is ``body == 0``,
and every row of (20) and (25) is ``0 <= body <= 1``. Each test builds its own
models (a shared fixture would hide which test exercised the builder).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pyomo.environ as pyo
import pytest

from quadftc_pyomo.control.nmpc.model import STEP_PARAMS, build_fault_model, build_healthy_model
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import fault_nmpc_defaults, healthy_nmpc_defaults

P = QuadParams()
EQUALITIES = ("eta_dyn", "omega_dyn", "eta_init", "omega_init", "yaw_torque",
              "u_act_dyn", "u_act_init")  # fmt: skip


def _models(tau_m):
    yield build_healthy_model(P, healthy_nmpc_defaults(), tau_m=tau_m)
    for i in (1, 2, 3, 4):
        yield build_fault_model(P, fault_nmpc_defaults(), i, tau_m=tau_m)


@pytest.mark.parametrize("tau_m", [0.0, 0.03])
def test_every_equality_has_a_zero_right_hand_side(tau_m):
    for m in _models(tau_m):
        names = [n for n in EQUALITIES if hasattr(m, n)]
        expected = {"eta_dyn", "omega_dyn", "eta_init", "omega_init"}
        expected |= {"yaw_torque"} if m.kind == "fault" else set()
        expected |= {"u_act_dyn", "u_act_init"} if tau_m > 0 else set()
        assert set(names) == expected, m.name
        for name in names:
            for con in getattr(m, name).values():
                assert con.equality, con.name
                assert pyo.value(con.lower) == 0.0 and pyo.value(con.upper) == 0.0, con.name
        # and no other constraint is an equality
        others = [c for c in m.component_objects(pyo.Constraint) if c.local_name not in names]
        assert [c.local_name for c in others] == ["torque_set"], m.name


@pytest.mark.parametrize("tau_m", [0.0, 0.03])
def test_torque_sets_20_25_are_bounded_on_both_sides(tau_m):
    for m in _models(tau_m):
        rows = 4 if m.kind == "healthy" else 3
        assert len(m.torque_set) == m.N * rows
        for con in m.torque_set.values():
            lo, _, hi = con.to_bounded_expression()
            assert lo is not None and hi is not None, con.name  # 0 <= Omega^2 / Omega_max^2 <= 1
            assert (pyo.value(lo), pyo.value(hi)) == (0.0, 1.0), con.name


def test_a_new_model_is_the_vehicle_at_rest_and_starts_at_its_optimum():
    """Every step Param starts at 0 (at rest, zero references, no thrust, no stuck speed,
    no lagged torque), and the start point, all zero, is feasible with cost 0: a model
    solved as built returns the rest trajectory."""
    for m in list(_models(0.0)) + list(_models(0.05)):
        for name in STEP_PARAMS:
            if hasattr(m, name):
                comp = getattr(m, name)
                keys = list(comp) if comp.is_indexed() else [None]
                values = [pyo.value(comp[k] if k is not None else comp) for k in keys]
                assert values == [0.0] * len(values), (m.name, name)
        assert (m.kind == "fault") == hasattr(m, "Omega_alpha_sq")
        for con in m.component_data_objects(pyo.Constraint):
            lo, body, hi = con.to_bounded_expression()
            v = pyo.value(body)
            assert pyo.value(lo) - 1e-12 <= v <= pyo.value(hi) + 1e-12, con.name
        assert pyo.value(m.cost) == 0.0, m.name
        assert all(v.value == 0.0 for v in m.component_data_objects(pyo.Var)), m.name


def test_model_names_say_which_nmpc_and_rotor():
    names = [m.name for m in _models(0.0)]
    assert names == ["healthy_nmpc"] + [f"fault_nmpc_rotor{i}" for i in (1, 2, 3, 4)]


@pytest.mark.parametrize("q_eta,q_dtau", [((1.0, 1.0, 1.0), (0.1, 0.1)),
                                          ((1.0, 1.0), (0.1, 0.1, 0.1)),
                                          ((1.0, 1.0), (0.1, 0.1))])  # fmt: skip
def test_healthy_model_refuses_other_than_three_weights(q_eta, q_dtau):
    st = replace(healthy_nmpc_defaults(), Q_eta=q_eta, Q_dtau=q_dtau)
    with pytest.raises(ValueError, match=r"^healthy NMPC needs 3 weights in Q_eta and Q_dtau$"):
        build_healthy_model(P, st)


@pytest.mark.parametrize("q_eta,q_dtau", [((1.0, 1.0), (0.1, 0.1, 0.1)),
                                          ((1.0, 1.0, 1.0), (0.1, 0.1)),
                                          ((1.0, 1.0, 1.0), (0.1, 0.1, 0.1))])  # fmt: skip
def test_fault_model_refuses_other_than_two_weights(q_eta, q_dtau):
    st = replace(fault_nmpc_defaults(), Q_eta=q_eta, Q_dtau=q_dtau)
    with pytest.raises(ValueError,
                       match=r"^fault NMPC needs 2 weights in Q_eta and Q_dtau \(roll, pitch\)$"):
        build_fault_model(P, st, 4)


def test_lag_constraints_hold_at_a_lagged_trajectory():
    """u_act(s+1) = a u_act(s) + (1 - a) u(s) from u_act(0) = u_act0: residuals zero, and a
    trajectory off by one unit of torque violates them (the right-hand side is 0)."""
    m = build_healthy_model(P, healthy_nmpc_defaults(), tau_m=0.04)
    a = np.exp(-m.dt / 0.04)
    ua = np.array([0.3, -0.2, 0.1])
    for k in range(3):
        m.u_act0[k] = float(ua[k])
    for s in range(m.N + 1):
        for k in range(3):
            m.u_act[s, k].set_value(float(ua[k]))
            if s < m.N:
                m.u[s, k].set_value(float(0.5 - 0.1 * s))
        ua = a * ua + (1.0 - a) * (0.5 - 0.1 * s)
    for con in list(m.u_act_dyn.values()) + list(m.u_act_init.values()):
        assert abs(pyo.value(con.body) - pyo.value(con.upper)) < 1e-12, con.name
    m.u_act[2, 1].set_value(m.u_act[2, 1].value + 1.0)
    assert abs(pyo.value(m.u_act_dyn[1, 1].body) - pyo.value(m.u_act_dyn[1, 1].upper)) > 0.5
