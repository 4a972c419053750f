"""Deprecated path: :mod:`quadftc_pyomo.spec.scenario` (kept for one release, with a warning)."""

from . import _moved
from .spec import scenario as _new

__getattr__ = _moved(__name__, {n: _new for n in dir(_new) if not n.startswith("__")})
