"""``python -m quadftc_pyomo diagnose``: structural diagnostics of the NMPC models.

For the healthy NMPC (19)-(20) and the NMPC under fault (28) of every rotor:
degrees of freedom with the torques free and fixed, IDAES
``DiagnosticsToolbox.report_structural_issues`` with the torques fixed (the
model must then be square and structurally nonsingular), and the potential
evaluation errors of tan(theta) and 1/cos(theta) in (4), with and without the
pitch bound of D13 (docs/nmpc.md). Numerical diagnostics of IDAES need the ASL
library, which is not available here, so they are not run.
"""

from __future__ import annotations

import io
import logging
from dataclasses import dataclass

import pyomo.environ as pyo

from ...physics.params import QuadParams
from ...spec.config import ControllerSettings
from .model import PITCH_BOUND, build_fault_model, build_healthy_model


@dataclass(frozen=True)
class StructuralReport:
    """Structural facts of one NMPC model.

    Attributes
    ----------
    name : str
    n_torques : int
        Number of scaled torque decision variables ``u``.
    dof_free, dof_fixed : int
        Degrees of freedom with ``u`` free and with ``u`` fixed.
    warnings : list of str
        IDAES structural warnings with ``u`` fixed (empty means square and
        structurally nonsingular).
    eval_errors_bounded, eval_errors_unbounded : list of str
        IDAES potential evaluation errors with the pitch bound and without it.
    text : str
        The IDAES structural report, as printed.
    """

    name: str
    n_torques: int
    dof_free: int
    dof_fixed: int
    warnings: list
    eval_errors_bounded: list
    eval_errors_unbounded: list
    text: str


def _toolbox(m: pyo.ConcreteModel):
    """IDAES DiagnosticsToolbox (imported lazily: it is slow to import)."""
    from idaes.core.util.diagnostics_tools.diagnostics_toolbox import DiagnosticsToolbox

    return DiagnosticsToolbox(m)


def structural_report(m: pyo.ConcreteModel) -> StructuralReport:
    """Degrees of freedom and IDAES structural checks of an NMPC model.

    The model is left as it was found (torques unfixed, pitch bounds set).
    """
    from idaes.core.util.model_statistics import degrees_of_freedom

    dof_free = degrees_of_freedom(m)
    m.u.fix()
    try:
        dof_fixed = degrees_of_freedom(m)
        tb = _toolbox(m)
        warnings, _ = tb._collect_structural_warnings()  # same list as the report
        buf = io.StringIO()
        tb.report_structural_issues(stream=buf)
        bounded = tb._collect_potential_eval_errors()
        for s in m.K:
            m.eta[s, 1].setlb(None)
            m.eta[s, 1].setub(None)
        unbounded = tb._collect_potential_eval_errors()
    finally:
        for s in m.K:
            m.eta[s, 1].setlb(-PITCH_BOUND)
            m.eta[s, 1].setub(PITCH_BOUND)
        m.u.unfix()
    return StructuralReport(
        name=m.name,
        n_torques=len(m.u),
        dof_free=int(dof_free),
        dof_fixed=int(dof_fixed),
        warnings=list(warnings),
        eval_errors_bounded=list(bounded),
        eval_errors_unbounded=list(unbounded),
        text=buf.getvalue(),
    )


def diagnose_cli(args) -> int:
    """Print the structural diagnostics of all NMPC models.

    Parameters
    ----------
    args : argparse.Namespace
        ``args.scenario``: a scenario YAML path whose controller settings are
        used, or None for the defaults.

    Returns
    -------
    int
        0 if every model is square and structurally nonsingular with the
        torques fixed and has no potential evaluation error, else 1.
    """
    settings = ControllerSettings()
    if getattr(args, "scenario", None):
        from ...spec.scenario import load_scenario

        settings = load_scenario(args.scenario).controller
    logging.getLogger("idaes").setLevel(logging.ERROR)
    params = QuadParams()
    models = [build_healthy_model(params, settings.healthy)]
    models += [build_fault_model(params, settings.fault, i) for i in (1, 2, 3, 4)]
    bad = 0
    for m in models:
        r = structural_report(m)
        print(f"== {r.name}: horizon {m.N}, {r.n_torques} torque variables")
        print(f"   degrees of freedom: {r.dof_free} with torques free, "
              f"{r.dof_fixed} with torques fixed")  # fmt: skip
        print("   IDAES structural issues with the torques fixed:")
        print("\n".join("   " + line for line in r.text.splitlines()))
        print(f"   potential evaluation errors (tan, 1/cos of theta in (4)): "
              f"{len(r.eval_errors_bounded)} with |theta| <= {PITCH_BOUND:.4f} rad (D13), "
              f"{len(r.eval_errors_unbounded)} without the bound")  # fmt: skip
        for e in r.eval_errors_unbounded[:3]:
            print("     without bound:", e.splitlines()[0])
        ok = r.dof_fixed == 0 and r.dof_free == r.n_torques and not r.warnings
        ok = ok and not r.eval_errors_bounded
        bad += not ok
        print(f"   verdict: {'ok' if ok else 'PROBLEM'}")
    print("The controller does not solve when the measured |theta| reaches the bound (D13);")
    print("it then sends the safe command of D6 (docs/nmpc.md).")
    return 0 if bad == 0 else 1
