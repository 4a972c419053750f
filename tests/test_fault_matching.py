"""Pairing of true fault events with detections in ``summary.json`` (``_match_faults``).

Each fault is paired with the detections at or after its own onset and before the
next fault's; its delay is measured from its own onset. The inputs are made up,
shaped like the run's ``fault_truth`` and ``detections``; the expected values are
worked out by hand in the comments.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.outputs.summary import _match_faults
from quadftc_pyomo.physics.params import QuadParams

P = QuadParams()


def _fault(t, rotor, alpha):
    return {"t": t, "rotor": rotor, "alpha_given": alpha, "hold": False, "alpha_true": alpha}


def _det(t, rotor, alpha):
    return {"t": t, "t_applied": t + 0.005, "rotor": rotor, "alpha_estimated": alpha,
            "case": "2a"}  # fmt: skip


def test_two_events_each_get_their_own_delay_and_estimate():
    faults = [_fault(2.5, 4, 0.66), _fault(3.0, 4, 0.68)]
    dets = [_det(2.511, 4, 0.661), _det(2.52, 4, 0.662), _det(3.013, 4, 0.679)]
    rows = _match_faults(faults, dets)
    assert [r["detected"] for r in rows] == [True, True]
    assert rows[0]["delay_s"] == pytest.approx(0.011)  # 2.511 - 2.5
    assert rows[1]["delay_s"] == pytest.approx(0.013)  # 3.013 - 3.0, not - 2.5
    # the estimate in force at the end of each fault period: the last detection in it
    assert rows[0]["alpha_estimated"] == 0.662 and rows[1]["alpha_estimated"] == 0.679
    assert rows[0]["alpha_error"] == pytest.approx(0.002)
    assert rows[1]["alpha_error"] == pytest.approx(0.001)


def test_a_missed_first_event_does_not_borrow_the_next_events_detection():
    faults = [_fault(2.5, 4, 0.66), _fault(3.0, 2, 0.30)]
    dets = [_det(3.012, 2, 0.31)]
    first, second = _match_faults(faults, dets)
    assert not first["detected"] and first["delay_s"] is None
    assert first["rotor_isolated"] is None and first["alpha_estimated"] is None
    assert second["detected"] and second["rotor_isolated"] == 2
    assert second["delay_s"] == pytest.approx(0.012)


def test_three_events_bounded_by_the_next_onset():
    faults = [_fault(1.0, 1, 0.5), _fault(2.0, 3, 0.6), _fault(3.0, 2, 0.7)]
    # a detection before any fault, one per period, a late one for the third
    dets = [_det(0.4, 2, 0.9), _det(1.02, 1, 0.51), _det(2.0, 3, 0.61), _det(3.5, 2, 0.69)]
    rows = _match_faults(faults, dets)
    assert [r["rotor_isolated"] for r in rows] == [1, 3, 2]
    assert [r["delay_s"] for r in rows] == pytest.approx([0.02, 0.0, 0.5])
    assert [r["alpha_estimated"] for r in rows] == [0.51, 0.61, 0.69]
    # the rows keep the truth they describe
    assert [(r["t"], r["rotor"]) for r in rows] == [(1.0, 1), (2.0, 3), (3.0, 2)]


def test_a_detection_exactly_at_the_next_onset_belongs_to_the_next_event():
    faults = [_fault(1.0, 1, 0.5), _fault(2.0, 3, 0.6), _fault(3.0, 2, 0.7)]
    dets = [_det(2.0, 3, 0.6)]  # [t_k, t_{k+1}): 2.0 is the second event's
    rows = _match_faults(faults, dets)
    assert [r["detected"] for r in rows] == [False, True, False]


def test_window_peak_and_beta_per_event():
    faults = [_fault(1.0, 1, 0.5), _fault(2.0, 3, 0.6)]
    t = np.round(np.arange(0.5, 2.5, 0.001), 9)
    norm_d = np.full(t.size, 1e5)
    norm_d[t == 1.0] = 9e9  # at the onset: outside (t_k, t_k + 0.02]
    norm_d[t == 1.015] = 3e6
    norm_d[t == 1.03] = 8e6  # after the window
    norm_d[t == 2.02] = 5e6  # last sample inside the second window
    log = pd.DataFrame({"t": t, "norm_d": norm_d})
    rows = _match_faults(faults, [], log, P)
    assert rows[0]["max_norm_d_in_window"] == 3e6 and rows[1]["max_norm_d_in_window"] == 5e6
    expected = 3e6 / (math.sqrt(2.0) * P.Omega_max**2)  # (42) solved for beta
    assert rows[0]["beta_for_window"] == pytest.approx(expected, rel=1e-12)
