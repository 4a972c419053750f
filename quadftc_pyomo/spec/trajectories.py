"""The ``trajectory`` section of a scenario: its kinds and the ``params`` keys of each.

The reference trajectories themselves are in
:mod:`quadftc_pyomo.control.trajectory` (docs/trajectory.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .kinds import MAX_PIECES, POSITION_AXES, POSITION_BOUND, TIME_BOUND, TrajectoryKind
from .rules import increasing
from .schema import Bound, Choice, Items, Key, Number, Section, Variant, Vector, key

_METRES = Number(unit="m", bound=POSITION_BOUND)
_POINT = Vector(POSITION_AXES, _METRES, unit="m")
_SECONDS = Number(0.0, unit="s", bound=TIME_BOUND)
_LENGTH = Number(0.0, lo_open=True, unit="s", bound=Bound(1e-3, 1e4, "sanity bound: 1 ms to "
                                                          "far beyond the longest run"))


@dataclass(frozen=True)
class StepMove:
    """One rest-to-rest septic smooth step of ``D`` m along ``axis`` over [t0, t0 + T]."""

    axis: str = field(metadata=key(Choice(POSITION_AXES), doc="the axis moved"))
    t0: float = field(metadata=key(_SECONDS, unit="s", doc="start of the move"))
    T: float = field(metadata=key(_LENGTH, unit="s", doc="length of the move"))
    D: float = field(metadata=key(_METRES, unit="m", doc="displacement"))


@dataclass(frozen=True)
class Waypoint:
    """The reference passes through ``position`` at time ``t``."""

    t: float = field(metadata=key(_SECONDS, unit="s", doc="time of passage"))
    position: tuple[float, float, float] = field(metadata=key(_POINT, unit="m"))


def _periodic(size: str, size_doc: str, turn: str) -> dict[str, Key]:
    """Keys of a closed path flown ``turns`` times with a smooth ramp in and out (circle...)."""
    return {
        "centre": Key(Vector(("x", "y"), _METRES, unit="m"), unit="m", required=True,
                      doc="horizontal centre"),
        "height": Key(_METRES, unit="m", value=1.0, doc="altitude z of the path"),
        size: Key(Number(0.0, lo_open=True, unit="m", bound=POSITION_BOUND), unit="m",
                  required=True, doc=size_doc),
        "period": Key(_LENGTH, unit="s", required=True, doc=f"time of one {turn} at full speed"),
        "turns": Key(Number(0.0, lo_open=True, bound=Bound(None, 1e4, "sanity bound")),
                     value=1.0, doc=f"{turn}s flown, ramps included; then at rest at the start"),
        "ramp": Key(_LENGTH, unit="s", value=1.0,
                    doc="ramp-in (and -out) time of the phase rate: starts and ends at rest"),
    }


TRAJECTORY_PARAMS: dict[str, dict[str, Key]] = {
    "paper": {},
    "hover": {"position": Key(_POINT, unit="m", required=True, doc="the position held")},
    "steps": {
        "start": Key(_POINT, unit="m", required=True, doc="position at t = 0, at rest"),
        "moves": Key(Items(Section(StepMove), "moves", most=MAX_PIECES), value=(),
                     doc="septic smooth steps, summed per axis"),
    },
    "waypoints": {
        "points": Key(Items(Section(Waypoint), "waypoints", pair=increasing("waypoint"),
                            least=2, most=MAX_PIECES), required=True,
                      doc="at least 2; at rest at the first and the last; septic legs (C3)"),
    },
    "circle": _periodic("radius", "radius; starts at centre + (radius, 0)", "lap"),
    "lemniscate": _periodic("size", "half-width a of the figure eight (x = a sin, "
                            "y = a/2 sin 2); starts at the centre", "figure eight"),
}
"""The ``params`` keys of each trajectory kind (docs/trajectory.md)."""


@dataclass(frozen=True)
class TrajectorySettings:
    """Reference trajectory; see docs/trajectory.md."""

    kind: TrajectoryKind = field(default="paper", metadata=key(
        Choice.of(TrajectoryKind), source="paper Sec. 4: a feasible smooth trajectory",
        doc="`paper`: the paper's scenario; `hover`, `steps`, `waypoints`, `circle`, "
            "`lemniscate`: see docs/trajectory.md"))
    params: dict = field(default_factory=dict, metadata=key(
        Variant("kind", TRAJECTORY_PARAMS), doc="keys by kind"))
