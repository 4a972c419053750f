"""``make sweeps``: the campaigns of :mod:`.choices`, the ROC study of :mod:`.roc`.

Writes ``results/sweeps/`` (campaign folders, ``holds.json``, ``holds.md``,
``detection_delay.png``) and ``results/fdi_roc.{csv,md,png}``; re-running
resumes the campaigns (finished cases are kept). ``make reproduce`` only reads
these files.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ...atomic import REPO_ROOT
from ...errors import UserError
from ...stops import StopRequested, exits_on_stop

ROOT = REPO_ROOT
PARTS = ("family", "choices", "cost", "roc")


def run_campaigns(out: Path, workers: int, parts: tuple[str, ...]) -> None:
    """Run the family and choices campaigns (resumable) into ``out``/<name>."""
    from ..campaign.engine import print_summary, run_campaign
    from .choices import base_scenario, choices_campaign, cost_campaign, family_campaign

    base = base_scenario()
    for part, build in (("family", family_campaign), ("choices", choices_campaign),
                        ("cost", cost_campaign)):
        if part not in parts:
            continue
        camp = build(base)
        t0 = time.perf_counter()
        res = run_campaign(camp, out / camp.name, workers=workers)
        print_summary(res, out / camp.name)
        if res.stop_signal is not None:  # the rows are kept; the whole study stops
            raise StopRequested(res.stop_signal)
        print(f"{camp.name}: {time.perf_counter() - t0:.0f} s wall")


@exits_on_stop
def main(argv: list[str] | None = None) -> int:
    """Run the selected parts (default all), then write the tables and figures."""
    from .holds import write_holds
    from .roc import write_roc, write_roc_tables

    ap = argparse.ArgumentParser(prog="python -m quadftc_pyomo.studies.sweeps")
    ap.add_argument("--out", default=str(ROOT / "results"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", choices=PARTS, action="append",
                    help="run only this part (repeatable); the tables are always rewritten")
    ap.add_argument("--tables", action="store_true",
                    help="run nothing: rewrite the tables and figures from the stored results")
    args = ap.parse_args(argv)
    parts = () if args.tables else tuple(args.only or PARTS)
    out = Path(args.out)
    try:
        run_campaigns(out / "sweeps", args.workers, parts)
        if "roc" in parts:
            t0 = time.perf_counter()
            write_roc(out, workers=args.workers)
            print(f"fdi_roc: {time.perf_counter() - t0:.0f} s wall")
        else:
            write_roc_tables(out)
        write_holds(out / "sweeps")
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
