"""The open choices swept with the campaign engine (docs/claims.md).

Two campaigns on the paper's scenario (``scenarios/alpha_change.yaml``, both
fault events), run by ``make sweeps`` into ``results/sweeps/<name>/``:

* ``claims_family``: every member of :func:`family_grid` at today's choices
  -- the share of plausible paper flights for which each claim holds;
* ``claims_choices``: the lateral acceleration at the fault (heading 0,
  climbing) x beta x the Q_dtau scaling of D3 x the FDI rate -- the
  conditions under which each claim holds.

* ``claims_cost``: the lateral acceleration at the fault (heading 0,
  climbing) x the two readings of the cost of D4 (``controller.cost_reading``:
  ``d4``, today's, and ``literal``, (19) as printed), the other choices today's.
"""

from __future__ import annotations

from ...atomic import REPO_ROOT
from ...paper import ALPHA, DETECTION_DELAY_S, STUCK_ROTOR
from ..campaign.spec import campaign_from_dict
from ..family import Member, members, trajectory_axis

A_LATS = (0.0, 0.1, 0.2, 0.4, 0.8, 1.2)
"""[m/s^2] lateral acceleration at 2.5 s: 0 (today's flight) to the family bound
:data:`quadftc_pyomo.studies.family.A_LAT_BOUND`, roughly doubling."""

HEADINGS = (0.0, 90.0, 180.0, 270.0)
"""[deg] directions of the lateral move (0 = +x); a_lat = 0 has one."""

BETAS = (0.0025, 0.005, 0.01, 0.02)
"""Threshold ratios of (42): the paper's 0.01, half and quarter of it, and twice."""

Q_DTAU = {"q0.1": 0.1, "q0.01": 0.01, "q0.001": 0.001}
"""Torque-increment weights of (19), (28) on the D3-scaled torques (same on every axis).

Q (dtau / s)^2 with the scale s of D3 equals (Q / k^2) (dtau / (k s))^2, so a
weight 10x (100x) lighter is the same cost as Table 2's 0.1 on torques scaled by
sqrt(10) s (10 s) instead of s: three readings of "0.1" of Table 2, today's first."""

FDI_HZ = (1000.0, 100.0)
"""Delta_FDI = 1 ms (today's default, D16) and 10 ms (the paper's "two sampling periods")."""

COST_READINGS = ("d4", "literal")
"""The two readings of the cost (19), (28) (docs/nmpc.md, D4); today's first."""

DEFAULTS = {"beta": 0.01, "q_dtau": "q0.1", "fdi_hz": 1000.0, "cost_reading": "d4"}
"""Today's choices (scenarios/alpha_change.yaml)."""


def base_scenario() -> dict:
    """``scenarios/alpha_change.yaml`` resolved, every default written out."""

    from ...spec.scenario import load_scenario, scenario_to_dict

    root = REPO_ROOT
    return scenario_to_dict(load_scenario(root / "scenarios" / "alpha_change.yaml"))


def case_counts(base: dict | None = None) -> dict[str, int]:
    """Number of cases of both campaigns today, by campaign name."""
    from ..campaign.cases import expand

    base = base or base_scenario()
    return {c.name: len(expand(c)) for c in (family_campaign(base), choices_campaign(base),
                                              cost_campaign(base))}


def family_grid() -> list[Member]:
    """The members swept: :data:`A_LATS` x :data:`HEADINGS` x climb/descend (42 flights)."""
    return members(A_LATS, HEADINGS, ("climb", "descend"))


def _q_variant(q: float) -> dict:
    return {"controller.healthy.Q_dtau": {"phi": q, "theta": q, "psi": q},
            "controller.fault.Q_dtau": {"phi": q, "theta": q}}


def family_campaign(base: dict, source: str = "sweeps: claims_family"):
    """The family at today's choices, as a
    :class:`~quadftc_pyomo.studies.campaign.spec.Campaign`."""
    return campaign_from_dict({
        "name": "claims_family", "base": base,
        "description": "The trajectory family at today's choices.",
        "axes": {"trajectory": trajectory_axis(family_grid())}}, source)


def choices_campaign(base: dict, source: str = "sweeps: claims_choices"):
    """a_lat x beta x Q_dtau x FDI rate (heading 0, climbing): 144 cases."""
    fam = members(A_LATS, (0.0,), ("climb",))
    return campaign_from_dict({
        "name": "claims_choices", "base": base,
        "description": "The open choices over the lateral acceleration at the fault.",
        "axes": {"trajectory": trajectory_axis(fam),
                 "fdi.beta": list(BETAS),
                 "variant": {k: _q_variant(q) for k, q in Q_DTAU.items()},
                 "rates.fdi_hz": list(FDI_HZ)}}, source)


def cost_campaign(base: dict, source: str = "sweeps: claims_cost"):
    """a_lat x the two cost readings of D4 (heading 0, climbing), today's other choices."""
    fam = members(A_LATS, (0.0,), ("climb",))
    return campaign_from_dict({
        "name": "claims_cost", "base": base,
        "description": "The two readings of the cost (19), (28) of D4 over the lateral "
                       "acceleration at the fault.",
        "axes": {"trajectory": trajectory_axis(fam),
                 "controller.cost_reading": list(COST_READINGS)}}, source)


# ------------------------------------------------------------------ claims per row
def _num(row, key):
    v = row.get(key)
    return None if v is None or v != v else float(v)  # NaN from pandas


def _within(x, target, tol):
    return x is not None and abs(x - target) <= tol


def row_claims(row: dict, alpha_tol: float, rms_target: float) -> dict[str, bool]:
    """Whether C1-C8 hold for one campaign row (the same tests as
    quadftc_pyomo.studies.claims.checks)."""
    d1, d2 = _num(row, "delay_s"), _num(row, "delay2_s")
    e1, e2 = _num(row, "alpha_error"), _num(row, "alpha_error2")
    rms = _num(row, "rms_m")
    return {
        "C1": row.get("false_alarms") == 0,
        "C2": d1 is not None and d1 <= DETECTION_DELAY_S + 1e-9,
        "C3": _num(row, "rotor_isolated") == STUCK_ROTOR,
        "C4": _within(_num(row, "alpha_true"), ALPHA[0], alpha_tol) and e1 is not None
        and e1 <= alpha_tol,
        "C5": d2 is not None and d2 <= DETECTION_DELAY_S + 1e-9,
        "C6": _num(row, "rotor_isolated2") == STUCK_ROTOR,
        "C7": e2 is not None and e2 <= alpha_tol,
        "C8": row.get("outcome") == "completed" and rms is not None and rms < rms_target,
    }
