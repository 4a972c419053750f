"""Deprecated path: :mod:`quadftc_pyomo.loop.simulation` (kept for one release, with a warning)."""

from . import _moved
from .loop import simulation as _new

__getattr__ = _moved(__name__, {n: _new for n in dir(_new) if not n.startswith("__")})
