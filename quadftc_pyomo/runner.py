"""Run a scenario and write its results: ``python -m quadftc_pyomo run``.

Output folder (default ``results/<scenario name>/``, rules in docs/outputs.md):

* ``log.csv`` one row per attitude step, ``fdi.csv`` one row per FDI sample;
* ``summary.json`` (outcome, detections, tracking, NMPC timing), strict JSON;
* ``config.yaml`` the resolved scenario, ``manifest.json`` versions and git revision;
* ``error.txt`` the traceback, for a run that an error stopped;
* the run's figures (PNG), written after the data files.

The folder is checked and locked before the simulation, written as a
staging folder and moved into place whole (:mod:`quadftc_pyomo.outputs.run_folder`);
SIGINT and SIGTERM end the run at the next step and the partial results are
written, marked ``interrupted`` (:mod:`quadftc_pyomo.stops`).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

from .atomic import atomic_write_json, atomic_write_text, finite_json
from .errors import UserError
from .loop.outcome import Outcome, exit_code
from .loop.simulation import SimulationResult, simulate
from .outputs.run_folder import RunFolder, estimate_bytes, is_disk_full
from .spec.config import Scenario
from .stops import StopGuard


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


class WriteError(UserError):
    """The results could not be written (disk full, folder removed): exit code 5."""

    exit_code = 5


def strict_summary(result: SimulationResult) -> dict:
    """``result.summary`` as strict JSON: non-finite figures become null, with the reason."""
    clean, undefined = finite_json(result.summary)
    if undefined:
        clean["undefined"] = undefined
    if result.detail:
        clean["outcome_detail"] = result.detail
    return clean


def write_data(result: SimulationResult, out: Path) -> list[Path]:
    """The data files of a run (no figures) into the existing folder ``out``."""
    from .spec.scenario import dump_scenario

    files = []
    for name, frame in (("log.csv", result.log), ("fdi.csv", result.fdi_log)):
        files.append(atomic_write_text(out / name, frame.to_csv(index=False, float_format="%.9g")))
    dump_scenario(result.scenario, out / "config.yaml")
    files.append(out / "config.yaml")
    files.append(atomic_write_json(out / "manifest.json", finite_json(manifest(result))[0]))
    if result.error_traceback:
        files.append(atomic_write_text(out / "error.txt", result.error_traceback))
    files.append(atomic_write_json(out / "summary.json", strict_summary(result)))
    return files


def write_figures(result: SimulationResult, out: Path) -> tuple[list[Path], list[str]]:
    """The run's figures; a figure that fails is a warning, never a lost run."""
    if not len(result.log):
        return [], []
    try:
        from .outputs.figures import run_figures

        return run_figures(result.log, result.fdi_log, result.summary, out), []
    except Exception as exc:  # optional output: report and keep the data files
        return [], [f"figures not written: {type(exc).__name__}: {exc}"]


def write_results(result: SimulationResult, out: Path, figures: bool = True) -> list[Path]:
    """Write every output file of a run into the folder ``out`` (created if missing).

    For a folder that is checked, locked and replaced whole, use :func:`run` with ``out``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = write_data(result, out)
    if figures:
        more, warnings = write_figures(result, out)
        files += more
        result.warnings.extend(warnings)
    return files


def _stage(result: SimulationResult, folder: RunFolder, figures: bool) -> Path:
    """Write into the staging folder and move it into place; returns the final folder."""
    try:
        write_results(result, folder.staging, figures)
        return folder.commit(result.outcome.value)
    except OSError as exc:
        full = " (disk full)" if is_disk_full(exc) else ""
        raise WriteError(f"could not write the results{full}: {exc.strerror or exc}; what was "
                         f"written is in {folder.staging}") from None  # fmt: skip


# ------------------------------------------------------------------ entry points
def run(
    scenario: str | os.PathLike | Scenario,
    out: str | os.PathLike | None = None,
    *,
    solver: str | None = None,
    duration: float | None = None,
    figures: bool = True,
    progress: bool = False,
    force: bool = False,
) -> SimulationResult:
    """Run a scenario from Python and, if ``out`` is given, write its results.

    Parameters
    ----------
    scenario : path or Scenario
        A scenario YAML file or an already loaded :class:`Scenario`.
    out : path, optional
        Output folder; nothing is written when omitted. Checked and locked
        before the simulation (:class:`~quadftc_pyomo.outputs.run_folder.RunFolder`).
    solver : {"persistent", "rebuild", "sqp", "rti"}, optional
        NMPC solve path; default the scenario's.
    duration : float, optional
        Shorter run [s], e.g. for a quick look.
    figures : bool
        Write the PNG figures too.
    progress : bool
        Show a progress bar on the terminal.
    force : bool
        Let a run that did not complete replace a completed run in ``out``.

    Returns
    -------
    SimulationResult
        ``result.log`` (pandas DataFrame, one row per control step),
        ``result.summary`` (dict, as ``summary.json``), ``result.outcome``,
        ``result.folder`` (where the results went, or None).

    Raises
    ------
    UserError
        Bad scenario, duration or output folder (before simulating), or results
        that could not be written (:class:`WriteError`).
    """
    from .spec.scenario import load_scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    _check_duration(sc, duration)
    folder = None
    if out is not None:
        length = sc.duration if duration is None else duration
        need = estimate_bytes(length, sc.rates.attitude_hz, sc.rates.fdi_hz)
        folder = RunFolder(out, need, force=force)
    try:
        with StopGuard():  # handlers stay installed while writing: signals are only noted
            result = _simulate(sc, solver, duration, progress)
            if folder is not None:
                result.folder = _stage(result, folder, figures)
    except BaseException:
        if folder is not None and folder.staging.exists() and not any(folder.staging.iterdir()):
            folder.discard()  # nothing was written: leave no empty staging folder behind
        raise
    finally:
        if folder is not None:
            folder.release()
    return result


def _check_duration(sc: Scenario, duration: float | None) -> None:
    """UserError for a ``--duration`` override out of range, beyond a run's cost bounds, or
    longer than a reference the vehicle can fly: the scenario's checks on the run flown."""
    from dataclasses import replace

    from .spec.scenario import MAX_DURATION, check_scenario

    if duration is None:
        return
    if isinstance(duration, bool) or not isinstance(duration, int | float) \
            or not 0 < duration <= MAX_DURATION:
        raise UserError(f"--duration must be a number in (0, {MAX_DURATION:g}] s, got "
                        f"{duration!r}")
    flown = replace(sc, duration=float(duration),
                    faults=tuple(f for f in sc.faults if f.t < duration))  # as simulate()
    problem = check_scenario(flown)
    if problem is not None:
        what = "" if problem[0] == "duration" else f"{problem[0]}: "
        raise UserError(f"--duration {duration:g}: {what}{problem[1]}")


def _simulate(sc: Scenario, solver, duration, progress: bool) -> SimulationResult:
    bar = None
    callback = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=1000, desc=sc.name, unit="‰", leave=False,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

        def callback(frac: float) -> None:
            bar.update(int(1000 * frac) - bar.n)  # tqdm throttles the redraws itself

    try:
        return simulate(sc, solver=solver, duration=duration, progress=callback)
    finally:
        if bar is not None:
            bar.close()


def report(result: SimulationResult) -> None:
    """The run's one-screen report on stdout, warnings on stderr."""
    s = result.summary
    print(f"{s['scenario']}: {s['outcome']} at t = {s['t_end_s']:.2f} s; "
          f"results in {result.folder}/")
    for d in s["detections"]:
        print(f"  detection t = {d['t']:.3f} s: rotor {d['rotor']}, "
              f"alpha = {d['alpha_estimated']:.4f} ({d['case']})")
    tr = s["tracking"]
    if tr["rms_m"] is not None:
        print(f"  tracking: RMS {100 * tr['rms_m']:.2f} cm, max {100 * tr['max_m']:.2f} cm")
    nmpc = s["nmpc"] or {}  # null: a controller without NMPC columns (docs/controllers.md)
    for mode in nmpc:
        b = nmpc[mode]
        if b["n"]:
            print(f"  NMPC {mode}: n = {b['n']}, median {b['median_ms']:.2f} ms, "
                  f"p95 {b['p95_ms']:.2f} ms, p99 {b['p99_ms']:.2f} ms, "
                  f"max {b['max_ms']:.2f} ms, failures {b['solver_failures']}")
    failures = sum(b["solver_failures"] or 0 for b in nmpc.values())
    if failures:
        print(f"warning: {failures} NMPC solve(s) failed (IPOPT did not converge or returned "
              "an infeasible point); the safe command of docs/nmpc.md (D6) was sent instead. "
              "Column nmpc_fallback of log.csv marks those steps.", file=sys.stderr)
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)


def run_reported(sc: Scenario, out, **kwargs) -> int:
    """:func:`run` into ``out``, its report, and the exit code of its outcome.

    A stop signal that arrives after the run's last step (while its results are
    written or reported) does not change what the run is: ``summary.json`` says
    ``completed`` (or its outcome), the command exits with that outcome's code
    and says on stderr that the signal came too late to stop anything. A run
    stopped before its end is ``interrupted`` and exits 130 / 143. Never both.
    """
    import signal

    with StopGuard() as guard:  # outermost: the run's own guard nests in it
        result = run(sc, out, **kwargs)
        report(result)
        late = guard.consume()
    if result.outcome is not Outcome.COMPLETED:
        why = f" ({result.detail})" if result.detail else ""
        kind = "interrupted" if result.outcome is Outcome.INTERRUPTED else "error"
        print(f"{kind}: {result.outcome.message}{why}; its results were written to "
              f"{result.folder}/", file=sys.stderr)  # fmt: skip
    if late is not None and result.outcome is not Outcome.INTERRUPTED:
        print(f"note: {signal.Signals(late).name} arrived after the run's last step; the run "
              f"is {result.outcome.value} and its results are written", file=sys.stderr)
    return exit_code(result.outcome, result.stop_signal)


def run_cli(args) -> int:
    """``python -m quadftc_pyomo run SCENARIO [--out DIR] [--solver ...] [--force]``."""
    from .spec.scenario import load_scenario

    sc = load_scenario(args.scenario)
    out = Path("results") / sc.name if args.out is None else args.out
    show = not args.quiet and sys.stderr.isatty()
    return run_reported(sc, out, solver=args.solver, duration=args.duration,
                        figures=not args.no_figures, progress=show,
                        force=bool(getattr(args, "force", False)))  # fmt: skip
