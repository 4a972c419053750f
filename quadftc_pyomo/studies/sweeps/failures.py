"""How each check of ``results/claims.md`` would fail (docs/claims.md).

Every row of the claims table can fail; this is what makes it fail, printed
under the table by :func:`quadftc_pyomo.studies.claims.render.claims_markdown`.
"""

from __future__ import annotations

FAILS = {
    "C1": "a detection before 2.5 s (a false alarm) in the run.",
    "C2": "a first detection later than 0.02 s after 2.5 s, or none; the sweeps show where.",
    "C3": "the first reconfiguration names a rotor other than 4.",
    "C4": "rotor 4's held speed off 0.66 by more than 0.01, or the estimate (43) off it.",
    "C5": "the change of stuck value at 3 s detected later than 0.02 s, or not.",
    "C6": "the reconfiguration after 3 s names a rotor other than 4.",
    "C7": "the estimate (43) after 3 s off the true 0.68 by more than 0.01.",
    "C8": "the run does not complete, or its RMS position error is 5 cm or more.",
    "C9": "the applied yaw torque differs from (26) recomputed from the logged references "
          "(the fault NMPC or the allocation does not use (26)), or the yaw stays within "
          "10 deg under fault (it is regulated), or no log check is available.",
    "C10": "the final clip changes some reference by more than 1e-6 Omega_max^2 in any run "
           "((20)/(25) not respected by the NMPC), the recomputed references differ from the "
           "logged ones, or no run has the constraints active.",
    "T1": "n/a (a measurement, compared with the paper).",
    "T2": "n/a (a measurement, compared with the paper).",
    "T3": "some path's p99 NMPC time at or below 10 ms.",
    "T4": "the fault NMPC not slower than the healthy one on the persistent path.",
    "S": "a fault not detected, isolated or estimated, a false alarm, or RMS >= 5 cm.",
    "I": "n/a (an improvement, reported).",
    "N1": "the fastest FDI clean at a lower gyro noise than the 10 ms FDI.",
}
"""How each check would fail (docs/claims.md); S*, I* by their letter."""


def how_it_fails(cid: str) -> str:
    """The text of :data:`FAILS` for claim id ``cid`` (S*, I* by their letter; "?" if none)."""
    return FAILS.get(cid, FAILS.get(cid.rstrip("0123456789"), "?"))
