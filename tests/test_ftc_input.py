"""The public controller refuses bad input with a ValueError naming the field; nothing is
flown on it (the safe command answers a solver failure, not bad input)."""

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadftc_pyomo import FaultTolerantController, Measurement, load_scenario
from quadftc_pyomo.control.ftc import checked_measurement


@pytest.fixture(scope="module")
def ctrl_factory():
    from pathlib import Path

    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "nominal.yaml")
    return lambda: FaultTolerantController.from_scenario(sc)


def _good(t=0.0):
    return Measurement(t, np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3))


BAD = [
    ("pos", None, "pos must be 3 finite real numbers"),
    ("pos", 1.0, "got a scalar"),
    ("eta", 0.0, "got a scalar"),
    ("pos", [0.0, 1.0], "shape (2,)"),
    ("vel", np.zeros((3, 1)), "shape (3, 1)"),
    ("omega", "abc", "omega must be 3 finite real numbers"),
    ("pos", [0.0, math.nan, 1.0], "pos must be 3 finite real numbers"),
    ("vel", [math.inf, 0.0, 0.0], "vel must be 3 finite real numbers"),
    ("eta", [0.0, 0.0, -math.inf], "eta must be 3 finite real numbers"),
    ("omega", np.array([np.nan, 0, 0]), "omega must be 3 finite real numbers"),
    ("omega_fdi", [0.0, math.nan, 0.0], "omega_fdi must be 3 finite real numbers"),
    ("omega_fdi", 3.0, "got a scalar"),
    ("t", math.nan, "t must be a finite"),
    ("t", math.inf, "t must be a finite"),
    ("t", None, "t must be a finite"),
    ("t", True, "t must be a finite"),
    ("t", "0", "t must be a finite"),
    ("t", 10**400, "t must be a finite"),
    ("t", 1e300, "magnitude at most"),
    ("pos", [10**400, 0, 0], "object values"),
    ("pos", ["0", "0", "1"], "<U1 values"),
    ("pos", np.array([b"0", b"0", b"1"]), "S1 values"),
    ("pos", [True, False, True], "bool values"),
    ("pos", np.array(["2020-01-01"] * 3, dtype="datetime64[D]"), "datetime64"),
    ("vel", np.array([1 + 1j, 0, 0]), "complex128"),
    ("vel", np.ma.array([1.0, 2.0, 3.0], mask=[0, 1, 0]), "not a masked array"),
    ("eta", [1e300, 0.0, 0.0], "magnitude at most"),
    ("omega", [0.0, -1e300, 0.0], "magnitude at most"),
]


@pytest.mark.parametrize("field, value, words", BAD, ids=[f"{b[0]}-{b[2]}" for b in BAD])
def test_bad_measurements_are_a_value_error_naming_the_field(ctrl_factory, field, value,
                                                             words):
    ctrl = ctrl_factory()
    m = replace(_good(), **{field: value})
    with pytest.raises(ValueError, match="measurement") as info:
        ctrl.step(m)
    assert words in str(info.value) and "\n" not in str(info.value)
    assert ctrl.steps == 0 and ctrl.attitude.counts["fallbacks"] == 0  # nothing was flown
    out = ctrl.step(_good())  # and the controller still works
    assert out.speeds_ref.shape == (4,) and np.isfinite(out.speeds_ref).all()


def test_a_missing_field_or_an_off_schedule_time(ctrl_factory):
    ctrl = ctrl_factory()
    with pytest.raises(ValueError, match="no field 'omega'"):
        ctrl.step(SimpleNamespace(t=0.0, pos=np.zeros(3), vel=np.zeros(3), eta=np.zeros(3)))
    with pytest.raises(ValueError, match="at step 0"):
        ctrl.step(_good(0.5))
    ctrl.step(_good())
    with pytest.raises(ValueError, match="measurement t must be a finite"):
        ctrl.finish(_good(math.nan))
    assert ctrl.steps == 1


def test_lists_and_numpy_scalars_are_taken_as_numbers():
    m = Measurement(np.float64(0.0), [0, 0, 1], (0.0, 0.0, 0.0), np.zeros(3, np.float32),
                    [0, 0, 0])
    got = checked_measurement(m)
    assert got.pos.dtype == np.float64 and got.pos.tolist() == [0.0, 0.0, 1.0]
    assert checked_measurement(replace(m, t=np.array(0.0))).t == 0.0  # a 0-d array is a number
    exact = _good()
    assert checked_measurement(exact) is exact  # the package's own loop: no copy


def test_bad_oracle_and_omega0_inputs(ctrl_factory):
    from pathlib import Path

    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "nominal.yaml")
    oracle = FaultTolerantController.from_scenario(replace(sc, fdi=replace(sc.fdi,
                                                                          mode="oracle")))
    for args, words in (((0.1, 5, 100.0), "rotor must be the integer 1, 2, 3 or 4"),
                        ((0.1, True, 100.0), "rotor must be"),
                        ((0.1, 1.0, 100.0), "rotor must be"),
                        ((0.1, np.array(1), 100.0), "rotor must be"),
                        ((math.nan, 1, 100.0), "t must be a finite"),
                        ((10**400, 1, 100.0), "t must be a finite"),
                        ((0.1, 1, math.inf), "stuck_speed must be a finite"),
                        ((0.1, 1, 10**400), "stuck_speed must be a finite"),
                        ((0.1, 1, 1e300), "stuck_speed must be a finite"),
                        ((0.1, 1, -1.0), "stuck_speed must be in"),
                        ((0.1, 1, 2.0 * sc.vehicle.Omega_max), "stuck_speed must be in")):
        with pytest.raises(ValueError, match=words):
            oracle.inform_fault(*args)
    for bad in (np.array([0.0, np.nan, 0.0]), np.zeros(2), ["1", "2", "3"], [True] * 3):
        with pytest.raises(ValueError, match="omega0 must be 3 finite real numbers"):
            FaultTolerantController.from_scenario(sc, omega0=bad)


_NUMBER = st.one_of(st.floats(), st.integers(-10**6, 10**6), st.integers(), st.none(),
                    st.booleans(), st.text(max_size=3), st.complex_numbers(),
                    st.integers(10**300, 10**400))
_VECTOR = st.one_of(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5),
                    st.lists(_NUMBER, min_size=3, max_size=3), _NUMBER,
                    st.just(np.zeros((3, 3))))


@settings(max_examples=150, deadline=None)
@given(t=_NUMBER, pos=_VECTOR, vel=_VECTOR, eta=_VECTOR, omega=_VECTOR)
def test_generated_measurements_are_taken_or_refused_by_name(t, pos, vel, eta, omega):
    m = SimpleNamespace(t=t, pos=pos, vel=vel, eta=eta, omega=omega, omega_fdi=None)
    try:
        got = checked_measurement(m)
    except ValueError as exc:
        msg = str(exc)
        assert msg.startswith("measurement ") and "\n" not in msg
        assert any(f"measurement {n} " in msg for n in ("t", "pos", "vel", "eta", "omega"))
        return
    assert math.isfinite(got.t) and abs(got.t) <= 1e9
    for v in (got.pos, got.vel, got.eta, got.omega):
        assert v.shape == (3,) and v.dtype == np.float64 and np.isfinite(v).all()
        assert np.abs(v).max() <= 1e9
