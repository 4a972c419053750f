"""Deprecated path: :mod:`quadftc_pyomo.control.fdi` (kept for one release, with a warning)."""

from . import _moved
from .control import fdi as _new

__getattr__ = _moved(__name__, {n: _new for n in dir(_new) if not n.startswith("__")})
