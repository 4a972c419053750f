"""Attitude NMPCs of the paper in Pyomo: healthy (19)-(20) and under fault (23)-(28).

Public API used by the closed loop:

- :class:`AttitudeController` with ``healthy_step``, ``fault_step``, ``reset``
  and ``solver_info``;
- :class:`AttitudeCommand`, :class:`SolveTiming`.

Modules: :mod:`.model` (Pyomo models), :mod:`.casadi_compile` (Pyomo -> CasADi
for the ``persistent`` path), :mod:`.solvers` (``persistent`` and ``rebuild``
solve paths), :mod:`.controller`, :mod:`.diagnose`. Solve times:
:mod:`quadftc_pyomo.studies.bench`. See docs/nmpc.md.
"""

from .controller import AttitudeCommand, AttitudeController
from .solvers import SolveTiming

__all__ = ["AttitudeCommand", "AttitudeController", "SolveTiming"]
