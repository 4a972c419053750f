"""Deprecated path: :mod:`quadftc_pyomo.control.nmpc.controller` (kept for one release,
with a warning); ``SolveTiming`` is in :mod:`quadftc_pyomo.control.nmpc.solvers`."""

from . import _moved
from .control.nmpc import controller, solvers

_names = {"AttitudeCommand": controller, "AttitudeController": controller,
          "SolveTiming": solvers}
__all__ = sorted(_names)
__getattr__ = _moved(__name__, _names)
