"""Attitude NMPCs of the paper in Pyomo: healthy (19)-(20) and under fault (23)-(28).

The closed loop uses :class:`.controller.AttitudeController` (``healthy_step``,
``fault_step``, ``reset``, ``solver_info``) and :class:`.controller.AttitudeCommand`.

Modules: :mod:`.model` (Pyomo models), :mod:`.casadi_compile` (Pyomo -> CasADi
for the compiled paths), :mod:`.registry` (the solve paths by name),
:mod:`.factory` (a path by name), :mod:`.solvers` (base classes and the
``persistent`` path), :mod:`.rebuild`, :mod:`.sqp`, :mod:`.cache`, :mod:`.lag`,
:mod:`.controller`, :mod:`.diagnose`. Solve times:
:mod:`quadftc_pyomo.studies.bench`. See docs/nmpc.md.

This package imports none of its modules, so reading :mod:`.registry` loads
no solver.
"""
