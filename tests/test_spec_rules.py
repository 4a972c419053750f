"""The scenario's rules across keys are written once: the rate rule the loader and the
schedule share, and the NMPC's dt set only from ``rates.attitude_hz``."""

import dataclasses

import pytest

from quadftc_pyomo.control.ftc import Schedule, steps_per
from quadftc_pyomo.errors import ScenarioError
from quadftc_pyomo.spec.config import NMPCSettings, Rates, Scenario, healthy_nmpc_defaults
from quadftc_pyomo.spec.rules import integer_multiples, integer_ratio
from quadftc_pyomo.spec.scenario import scenario_from_dict, scenario_to_dict

PAIRS = [(1000.0, 100.0, 10), (1000.0, 1000.0, 1), (1000.0, 3.0, None), (100.0, 1000.0, None),
         (3e5, 1e5 * (1 + 5e-10), 3), (3e5, 1e5 * (1 + 5e-9), None)]


@pytest.mark.parametrize(("fast", "slow", "k"), PAIRS)
def test_the_loader_and_the_schedule_agree_on_which_rates_divide(fast, slow, k):
    assert integer_ratio(fast, slow) == k
    rates = Rates(plant_hz=fast, attitude_hz=slow, position_hz=slow, fdi_hz=fast)
    assert (integer_multiples(rates) is None) == (k is not None)
    if k is None:
        with pytest.raises(ValueError, match="not a multiple"):
            steps_per(fast, slow)
        with pytest.raises(ValueError):
            Schedule.from_rates(rates)
    else:
        assert steps_per(fast, slow) == k
        assert Schedule.from_rates(rates).k_attitude == k


def test_a_rate_that_does_not_divide_is_refused_by_the_loader():
    with pytest.raises(ScenarioError, match="integer multiple"):
        scenario_from_dict({"name": "r", "duration": 1.0, "rates": {"attitude_hz": 300.0}})


def test_the_nmpc_dt_follows_the_attitude_rate_however_the_scenario_is_made():
    loaded = scenario_from_dict({"name": "r", "duration": 1.0, "rates": {"attitude_hz": 50.0,
                                                                         "position_hz": 10.0}})
    assert loaded.controller.healthy.dt == loaded.controller.fault.dt == 1 / 50.0
    replaced = dataclasses.replace(loaded, rates=Rates(attitude_hz=200.0, position_hz=10.0))
    assert replaced.controller.healthy.dt == replaced.controller.fault.dt == 1 / 200.0
    built = Scenario(name="b", duration=1.0)
    assert built.controller.healthy.dt == 1 / Rates().attitude_hz
    alone = NMPCSettings(horizon=5, Q_eta=(1.0,) * 3, Q_dtau=(0.1,) * 3)
    assert alone.dt == 1 / Rates().attitude_hz
    assert healthy_nmpc_defaults().dt == 1 / Rates().attitude_hz


def test_dt_and_the_cost_reading_are_not_keys():
    d = scenario_to_dict(scenario_from_dict({"name": "r", "duration": 1.0}))
    assert "dt" not in d["controller"]["healthy"] and "cost_reading" not in d["controller"]["fault"]
    with pytest.raises(ScenarioError, match="dt"):
        scenario_from_dict({"name": "r", "duration": 1.0, "controller": {"healthy": {"dt": 0.02}}})
