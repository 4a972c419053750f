"""``make reproduce``: run the paper's scenario and check the paper claim by claim.

Runs ``scenarios/alpha_change.yaml`` on the persistent path (and once more on
the rebuild path, the paper's way, for the timing claims), plus the other
scenario files for the "various fault events" claims, and every scenario
with a fault once more with the FL inversion at the attitude rate (D14), and the
gyro-noise study of :mod:`quadftc_pyomo.studies.noise_study`, then writes
``results/claims.csv`` and ``results/claims.md`` and regenerates
``docs/equations.md``. Every number comes from the runs' ``summary.json`` and,
for C9 and C10, from checks of their logs (:mod:`quadftc_pyomo.studies.sweeps.checks`,
written to ``results/claim_checks.json``); the "holds when" column and the
shares are read from ``results/sweeps/holds.json`` (``make sweeps``, committed).
The claims themselves are in :mod:`quadftc_pyomo.studies.claims.checks`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import UserError
from .stops import exits_on_stop
from .studies.claims.checks import paper_claims
from .studies.claims.render import claims_csv, claims_markdown

ROOT = Path(__file__).resolve().parent.parent


def with_attitude_rate_inversion(sc):
    """The same scenario with the FL inversion redone at the attitude rate (D14)."""
    from dataclasses import replace

    pos = replace(sc.controller.position, inversion="attitude")
    return replace(sc, name=f"{sc.name}_d14", controller=replace(sc.controller, position=pos))


def _solver_line(summary: dict) -> str:
    info = summary.get("solver", {})
    if not info:
        return ""
    return (f"Closed-loop runs: {info.get('path', '?')} path, IPOPT "
            f"{info.get('ipopt_version', '?')} through {info.get('route', '?')}.")


def log_checks(res) -> dict:
    """C9 and C10 checks of one run's log (:mod:`quadftc_pyomo.studies.sweeps.checks`)."""
    from .studies.sweeps.checks import clip_report, yaw_report

    return {"clip": clip_report(res.log, res.params), "yaw": yaw_report(res.log, res.params)}


def run_all(scen: Path, out: Path, rebuild: bool = True):
    """Every closed-loop run of ``make reproduce``; their summaries and log checks.

    Returns
    -------
    tuple
        ``(main, rebuild, others, improved, checks)`` as
        :func:`quadftc_pyomo.studies.claims.checks.paper_claims` takes them: alpha_change on the
        persistent path, on the rebuild path (None without ``rebuild``), the other
        scenario files and the D14 runs, by name, and :func:`log_checks` of
        alpha_change and the other scenario files, by name.
    """
    from .loop.simulation import raise_if_interrupted
    from .runner import run as run_one
    from .spec.scenario import load_scenario

    def run(*args, **kwargs):  # Ctrl-C ends the whole of make reproduce, not one run
        return raise_if_interrupted(run_one(*args, **kwargs))

    main_res = run(scen / "alpha_change.yaml", out / "alpha_change", solver="persistent")
    checks = {"alpha_change": log_checks(main_res)}
    print(f"alpha_change (persistent): {main_res.summary['outcome']}")
    rebuilt = None
    if rebuild:
        rb = run(scen / "alpha_change.yaml", out / "alpha_change_rebuild", solver="rebuild")
        rebuilt = rb.summary
        print(f"alpha_change (rebuild): {rb.summary['outcome']}")
    others: dict[str, dict] = {}
    improved: dict[str, dict] = {}
    for path in sorted(scen.glob("*.yaml")):
        sc = load_scenario(path)
        if path.stem != "alpha_change":
            res = run(sc, out / path.stem, solver="persistent")
            others[path.stem] = res.summary
            checks[path.stem] = log_checks(res)
            print(f"{path.stem}: {res.summary['outcome']}")
        if sc.faults:
            d14 = with_attitude_rate_inversion(sc)
            res = run(d14, out / d14.name, solver="persistent", figures=False)
            improved[path.stem] = res.summary
            print(f"{d14.name}: {res.summary['outcome']}")
    return main_res.summary, rebuilt, others, improved, checks


@exits_on_stop
def main(argv: list[str] | None = None) -> int:
    """``make reproduce``: every run, the noise study, claims.{csv,md}, docs/equations.md."""
    import json

    from .atomic import atomic_write_text
    from .docgen.equations import main as equations_main
    from .spec.scenario import load_scenario
    from .studies.noise_study import clean_limits, write_study
    from .studies.sweeps.holds import load_holds

    ap = argparse.ArgumentParser(prog="python -m quadftc_pyomo.reproduce")
    ap.add_argument("--out", default="results")
    ap.add_argument("--no-rebuild", action="store_true", help="skip the rebuild-path run")
    args = ap.parse_args(argv)
    out = Path(args.out)
    scen = ROOT / "scenarios"
    try:
        main_summary, rebuild, others, improved, checks = run_all(scen, out,
                                                                  not args.no_rebuild)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print("noise study ...")
    study = write_study(load_scenario(scen / "alpha_change.yaml"), out)
    atomic_write_text(out / "claim_checks.json", json.dumps(checks, indent=1, sort_keys=True)
                      + "\n")
    rows = paper_claims(main_summary, rebuild, others, improved, clean_limits(study), checks,
                        load_holds(out / "sweeps"))
    atomic_write_text(out / "claims.csv", claims_csv(rows))
    atomic_write_text(out / "claims.md", claims_markdown(rows, _solver_line(main_summary)))
    print(out / "claims.md")
    return equations_main([])


if __name__ == "__main__":
    sys.exit(main())
