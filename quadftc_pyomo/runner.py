"""Run a scenario and write its results: ``python -m quadftc_pyomo run``.

Output folder (default ``results/<scenario name>/``):

* ``log.csv`` one row per attitude step, ``fdi.csv`` one row per FDI sample;
* ``summary.json`` (outcome, detections, tracking, NMPC timing), written last;
* ``config.yaml`` the resolved scenario, ``manifest.json`` versions and git revision;
* the run's figures (PNG).

Every file is written to a temporary name and renamed into place, so an
interrupted run never leaves a truncated file that looks complete.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

from .atomic import atomic_write_json, atomic_write_text
from .config import Scenario
from .errors import UserError
from .simulation import Outcome, SimulationResult, simulate


def _git_revision() -> str | None:
    here = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=5, check=False,
        )
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def manifest(result: SimulationResult) -> dict:
    """Versions of everything that produced a result."""
    import casadi
    import numpy
    import pandas
    import pyomo.version

    from . import __version__

    return {
        "quadftc_pyomo": __version__,
        "git_revision": _git_revision(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "pyomo": pyomo.version.version,
        "casadi": casadi.__version__,
        "numpy": numpy.__version__,
        "pandas": pandas.__version__,
        "solver": result.solver_info,
    }


def write_results(result: SimulationResult, out: Path, figures: bool = True) -> list[Path]:
    """Write every output file of a run into ``out``; returns the paths written."""
    from .scenario import dump_scenario

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, frame in (("log.csv", result.log), ("fdi.csv", result.fdi_log)):
        atomic_write_text(out / name, frame.to_csv(index=False, float_format="%.9g"))
        written.append(out / name)
    dump_scenario(result.scenario, out / "config.yaml")
    written.append(out / "config.yaml")
    atomic_write_json(out / "manifest.json", manifest(result))
    written.append(out / "manifest.json")
    if figures and len(result.log):
        from .figures import run_figures

        written += run_figures(result.log, result.fdi_log, result.summary, out)
    atomic_write_json(out / "summary.json", result.summary)  # last: marks a whole run
    written.append(out / "summary.json")
    return written


# ------------------------------------------------------------------ entry points
def run(
    scenario: str | os.PathLike | Scenario,
    out: str | os.PathLike | None = None,
    *,
    solver: str | None = None,
    duration: float | None = None,
    figures: bool = True,
    progress: bool = False,
) -> SimulationResult:
    """Run a scenario from Python and, if ``out`` is given, write its results.

    Parameters
    ----------
    scenario : path or Scenario
        A scenario YAML file or an already loaded :class:`Scenario`.
    out : path, optional
        Output folder; nothing is written when omitted.
    solver : {"persistent", "rebuild"}, optional
        NMPC solve path; default the scenario's.
    duration : float, optional
        Shorter run [s], e.g. for a quick look.
    figures : bool
        Write the PNG figures too.
    progress : bool
        Show a progress bar on the terminal.

    Returns
    -------
    SimulationResult
        ``result.log`` (pandas DataFrame, one row per control step),
        ``result.summary`` (dict, as ``summary.json``), ``result.outcome``.
    """
    from .scenario import MAX_DURATION, load_scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if duration is not None and not 0 < duration <= MAX_DURATION:
        raise UserError(f"--duration must be in (0, {MAX_DURATION:g}] s, got {duration}")
    bar = None
    callback = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=1000, desc=sc.name, unit="‰", leave=False,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

        def callback(frac: float) -> None:
            bar.update(int(1000 * frac) - bar.n)  # tqdm throttles the redraws itself

    try:
        result = simulate(sc, solver=solver, duration=duration, progress=callback)
    finally:
        if bar is not None:
            bar.close()
    if out is not None:
        write_results(result, Path(out), figures=figures)
    return result


def run_cli(args) -> int:
    """``python -m quadftc_pyomo run SCENARIO [--out DIR] [--solver ...]``."""
    from .scenario import load_scenario

    sc = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("results") / sc.name
    show = not args.quiet and sys.stderr.isatty()
    result = run(sc, out, solver=args.solver, duration=args.duration,
                 figures=not args.no_figures, progress=show)
    s = result.summary
    print(f"{sc.name}: {s['outcome']} at t = {s['t_end_s']:.2f} s; results in {out}/")
    for d in s["detections"]:
        print(f"  detection t = {d['t']:.3f} s: rotor {d['rotor']}, "
              f"alpha = {d['alpha_estimated']:.4f} ({d['case']})")
    tr = s["tracking"]
    if tr["rms_m"] is not None:
        print(f"  tracking: RMS {100 * tr['rms_m']:.2f} cm, max {100 * tr['max_m']:.2f} cm")
    for mode in ("healthy", "fault"):
        b = s["nmpc"][mode]
        if b["n"]:
            print(f"  NMPC {mode}: n = {b['n']}, median {b['median_ms']:.2f} ms, "
                  f"p95 {b['p95_ms']:.2f} ms, max {b['max_ms']:.2f} ms, "
                  f"failures {b['solver_failures']}")
    failures = sum(s["nmpc"][m]["solver_failures"] or 0 for m in ("healthy", "fault"))
    if failures:
        print(f"warning: {failures} NMPC solve(s) failed (IPOPT did not converge or returned "
              "an infeasible point); the safe command of docs/nmpc.md (D6) was sent instead. "
              "Column nmpc_fallback of log.csv marks those steps.", file=sys.stderr)
    if result.outcome is not Outcome.COMPLETED:
        print(f"error: {result.outcome.message}; the partial results were written to {out}/",
              file=sys.stderr)
        return 1 if result.outcome is Outcome.DIVERGED else 130
    return 0
