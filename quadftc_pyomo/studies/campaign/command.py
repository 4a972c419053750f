"""``python -m quadftc_pyomo campaign FILE [--workers N] [--scheduler ADDRESS] [--out DIR]``.

Exit codes: 0 every case has a row and none crashed; 5 some case crashed (its
row holds the error); 2 a bad campaign file or option (one line, before any
case runs); 130 / 143 interrupted by SIGINT / SIGTERM (the finished rows are
kept: the same command finishes the campaign). ``--rerun HASH --out DIR``
runs one case into a full run folder and exits with that run's code.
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
from ...loop.outcome import EXIT_CODES, Outcome
from ...stops import EXIT_CODES as STOP_CODES

if TYPE_CHECKING:
    from .spec import Campaign

DEFAULT_ROOT = Path("results") / "campaigns"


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


def _workers(n: int | None) -> int | None:
    if n is not None and not 1 <= n <= 1024:
        raise UserError(f"--workers must be in [1, 1024], got {n}")
    return n


def rerun(campaign: Campaign, prefix: str, out: str | None) -> int:
    """Run the case whose hash starts with ``prefix`` into the run folder ``out``."""
    from ...runner import report, run
    from ...spec.scenario import scenario_from_dict
    from .cases import expand

    if not out:
        raise UserError("--rerun needs --out: the run folder to write")
    cases = expand(campaign)
    hits = [c for c in cases if c.hash.startswith(prefix.lower())] if prefix else []
    if len(hits) != 1:
        why = "no case" if not hits else f"{len(hits)} cases"
        raise UserError(f"{campaign.source}: --rerun {prefix}: {why} of this campaign has that "
                        "hash (the cases change when the campaign or its base changes)")
    case = hits[0]
    sc = scenario_from_dict(case.scenario, source=f"{campaign.source}: {case.describe()}")
    result = run(sc, out, progress=sys.stderr.isatty())
    report(result)
    if result.outcome is Outcome.INTERRUPTED:
        return STOP_CODES.get(result.stop_signal, 130)
    return EXIT_CODES[result.outcome]


def compare_workers(campaign: Campaign, cases: list, k: int, workers: int, out: Path) -> dict:
    """Wall time of ``k`` cases spread over the campaign with 1 and with ``workers`` workers.

    Each pass runs into a fresh temporary store (worker start-up included), so
    the campaign's own store is untouched; written to ``out/speedup.json``.
    """
    from ...atomic import atomic_write_json
    from .engine import run_campaign

    subset = cases[::max(1, len(cases) // max(1, k))][:k]
    timing: dict = {"cases": len(subset), "workers": workers, "cores": os.cpu_count(),
                    "load_before": os.getloadavg()}
    for n in sorted({1, workers}):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_campaign(campaign, tmp, workers=n, cases=subset)
            timing[f"wall_s_{n}"] = time.perf_counter() - t0
    timing["per_case_s_1"] = timing["wall_s_1"] / max(1, len(subset))
    timing["speedup"] = timing["wall_s_1"] / timing[f"wall_s_{workers}"]
    atomic_write_json(out / "speedup.json", timing)
    return timing


def campaign_cli(args: argparse.Namespace) -> int:
    """Entry point of the ``campaign`` sub-command; returns the exit code."""
    from .cases import expand
    from .engine import print_summary, run_campaign
    from .spec import load_campaign

    campaign = load_campaign(args.file)
    workers = _workers(args.workers)
    if args.rerun is not None:
        return rerun(campaign, args.rerun, args.out)
    if args.out is not None and not str(args.out).strip():
        raise UserError("--out must name a folder; got an empty string")
    out = Path(args.out) if args.out else DEFAULT_ROOT / campaign.name
    cases = expand(campaign)  # every case validated before anything runs
    if args.compare_workers and not args.report_only:
        n = workers or os.cpu_count() or 1
        t = compare_workers(campaign, cases, args.compare_workers, n, _mkdir(out))
        print(f"{t['cases']} cases: {t['wall_s_1']:.1f} s with 1 worker, "
              f"{t[f'wall_s_{n}']:.1f} s with {n}: speed-up {t['speedup']:.2f}")
    run = run_campaign(campaign, out, workers=workers, scheduler=args.scheduler,
                       progress=not args.quiet and sys.stderr.isatty(), cases=cases,
                       execute=not args.report_only)  # fmt: skip
    print_summary(run, out)
    if run.stop_signal is not None:
        return STOP_CODES.get(run.stop_signal, 130)
    if not args.no_report and len(run.rows):
        _report(campaign, cases, run, out)
    return EXIT_CODES[Outcome.ERROR] if run.n_crashed else 0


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
