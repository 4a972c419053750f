"""The paper's reported values, in one place, each with where the paper states it.

Every comparison with the paper (claims, summaries, benchmark, studies) imports
these names; no module repeats the numbers. Section numbers refer to the paper,
*Hierarchical Control of a Quadcopter under Stuck Actuator Fault*
(docs/paper_reading.md). The vehicle's
constants (Sec. 4) are in :mod:`quadftc_pyomo.physics.params`; Table 2's NMPC settings are
the defaults of :mod:`quadftc_pyomo.spec.config`.
"""

from __future__ import annotations

ATTITUDE_PERIOD_S = 0.01
"""Attitude controller period [s]: "run at ... 100 Hz" and "the sampling time (i.e.,
0.01 seconds)", Sec. 4."""

POSITION_PERIOD_S = 0.1
"""Position (FL) controller period [s]: "run at the frequencies of 10 Hz", Sec. 4."""

NMPC_HEALTHY_MEAN_MS = 49.5
"""Mean computing time of the healthy NMPC (19) per step [ms], Sec. 4, Fig. 7."""

NMPC_FAULT_MEAN_MS = 60.0
"""Mean computing time of the fault NMPC (28) per step [ms], Sec. 4, Fig. 7."""

NMPC_MEAN_MS = {"healthy": NMPC_HEALTHY_MEAN_MS, "fault": NMPC_FAULT_MEAN_MS}
"""The two means above by mode name."""

DETECTION_DELAY_S = 0.02
"""Detection "within two sampling time periods (0.02 seconds)", Sec. 4, Fig. 4."""

STUCK_ROTOR = 4
""""the 4th rotor is stuck", Sec. 4, Fig. 3."""

FAULT_TIMES_S = (2.5, 3.0)
"""Onset of the two fault events: "From 2.5 to 3 seconds ... From 3 to 4 seconds", Sec. 4."""

ALPHA = (0.66, 0.68)
"""Stuck values alpha_1 (stuck at its previous speed) and alpha_2, Sec. 4, Fig. 3."""

BETA = 1e-2
"""Threshold ratio beta of (42), Sec. 4."""

DURATION_S = 4.0
"""Length of the paper's flight [s], Sec. 4 ("From 3 to 4 seconds")."""
