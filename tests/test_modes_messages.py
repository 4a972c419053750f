"""What the mode switch tells the user: its refusals and its log lines, with their numbers.

A detected sample without a consistent isolation changes no mode; the user learns of
it from one INFO line per control step, giving the number of such samples since the
last step. Each reconfiguration gets one INFO line with its time and event. The
lines are read through ``getMessage()``, so arguments that do not fit their format
fail here.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from quadftc_pyomo.control.fdi import FDIOutput
from quadftc_pyomo.control.modes import Mode, ModeManager
from quadftc_pyomo.physics.params import QuadParams

P = QuadParams()
OA = (0.66 * P.Omega_max) ** 2


def _sample(t, rotor=None, detected=True):
    z = np.zeros(3)
    return FDIOutput(t, z, z, z, np.array([1.0, 0.0, 1.0]), 2.0**0.5, detected, rotor,
                     OA if rotor else None)  # fmt: skip


def _messages(caplog):
    return [r.getMessage() for r in caplog.records if r.name == "quadftc_pyomo.control.modes"]


def test_mode_refusals():
    with pytest.raises(ValueError, match=r"^a healthy Mode has no Omega_alpha_sq$"):
        Mode(None, 1.0)
    with pytest.raises(ValueError, match=r"^fault Mode needs rotor in 1\.\.4 and Omega_alpha_sq, "
                                         r"got Mode\(rotor=5, Omega_alpha_sq=1\.0\)$"):
        Mode(5, 1.0)
    with pytest.raises(ValueError, match=r"fault Mode needs rotor in 1\.\.4"):
        Mode(2, None)


def test_unisolated_samples_are_counted_and_logged_once_per_step(caplog):
    caplog.set_level(logging.INFO, logger="quadftc_pyomo.control.modes")
    mm = ModeManager(P)
    assert mm.commit(0.0) is None
    assert _messages(caplog) == []  # nothing to say at the first step
    for k in range(1, 4):
        mm.observe(_sample(0.001 * k))  # over the threshold, no consistent isolation
    mm.observe(_sample(0.004, detected=False))
    assert mm.commit(0.01) is None and mm.mode == Mode()
    assert _messages(caplog) == [
        "t = 0.0100 s: 3 FDI samples over the threshold without consistent isolation; "
        "mode kept (Mode(rotor=None, Omega_alpha_sq=None))"]
    assert mm.unisolated == 3
    assert mm.commit(0.02) is None
    assert len(_messages(caplog)) == 1  # the count starts again from zero
    mm.observe(_sample(0.021))
    mm.commit(0.03)
    assert _messages(caplog)[-1].startswith("t = 0.0300 s: 1 FDI samples")
    assert mm.unisolated == 4


def test_a_reconfiguration_is_logged_with_its_event_not_the_unisolated_line(caplog):
    caplog.set_level(logging.INFO, logger="quadftc_pyomo.control.modes")
    mm = ModeManager(P)
    mm.observe(_sample(0.001))  # unisolated ...
    mm.observe(_sample(0.002, rotor=4))  # ... then isolated before the commit
    event = mm.commit(0.01)
    assert event is not None and event.rotor == 4 and event.t_detect == 0.001
    (line,) = _messages(caplog)
    assert line == f"t = 0.0100 s: FDI event {event}"
    assert mm.unisolated == 1
