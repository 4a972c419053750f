"""The NMPC solve paths by name: the one list the scenario schema and the factory share.

This module imports nothing of the package, so the scenario settings
(:mod:`quadftc_pyomo.spec.config`) take :data:`SolverPath` from here without
loading a solver; :mod:`.factory` builds a path by name. See docs/nmpc.md.
"""

from __future__ import annotations

from typing import Literal, get_args

SolverPath = Literal["persistent", "rebuild", "sqp", "rti"]
"""``controller.solver`` of a scenario file."""

PATHS: tuple[str, ...] = get_args(SolverPath)
"""Every solve path, in the order of docs/nmpc.md."""
