"""What the scenario settings are made of: their choices, axes and sanity bounds.

The ``Literal`` kinds name the allowed words of a key (docs/scenario.md); the
bounds are sanity limits inside each key's domain, far beyond any use here
(docs/scenario.md, "Bounds"). The settings of :mod:`.config` declare their keys
with these.
"""

from __future__ import annotations

import math
from typing import Literal

from .schema import Bound

TrajectoryKind = Literal["paper", "hover", "steps", "waypoints", "circle", "lemniscate"]
FDIMode = Literal["paper", "observe", "oracle"]  # the FTC, the FDI only observing, the fault known
InversionRate = Literal["position", "attitude"]  # D14: where the FL inversion (1b)-(2) is redone
CostReading = Literal["d4", "literal"]  # D4: two readings of the cost (19), (28)
ControllerName = Literal["paper", "no_ftc", "oracle", "thrust_dir", "thrust_dir_oracle"]  # registry
ThrustReference = Literal["direction", "inversion"]  # docs/thrust_direction.md (TD3), (TD4)
NMPCObjective = Literal["angles", "thrust_dir", "thrust_dir_inversion"]  # which state cost
IMPORT_PATH = (r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*"
               r":[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
"""``package.module:Class`` of a user's controller (the class may be nested: ``m:Outer.In``)."""
HOLD = "hold"
"""Fault value meaning: stuck at the rotor's actual speed at fault time."""
NO_RANGE = "none"
"""Gyro range value meaning: no full-scale range, the rates are not clipped."""

HEALTHY_AXES = ("phi", "theta", "psi")  # (19): roll, pitch, yaw controlled
FAULT_AXES = ("phi", "theta")  # (28): yaw uncontrolled under fault
POSITION_AXES = ("x", "y", "z")
MAX_PIECES = 1000  # [-] moves or waypoints of a trajectory: each is checked on its own scale
MAX_DURATION = 600.0  # [s] longest run accepted: flights of minutes (docs/scenario.md, Bounds)

# Sanity bounds inside each key's domain, each far beyond any use here (docs/scenario.md, Bounds)
RATE_BOUND = Bound(1e-3, 1e6, "sanity bound: from one step per 1000 s to 1 us steps; "
                   "a run's cost is bounded too")
WEIGHT_BOUND = Bound(None, 1e6, "sanity bound: weights act on scaled variables of order 1")
GAIN_BOUND = Bound(None, 1e6, "sanity bound: poles of 1000 rad/s and beyond")
NOISE_BOUND = Bound(None, 10.0, "sanity bound: 570 deg/s per sample")
ANGLE_NOISE_BOUND = Bound(None, 1.0, "sanity bound: 57 deg per sample")
POS_NOISE_BOUND = Bound(None, 100.0, "sanity bound: 100 m (m/s) per sample")
POSITION_BOUND = Bound(-1e4, 1e4, "sanity bound: 10 km from the origin")
TIME_BOUND = Bound(None, 1e4, "sanity bound: far beyond the longest run (600 s)")


def degrees(rad: float) -> float:
    """rad -> deg, rounded to 12 digits when that reads back to the same rad (30, not 30.000..4)."""
    deg = math.degrees(rad)
    short = float(f"{deg:.12g}")
    return short if math.radians(short) == rad else deg
