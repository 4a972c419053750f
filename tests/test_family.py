"""The trajectory family: every member meets the paper's constraints.

The paper fixes a feasible smooth 4 s flight with psi_r = 0 and rotor 4 at
0.66 Omega_max when it sticks at 2.5 s. Open loop: the thrust asked for at
2.5 s is today's for every member (so is the hover-equivalent speed, 0.660).
Closed loop: rotor 4's held speed at 2.5 s is 0.66 +- ALPHA_1_TOL (the
paper's two decimals), on the worst members here and on the whole swept grid
in the slow test and in the committed campaign rows.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control.trajectory import hover_equivalent_speeds, make_trajectory
from quadftc_pyomo.loop.simulation import simulate
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.scenario import load_scenario, scenario_from_dict, scenario_to_dict
from quadftc_pyomo.spec.trajectories import TrajectorySettings
from quadftc_pyomo.studies.family import (
    A_LAT_BOUND,
    ALPHA_1_TOL,
    T_FAULT,
    Member,
    a_lat_max,
    parse_label,
)
from quadftc_pyomo.studies.feasibility import check_flyable, time_grid
from quadftc_pyomo.studies.sweeps.choices import family_grid

P = QuadParams()
ROOT = Path(__file__).resolve().parent.parent
PAPER = make_trajectory(TrajectorySettings(), 4.0)
GRID = family_grid()


def _traj(m: Member):
    tr = m.trajectory()
    return make_trajectory(TrajectorySettings(tr["kind"], tr["params"]), 4.0)


def test_the_grid_spans_the_axes():
    assert len(GRID) == len({m.label for m in GRID}) == 42
    assert {m.vertical for m in GRID} == {"climb", "descend"}
    assert max(m.a_lat for m in GRID) == A_LAT_BOUND
    assert A_LAT_BOUND < a_lat_max(P)  # inside the tilt limit of (17)


@pytest.mark.parametrize("m", GRID, ids=lambda m: m.label)
def test_every_member_asks_for_todays_thrust_and_lateral_acceleration_at_the_fault(m):
    ref, paper = _traj(m)(T_FAULT), PAPER(T_FAULT)
    thrust = np.linalg.norm(ref.acc + np.array([0.0, 0.0, P.g]))
    assert thrust == pytest.approx(np.linalg.norm(paper.acc + [0.0, 0.0, P.g]), rel=1e-12)
    assert math.hypot(ref.acc[0], ref.acc[1]) == pytest.approx(m.a_lat, abs=1e-12)
    if m.a_lat:  # in the member's heading, at a flat extremum (zero jerk)
        h = math.radians(m.heading_deg)
        np.testing.assert_allclose(ref.acc[:2], m.a_lat * np.array([math.cos(h), math.sin(h)]),
                                   atol=1e-12)
        later = _traj(m)(T_FAULT + 1e-3).acc
        assert math.hypot(*later[:2]) == pytest.approx(m.a_lat, rel=1e-4)
    speed = hover_equivalent_speeds(P, ref)[3] / P.Omega_max
    assert abs(speed - 0.66) <= 1e-3
    assert ref.psi == 0.0


@pytest.mark.parametrize("m", GRID, ids=lambda m: m.label)
def test_every_member_is_smooth_at_rest_at_both_ends_and_flyable(m):
    traj = _traj(m)
    for t in (0.0, 4.0):
        np.testing.assert_array_equal(traj(t).vel, 0.0)
        np.testing.assert_allclose(traj(t).acc, 0.0, atol=1e-15)
    assert traj.end <= 4.0
    assert check_flyable(P, traj, time_grid(0.0, 4.0)) is None


def test_the_quiet_member_is_todays_trajectory_bit_for_bit():
    traj = _traj(Member(0.0, 0.0, "climb"))
    for t in np.linspace(0.0, 4.0, 401):
        a, b = traj(t), PAPER(t)
        for name in ("pos", "vel", "acc"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_descending_members_descend_and_climbing_ones_climb_at_the_fault():
    assert _traj(Member(0.4, 90.0, "climb"))(T_FAULT).vel[2] > 0.0
    assert _traj(Member(0.4, 90.0, "descend"))(T_FAULT).vel[2] < 0.0


@pytest.mark.parametrize("bad", [{"a_lat": -0.1}, {"a_lat": A_LAT_BOUND + 0.01},
                                 {"vertical": "hover"}])
def test_a_member_outside_the_family_is_refused(bad):
    with pytest.raises(ValueError, match="a_lat|vertical"):
        Member(**bad)


def test_labels_round_trip():
    for m in GRID:
        assert parse_label(m.label) == m


def _held(m: Member) -> float:
    base = scenario_to_dict(load_scenario(ROOT / "scenarios" / "alpha_change.yaml"))
    base.update(trajectory=m.trajectory(), duration=T_FAULT + 0.01,
                faults=[{"t": T_FAULT, "rotor": 4, "alpha": "hold"}])
    return simulate(scenario_from_dict(base)).summary["faults"][0]["alpha_true"]


def test_the_worst_member_holds_rotor_4_at_0_66_in_closed_loop():
    # the diagonal heading moves rotor 4 most (0.6563 at the bound); 1.6 m/s^2 would not hold
    assert abs(_held(Member(A_LAT_BOUND, 45.0, "climb")) - 0.66) <= ALPHA_1_TOL


@pytest.mark.slow
@pytest.mark.parametrize("m", GRID, ids=lambda m: m.label)
def test_every_member_holds_rotor_4_at_0_66_in_closed_loop(m):
    assert abs(_held(m) - 0.66) <= ALPHA_1_TOL


def test_the_committed_family_rows_hold_rotor_4_at_0_66():
    path = ROOT / "results" / "sweeps" / "claims_family" / "rows.jsonl"
    if not path.exists():
        pytest.fail("results/sweeps/claims_family missing: run `make sweeps` and commit it")
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    labels = {r["case.trajectory"] for r in rows}
    assert labels == {m.label for m in GRID}
    assert all(abs(r["alpha_true"] - 0.66) <= ALPHA_1_TOL for r in rows)
