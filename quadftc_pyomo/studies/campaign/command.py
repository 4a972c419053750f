"""``python -m quadftc_pyomo campaign FILE [--workers N] [--scheduler ADDRESS] [--out DIR]``.

Exit codes (:data:`EXIT_CODES`): 0 every case has a row and none crashed; 2 a
bad campaign file or option, or an estimated run time over the bound without
``--yes`` (one line, before any case runs); 5 some case crashed (its row holds
the error: an exception, a worker killed or stopped by a signal, a timeout);
6 the store could not be written (the campaign stopped at once, the rows
written are kept); 7 some case has no row (``--report-only`` on an
unfinished store); 130 / 143 interrupted by SIGINT / SIGTERM (the finished
rows are kept: the same command finishes the campaign). ``--rerun HASH --out
DIR`` runs one case into a full run folder and exits with that run's code.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ...errors import UserError
from ...stops import EXIT_CODES as STOP_CODES
from ...stops import StopRequested

if TYPE_CHECKING:
    from .spec import Campaign

DEFAULT_ROOT = Path("results") / "campaigns"

EXIT_CODES = {"complete": 0, "bad input": 2, "crashed": 5, "store not written": 6,
              "incomplete": 7}
"""Exit code of the campaign command per ending (130 / 143: interrupted, stops.EXIT_CODES)."""

MAX_ESTIMATE_S = 24 * 3600.0
"""[s] estimated wall time above which a campaign runs only with ``--yes``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the ``campaign`` sub-command."""
    p.add_argument("file", help="campaign YAML file (docs/campaign.md)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the machine's cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--out", default=None,
                   help="campaign folder (default results/campaigns/<name>/); with --rerun, "
                        "the run folder")
    p.add_argument("--rerun", default=None, metavar="HASH",
                   help="run the one case with this hash (or a unique prefix) into --out")
    p.add_argument("--compare-workers", type=int, default=0, metavar="K",
                   help="first time K spread cases with 1 worker and with --workers workers "
                        "(written to speedup.json)")
    p.add_argument("--no-report", action="store_true", help="skip report.md and the figures")
    p.add_argument("--report-only", action="store_true",
                   help="run no case: rebuild report.md and the figures from the store")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--yes", action="store_true",
                   help=f"run even if the estimated wall time exceeds "
                        f"{MAX_ESTIMATE_S / 3600:g} h")


def _workers(n: int | None) -> int | None:
    if n is not None and not 1 <= n <= 1024:
        raise UserError(f"--workers must be in [1, 1024], got {n}")
    return n


def _compare(k: int, n_cases: int) -> int:
    if not 0 <= k <= n_cases:
        raise UserError(f"--compare-workers must be in [0, {n_cases}] (the cases of this "
                        f"campaign), got {k}")
    return k


def check_estimate(campaign: Campaign, cases: list, out: Path, workers: int,
                   scheduler: str | None, compare: int, yes: bool) -> float:
    """Print the estimated wall time before the start; UserError over the bound without --yes.

    With ``--scheduler`` the cluster's size is not known here: the estimate is the
    total worker time.
    """
    from .engine import duration_text, estimate_seconds, pending

    todo = pending(out, cases)
    n = 1 if scheduler else workers
    est = estimate_seconds(todo, n)
    if compare:
        subset = compare_subset(cases, compare)
        est += estimate_seconds(subset, 1) + estimate_seconds(subset, workers)
    where = "of worker time on the cluster" if scheduler else f"on {workers} worker(s)"
    print(f"campaign {campaign.name}: {len(todo)} of {len(cases)} cases to run"
          f"{f' (and {compare} timed twice first)' if compare else ''}; estimated "
          f"{duration_text(est)} {where}", flush=True)
    if est > MAX_ESTIMATE_S and not yes:
        raise UserError(f"{campaign.source}: the campaign would take about {duration_text(est)}"
                        f" {where}, more than {MAX_ESTIMATE_S / 3600:g} h; pass --yes to run "
                        "it anyway, or use fewer cases")
    return est


def compare_subset(cases: list, k: int) -> list:
    """``k`` cases spread over the campaign (for ``--compare-workers``)."""
    return cases[::max(1, len(cases) // max(1, k))][:k]


def rerun(campaign: Campaign, prefix: str, out: str | None) -> int:
    """Run the case whose hash starts with ``prefix`` into the run folder ``out``."""
    from ...runner import run_reported
    from ...spec.scenario import scenario_from_dict
    from .cases import expand

    if not out:
        raise UserError("--rerun needs --out: the run folder to write")
    cases = expand(campaign)
    hits = [c for c in cases if c.hash.startswith(prefix.lower())] if prefix else []
    if len(hits) != 1:
        why = "no case of this campaign has" if not hits else \
            f"{len(hits)} cases of this campaign have"
        raise UserError(f"{campaign.source}: --rerun {prefix}: {why} that hash (the cases "
                        "change when the campaign or its base changes)")
    case = hits[0]
    sc = scenario_from_dict(case.scenario, source=f"{campaign.source}: {case.describe()}")
    return run_reported(sc, out, progress=sys.stderr.isatty())


def compare_workers(campaign: Campaign, cases: list, k: int, workers: int, out: Path) -> dict:
    """Wall time of ``k`` cases spread over the campaign with 1 and with ``workers`` workers.

    Each pass runs into a fresh temporary store (worker start-up included), so
    the campaign's own store is untouched; written to ``out/speedup.json``.
    """
    from ...atomic import atomic_write_json
    from .engine import run_campaign

    subset = compare_subset(cases, k)
    timing: dict = {"cases": len(subset), "workers": workers, "cores": os.cpu_count(),
                    "load_before": os.getloadavg()}
    for n in sorted({1, workers}):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run = run_campaign(campaign, tmp, workers=n, cases=subset)
            timing[f"wall_s_{n}"] = time.perf_counter() - t0
            if run.stop_signal is not None:  # nothing of the campaign itself ran yet
                raise StopRequested(run.stop_signal)
    timing["per_case_s_1"] = timing["wall_s_1"] / max(1, len(subset))
    timing["speedup"] = timing["wall_s_1"] / timing[f"wall_s_{workers}"]
    atomic_write_json(out / "speedup.json", timing)
    return timing


def campaign_cli(args: argparse.Namespace) -> int:
    """Entry point of the ``campaign`` sub-command; returns the exit code."""
    from .cases import expand
    from .engine import print_summary, run_campaign
    from .spec import load_campaign
    from .store import check_out

    campaign = load_campaign(args.file)
    workers = _workers(args.workers)
    if args.scheduler is not None:
        from .dask_exec import scheduler_address

        scheduler_address(args.scheduler)  # a bad address: one line, before anything else
    if args.rerun is not None:
        return rerun(campaign, args.rerun, args.out)
    if args.out is not None and not str(args.out).strip():
        raise UserError("--out must name a folder; got an empty string")
    out = check_out(args.out if args.out else DEFAULT_ROOT / campaign.name)
    cases = expand(campaign)  # every case validated before anything runs
    compare = 0 if args.report_only else _compare(args.compare_workers, len(cases))
    n = workers or os.cpu_count() or 1
    if not args.report_only:
        check_estimate(campaign, cases, out, n, args.scheduler, compare, args.yes)
    if compare:
        t = compare_workers(campaign, cases, compare, n, _mkdir(out))
        print(f"{t['cases']} cases: {t['wall_s_1']:.1f} s with 1 worker, "
              f"{t[f'wall_s_{n}']:.1f} s with {n}: speed-up {t['speedup']:.2f}")
    run = run_campaign(campaign, out, workers=workers, scheduler=args.scheduler,
                       progress=not args.quiet and sys.stderr.isatty(), cases=cases,
                       execute=not args.report_only)  # fmt: skip
    print_summary(run, out, report_only=args.report_only)
    if run.stop_signal is not None:
        return STOP_CODES.get(run.stop_signal, 130)
    if not args.no_report and len(run.rows):
        _report(campaign, cases, run, out)
    if run.missing:
        return EXIT_CODES["incomplete"]
    return EXIT_CODES["crashed"] if run.n_crashed else EXIT_CODES["complete"]


def _report(campaign: Campaign, cases: list, run, out: Path) -> None:
    """report.md and the figures; a failure is a warning (the rows are the results)."""
    from .report import write_report

    try:
        print(f"report: {write_report(campaign, run, out, cases)}")
    except Exception as exc:  # optional output, as a run's figures (docs/outputs.md)
        print(f"warning: report not written: {type(exc).__name__}: {exc}", file=sys.stderr)


def _mkdir(out: Path) -> Path:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create it: {exc.strerror or exc}") from None
    return out
