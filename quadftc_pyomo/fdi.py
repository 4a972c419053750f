"""Deprecated path: :mod:`quadftc_pyomo.control.fdi` (kept for one release, with a warning)."""

from . import _moved, _public
from .control import fdi as _new

_names = _public(_new)
__all__ = sorted(_names)
__getattr__ = _moved(__name__, _names)
