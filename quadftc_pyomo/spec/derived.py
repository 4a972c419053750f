"""Values of the settings that are not keys but follow from keys (docs/scenario.md).

Each NMPC's prediction step Delta t of (18) is one attitude period, and its cost
reading is ``controller.cost_reading`` (D4). :class:`~.config.Scenario` applies
:func:`follow_keys` when it is built, so the values follow the keys whether the
scenario was loaded from a file or made with ``dataclasses.replace``; the
loader leaves them alone.
"""

from __future__ import annotations

import dataclasses
from typing import Any


def nmpc_dt(rates: Any) -> float:
    """Delta t of (18) [s]: one period of the attitude rate, 1 / ``rates.attitude_hz``."""
    return rates.dt_attitude


def follow_keys(controller: Any, rates: Any) -> Any | None:
    """``controller`` with each NMPC's ``dt`` and ``cost_reading`` following the keys, or
    None when they already do."""
    dt = nmpc_dt(rates)
    fixed = {name: dataclasses.replace(s, dt=dt, cost_reading=controller.cost_reading)
             for name in ("healthy", "fault") for s in (getattr(controller, name),)
             if s.dt != dt or s.cost_reading != controller.cost_reading}
    return dataclasses.replace(controller, **fixed) if fixed else None
