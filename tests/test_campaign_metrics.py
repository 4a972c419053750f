"""The campaign's metrics of one run, on logs made by hand: each is taken over its own window
(from the first fault on), never over the whole run (docs/campaign.md)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from quadftc_pyomo.studies.campaign import metrics as mt


def _log(t_fault: float, before: float, after: float, tilt_before: float, tilt_after: float):
    """A 2 s log at 100 Hz: position error ``before``/``after`` [m] along x, roll likewise
    [rad], the step at ``t_fault``."""
    t = np.round(np.arange(201) * 0.01, 10)
    late = t >= t_fault - 1e-9
    zeros = np.zeros_like(t)
    return pd.DataFrame({"t": t, "x": np.where(late, after, before), "y": zeros, "z": zeros + 1.0,
                         "x_r": zeros, "y_r": zeros, "z_r": zeros + 1.0,
                         "phi": np.where(late, tilt_after, tilt_before), "theta": zeros})


def test_rms_and_tilt_after_the_fault_leave_out_what_came_before():
    log = _log(1.0, before=0.6, after=0.2, tilt_before=math.radians(50), tilt_after=0.1)
    m = mt._after_fault(log, 1.0)
    assert m["rms_after_fault_m"] == pytest.approx(0.2, rel=1e-12)
    assert m["max_tilt_deg"] == pytest.approx(math.degrees(0.1), rel=1e-12)
    # a window that began at the start would mix in the 0.6 m and 50 deg before the fault
    whole = mt._after_fault(log, 0.0)
    assert whole["rms_after_fault_m"] > 0.4 and whole["max_tilt_deg"] == pytest.approx(50.0)


def test_loss_of_control_is_looked_for_from_the_fault_on():
    # 1.5 m off before the fault (a take-off transient), 0.1 m after it: control kept
    log = _log(1.0, before=1.5, after=0.1, tilt_before=0.0, tilt_after=0.0)
    assert mt.loss_of_control(log, 1.0, diverged=False) == (False, None)
    # lost at the first step at or after the fault where the error exceeds 1 m
    lost = _log(1.0, before=0.1, after=1.2, tilt_before=0.0, tilt_after=0.0)
    assert mt.loss_of_control(lost, 1.0, diverged=False) == (True, pytest.approx(1.0))
    tilted = _log(0.5, before=0.0, after=0.0, tilt_before=0.0, tilt_after=math.radians(61))
    assert mt.loss_of_control(tilted, 0.5, diverged=False) == (True, pytest.approx(0.5))
    # a diverged run has lost control by definition, at its last step
    assert mt.loss_of_control(log, 1.0, diverged=True) == (True, pytest.approx(2.0))
