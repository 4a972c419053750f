"""What a claim is and what it must reach: the row type and this package's targets.

The paper's own numbers are in :mod:`quadftc_pyomo.paper`; the values below are
this reproduction's. :mod:`.checks` compares run summaries with them,
:mod:`.render` writes the rows; the sweeps (:mod:`quadftc_pyomo.studies.sweeps`)
read the same tolerances, so that a campaign row and ``claims.md`` judge alike.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...paper import ATTITUDE_PERIOD_S

ALPHA_TOL = 0.01
"""Stuck-value estimate within this of the truth: this package's target,
not a number of the paper (which shows the estimate on Fig. 3 only)."""

RMS_TARGET_M = 0.05
"""RMS position error [m] taken as "tracking kept": this package's target;
the paper shows the tracking on Fig. 6 without a number."""

PERIOD_MS = 1e3 * ATTITUDE_PERIOD_S
SRC = "alpha_change"  # the paper's scenario, source of the C* and T* rows
MODES = ("healthy", "fault")
CLAIM_FIELDS = ("id", "claim", "paper", "reproduced", "holds", "holds_when", "share", "kind",
                "source", "note")
SWEPT = ("C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8")
"""Claims whose verdict depends on the open choices: they get "holds when" and the share."""

YAW_DRIFT_DEG = 10.0
"""C9: under fault the yaw must drift beyond this (the healthy NMPC keeps it within ~0.1 deg)."""


@dataclass(frozen=True)
class Claim:
    """One row of claims.csv. ``kind`` is "timing" for machine-dependent rows."""

    id: str
    claim: str
    paper: str
    reproduced: str
    holds: str  # "yes", "no" or "n/a"
    holds_when: str = ""  # the condition found by `make sweeps` (results/sweeps/holds.json)
    share: str = ""  # share of the trajectory family for which it holds
    kind: str = "result"
    source: str = ""
    note: str = ""
