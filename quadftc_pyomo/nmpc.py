"""Deprecated path: :mod:`quadftc_pyomo.control.nmpc.controller` (kept for one release,
with a warning); ``SolveTiming`` is in :mod:`quadftc_pyomo.control.nmpc.solvers`."""

from . import _moved
from .control.nmpc import controller, solvers

__getattr__ = _moved(__name__, {"AttitudeCommand": controller, "AttitudeController": controller,
                                "SolveTiming": solvers})
