"""Deprecated path: :mod:`quadftc_pyomo.physics.plant` (kept for one release, with a warning)."""

from . import _moved, _public
from .physics import plant as _new

_names = _public(_new)
__all__ = sorted(_names)
__getattr__ = _moved(__name__, _names)
