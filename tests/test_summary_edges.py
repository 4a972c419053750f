"""Edges of ``summary.json``: a fault on rotor 1, rotor 1 at the extremes, empty windows.

Complements ``test_summary.py`` (made-up run, rotor 4): rotor 1 is the first of every
rotor range and the lowest non-zero ``mode_rotor``, so off-by-one slips show only
with it; a fault near the end of a run has no FDI sample in its window.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadftc_pyomo.outputs.summary import _match_faults, summarize
from quadftc_pyomo.physics.params import QuadParams
from tests.test_fault_matching import _fault
from tests.test_summary import _log, _result

P = QuadParams()


def test_rotor_1_faults_are_fault_steps_and_rotor_1_speeds_count():
    log = _log()[0].assign(mode_rotor=[0, 0, 0, 1, 1, 1])
    log.loc[4, "Omega1"] = 100.0  # rotor 1 stuck low: the smallest actual speed
    log.loc[0, "Omega1"] = 9000.0  # and, earlier, the largest
    s = summarize(_result(log=log, faults=[_fault(0.03, 1, 0.5)]))
    assert s["nmpc"]["fault"]["n"] == 3 and s["nmpc"]["healthy"]["n"] == 3
    assert s["yaw"]["max_abs_psi_fault_deg"] == np.rad2deg(3.0)
    assert s["rotor_speeds"]["min_rpm"] == 100.0 and s["rotor_speeds"]["max_rpm"] == 9000.0


def test_a_fault_without_fdi_samples_in_its_window():
    fdi = pd.DataFrame({"t": [0.001, 0.002], "norm_d": [5.0, 7.0]})
    (row,) = _match_faults([_fault(0.5, 1, 0.5)], [], fdi, P)
    assert row["max_norm_d_in_window"] is None and row["beta_for_window"] is None


def test_matching_without_an_fdi_log_gives_no_window_figures():
    det = {"t": 0.51, "t_applied": 0.515, "rotor": 1, "alpha_estimated": 0.49, "case": "2a"}
    for fdi, params in ((None, P), (pd.DataFrame({"t": [], "norm_d": []}), P),
                        (pd.DataFrame({"t": [0.51], "norm_d": [3.0]}), None)):
        (row,) = _match_faults([_fault(0.5, 1, 0.5)], [det], fdi, params)
        assert row["detected"] and row["rotor_isolated"] == 1
        assert "max_norm_d_in_window" not in row and "beta_for_window" not in row
