"""A family of plausible paper flights (docs/claims.md).

The paper fixes only: a feasible smooth trajectory over 4 s with psi_r = 0,
and rotor 4 at 0.66 Omega_max when it sticks at 2.5 s (then 0.68 from 3 s).
Today's ``paper`` trajectory is one quiet flight meeting this (x and y at rest
from 2.2 s). A :class:`Member` is that flight plus

* a **lateral move in progress at the fault**: a septic step of
  :data:`T_LAT` s along heading ``heading_deg`` in the horizontal plane,
  placed so that its acceleration peaks (a flat extremum, zero jerk) at
  2.5 s with magnitude ``a_lat`` [m/s^2];
* a **vertical motion** chosen so that the thrust at 2.5 s is the one of
  today's flight, ||acc + g e_z|| = c0, i.e. the same hover-equivalent speed
  (0.660 Omega_max): ``climb`` scales today's climb, ``descend`` replaces it by
  a descent whose downward acceleration peaks at 2.5 s.

Nothing here reads a claim under test (no detection time, no tracking figure):
the members are fixed by the paper's constraints only (the bound on a_lat is
where rotor 4's held speed would leave 0.66, :data:`A_LAT_BOUND`).
``Member(0, 0, "climb")`` is today's trajectory, move for move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..control.trajectory import PAPER_START, PAPER_STEPS, make_trajectory
from ..physics.params import QuadParams
from ..spec.trajectories import TrajectorySettings

T_FAULT = 2.5
"""[s] the paper's first fault event (Sec. 4)."""

T_LAT = 1.0
"""[s] length of the lateral move: ends at 3.22 s, at rest before the end at 4 s."""

T_DESCENT = 2.0
"""[s] length of the descent of the ``descend`` members: ends at 3.95 s."""

U_PEAK = (5.0 - math.sqrt(5.0)) / 10.0
"""Where s''(u) of the septic step peaks (docs/trajectory.md): u = 0.2764."""

S2_PEAK = 420.0 * U_PEAK**2 * (1.0 - U_PEAK) ** 2 * (1.0 - 2.0 * U_PEAK)
"""Peak s''(u) = 7.513: a step of D over T peaks at 7.513 D / T^2."""

A_LAT_BOUND = 1.2
"""[m/s^2] the family's bound on ``a_lat``. The tilt limit allows 4.76 m/s^2
(:func:`a_lat_max`), but a lateral acceleration at 2.5 s also asks for roll/pitch
torques (the snap of the move, the feedback), which move rotor 4 off the
hover-equivalent speed: in closed loop its held speed at 2.5 s is 0.6563 at
1.2 m/s^2 on the worst heading (45 deg) and 0.6539 at 1.6 m/s^2, outside the
paper's "0.66" (two decimals: 0.66 +- 0.005). So the paper's own constraint,
not a claim under test, bounds the family (``tests/test_family.py``)."""

ALPHA_1_TOL = 0.005
"""The paper reports alpha_1 = 0.66 with two decimals: every member holds 0.66 +- 0.005."""

VERTICAL = ("climb", "descend")
AXES = ("x", "y", "z")


def _paper_at_fault(params: QuadParams) -> tuple[float, float]:
    """Today's vertical acceleration a_z0 and thrust per mass c0 = ||acc + g e_z|| at 2.5 s."""
    ref = make_trajectory(TrajectorySettings(kind="paper"), 4.0)(T_FAULT)
    a = ref.acc
    return float(a[2]), math.sqrt(a[0] ** 2 + a[1] ** 2 + (a[2] + params.g) ** 2)


def a_lat_max(params: QuadParams | None = None, eps_max_deg: float = 30.0) -> float:
    """The vehicle's bound on ``a_lat`` [m/s^2]: the tilt limit eps_max of (17) at thrust c0.

    With the thrust per mass fixed at c0 by the stuck value, a lateral
    acceleration a tilts the thrust by asin(a / c0); eps_max bounds it.
    """
    params = params or QuadParams()
    return _paper_at_fault(params)[1] * math.sin(math.radians(eps_max_deg))


@dataclass(frozen=True)
class Member:
    """One flight of the family: lateral acceleration at 2.5 s, its heading, climb or descent."""

    a_lat: float = 0.0
    heading_deg: float = 0.0
    vertical: str = "climb"

    def __post_init__(self) -> None:
        if not 0.0 <= self.a_lat <= A_LAT_BOUND:
            raise ValueError(f"a_lat must be in [0, {A_LAT_BOUND}] m/s^2 (the family's "
                             f"bound), got {self.a_lat!r}")
        if self.vertical not in VERTICAL:
            raise ValueError(f"vertical must be one of {VERTICAL}, got {self.vertical!r}")

    @property
    def label(self) -> str:
        """Short name used as the campaign's trajectory label."""
        return f"a{self.a_lat:g}_h{self.heading_deg:g}_{self.vertical}"

    def moves(self, params: QuadParams | None = None) -> list[dict]:
        """The septic steps (axis, t0, T, D) of this member, today's first."""
        params = params or QuadParams()
        az0, c0 = _paper_at_fault(params)
        # ||(a_lat, a_z + g)|| = c0: a_z + g = sqrt(c0^2 - a_lat^2), without cancellation
        az = az0 - self.a_lat**2 / (math.sqrt(c0 * c0 - self.a_lat**2) + c0)
        out = [_step(ax, t0, T, D) for ax, t0, T, D in PAPER_STEPS if ax != 2]
        if self.vertical == "climb":
            ax, t0, T, D = PAPER_STEPS[2]
            out.append(_step(ax, t0, T, D * (az / az0)))  # today's climb, rescaled at 2.5 s
        else:
            t0 = T_FAULT - U_PEAK * T_DESCENT  # downward acceleration peaks at 2.5 s
            out.append(_step(2, t0, T_DESCENT, az * T_DESCENT**2 / S2_PEAK))
        if self.a_lat > 0.0:
            d = self.a_lat * T_LAT**2 / S2_PEAK
            h = math.radians(self.heading_deg)
            t0 = T_FAULT - U_PEAK * T_LAT  # lateral acceleration peaks at 2.5 s
            out += [_step(k, t0, T_LAT, d * c) for k, c in ((0, math.cos(h)), (1, math.sin(h)))
                    if abs(c) > 1e-12]
        return out

    def trajectory(self, params: QuadParams | None = None) -> dict:
        """The ``trajectory`` section (kind ``steps``) of this member."""
        return {"kind": "steps", "params": {"start": list(PAPER_START),
                                            "moves": self.moves(params)}}


def _step(axis: int, t0: float, T: float, D: float) -> dict:
    return {"axis": AXES[axis], "t0": float(t0), "T": float(T), "D": float(D)}


def members(a_lats, headings=(0.0,), verticals=("climb",)) -> list[Member]:
    """The product a_lat x heading x vertical; one member per a_lat = 0 and vertical."""
    out: list[Member] = []
    for v in verticals:
        for a in a_lats:
            for h in (headings if a > 0 else headings[:1]):
                out.append(Member(float(a), float(h), v))
    return out


def trajectory_axis(family: list[Member]) -> dict[str, dict]:
    """The campaign's ``trajectory`` axis: label -> trajectory section."""
    return {m.label: m.trajectory() for m in family}


def parse_label(label: str) -> Member:
    """The member of a :attr:`Member.label`."""
    a, h, v = label.split("_")
    return Member(float(a[1:]), float(h[1:]), v)
