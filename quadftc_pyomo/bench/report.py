"""Statistics, tables and figures of the benchmark (results/timings.*).

Every number of ``timings.md`` comes from ``timings.csv``; both are written
atomically (temporary file + ``os.replace``).
"""

from __future__ import annotations

import os
import platform

import numpy as np
import pandas as pd

from ..atomic import atomic_savefig
from .runner import FLOOR, Record

PAPER_MS = {"healthy": 49.5, "fault": 60.0}
"""Mean NMPC time per step reported by the paper [ms] (healthy N_p = 5, fault N_f = 8)."""

PERIOD_MS = 10.0
"""Sampling period of the attitude NMPC [ms] (100 Hz, paper Sec. 4)."""

U_TOL = 1e-5
"""Accepted first-stage torque disagreement with the floor [scaled units] (IPOPT tol 1e-8)."""

COLUMNS = [
    "section", "path", "nmpc", "horizon", "n", "n_failed", "mean_ms", "median_ms", "p95_ms",
    "p99_ms", "max_ms", "mean_iter", "ratio_to_paper", "speedup_vs_paper",
    "ratio_to_floor_median", "share_over_period", "max_du_vs_floor", "n_du_over_tol",
    "update_ms_mean", "solve_ms_mean", "load_ms_mean", "note",
]  # fmt: skip
"""Columns of ``timings.csv``."""

PATH_ORDER = ("rebuild", "persistent", "do-mpc", "direct_casadi")


def stats_row(section: str, rec: Record, floor: Record | None, note: str = "") -> dict:
    """One row of :data:`COLUMNS` for the record ``rec``."""
    t = rec.array("total_ms")
    ok = np.array([o.ok for o in rec.outcomes], dtype=bool)
    n = len(t)
    row = dict.fromkeys(COLUMNS, np.nan)
    row.update(section=section, path=rec.path, nmpc=rec.kind, horizon=rec.horizon, n=n,
               n_failed=int((~ok).sum()), note=note)  # fmt: skip
    if n == 0:
        return row
    paper = PAPER_MS[rec.kind]
    du = np.array(rec.du, dtype=float)
    row.update(
        mean_ms=t.mean(), median_ms=np.median(t), p95_ms=np.percentile(t, 95),
        p99_ms=np.percentile(t, 99), max_ms=t.max(), mean_iter=rec.array("iterations").mean(),
        ratio_to_paper=t.mean() / paper, speedup_vs_paper=paper / t.mean(),
        share_over_period=float((t > PERIOD_MS).mean()),
        max_du_vs_floor=float(np.nanmax(du)) if np.isfinite(du).any() else np.nan,
        n_du_over_tol=int((du > U_TOL).sum()),
        update_ms_mean=np.nanmean(rec.array("update_ms")),
        solve_ms_mean=np.nanmean(rec.array("solve_ms")),
        load_ms_mean=np.nanmean(rec.array("load_ms")),
    )  # fmt: skip
    if floor is not None and len(floor.outcomes):
        row["ratio_to_floor_median"] = np.median(t) / np.median(floor.array("total_ms"))
    return row


def skipped_row(section: str, path: str, kind: str, horizon: int, note: str) -> dict:
    """A row for a path that did not run, with the reason in ``note``."""
    row = dict.fromkeys(COLUMNS, np.nan)
    row.update(section=section, path=path, nmpc=kind, horizon=horizon, n=0, n_failed=0,
               note=note)  # fmt: skip
    return row


def table(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=COLUMNS)


def steps_frame(records: list[Record]) -> pd.DataFrame:
    """Per-step raw data of the scenario-horizon runs (``timings_steps.csv``)."""
    out = []
    for r in records:
        rounds = r.rounds or [0] * len(r.outcomes)
        for pr, o, du, rnd in zip(r.steps, r.outcomes, r.du, rounds, strict=True):
            out.append({"path": r.path, "nmpc": r.kind, "horizon": r.horizon, "round": rnd,
                        "step": pr.step,
                        "t": pr.t, "ok": o.ok, "iterations": o.iterations,
                        "total_ms": o.total_ms, "update_ms": o.update_ms,
                        "solve_ms": o.solve_ms, "load_ms": o.load_ms,
                        "du_vs_floor": du})  # fmt: skip
    return pd.DataFrame(out)


# ------------------------------------------------------------------ environment
def machine_info() -> dict:
    """CPU model, cores, load and the versions of the solver stack."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from importlib.metadata import version

    import casadi
    import pyomo

    from ..nmpc.solvers import casadi_ipopt_info
    from .dompc_nlp import dompc_version

    load = os.getloadavg() if hasattr(os, "getloadavg") else (np.nan,) * 3
    return {
        "cpu": cpu, "cores": os.cpu_count(), "load_avg_1min": round(load[0], 2),
        "python": platform.python_version(), "pyomo": pyomo.version.version,
        "casadi": casadi.__version__, "ipopt": casadi_ipopt_info()["ipopt_version"],
        "do_mpc": dompc_version() or "not installed", "numpy": version("numpy"),
    }  # fmt: skip


# ------------------------------------------------------------------ markdown
def _fmt(v, spec: str) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return format(v, spec)


def markdown(df: pd.DataFrame, info: dict, extra: dict) -> str:
    """``timings.md`` from the table ``df`` (all figures read from it)."""
    lines = ["# NMPC solve times per step", ""]
    lines.append(
        f"Produced by `{extra['command']}` from the closed-loop run of "
        f"`{extra['scenario']}` ({extra['n_healthy']} healthy and {extra['n_fault']} fault "
        f"steps{', quick subset' if extra['quick'] else ''}). Method: docs/benchmark.md. "
        "Times are wall times of one solve call as seen by the benchmark (model building "
        "and solver creation excluded); in one process, after an untimed warm-up, each fast "
        f"path replays the whole sequence {extra['rounds']} time(s), the paths taking turns "
        "in a rotating order so that the machine's slow spells fall on all of them; `n` "
        "counts the solves of all rounds. `rebuild` replays once."
    )
    lines += ["", "Machine: " + ", ".join(f"{k} {v}" for k, v in info.items()), ""]
    heads = ["path", "NMPC", "N", "n", "fail", "mean", "median", "p95", "p99", "max",
             "iter", "x paper", "/ floor", "> 10 ms", "max du"]  # fmt: skip
    for section, title in (("scenario", "Scenario horizons (paper: N_p = 5, N_f = 8)"),
                           ("horizon", "Horizon scaling")):  # fmt: skip
        sub = df[df.section == section]
        if sub.empty:
            continue
        lines += [f"## {title}", "", "Times in ms; `x paper` = paper mean (49.5 ms healthy, "
                  "60 ms fault) / our mean; `/ floor` = median / direct-CasADi median; "
                  "`> 10 ms` = share of steps over the sampling period; `max du` = largest "
                  f"|u(0) - u_floor(0)| (scaled torques, tolerance {U_TOL:g}).", ""]  # fmt: skip
        lines += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
        for _, r in sub.iterrows():
            if r.n == 0:
                lines.append(f"| {r.path} | {r.nmpc} | {r.horizon} | 0 | " + " | ".join(
                    ["-"] * (len(heads) - 4)) + " |")  # fmt: skip
                continue
            cells = [r.path, r.nmpc, str(r.horizon), str(r.n), str(r.n_failed),
                     _fmt(r.mean_ms, ".3f"), _fmt(r.median_ms, ".3f"), _fmt(r.p95_ms, ".3f"),
                     _fmt(r.p99_ms, ".3f"), _fmt(r.max_ms, ".3f"), _fmt(r.mean_iter, ".1f"),
                     _fmt(r.speedup_vs_paper, ".0f"), _fmt(r.ratio_to_floor_median, ".2f"),
                     _fmt(100 * r.share_over_period, ".1f") + " %",
                     _fmt(r.max_du_vs_floor, ".1e")]  # fmt: skip
            lines.append("| " + " | ".join(cells) + " |")
        notes = sub[sub.note.astype(str).str.len() > 0]
        if not notes.empty:
            lines.append("")
            for _, r in notes.drop_duplicates("note").iterrows():
                lines.append(f"- {r.path}: {r.note}")
        lines.append("")
    sc = df[df.section == "scenario"]
    lines += ["## Where the time goes (scenario horizons, mean ms per step)", "",
              "| path | NMPC | update | solve | load |", "|---|---|---|---|---|"]  # fmt: skip
    for _, r in sc[sc.n > 0].iterrows():
        lines.append(f"| {r.path} | {r.nmpc} | {_fmt(r.update_ms_mean, '.3f')} | "
                     f"{_fmt(r.solve_ms_mean, '.3f')} | {_fmt(r.load_ms_mean, '.3f')} |")
    lines += ["", "update: parameters and warm start (rebuild: also the NL file); solve: the "
              "solver call (rebuild: also reading the NL file and creating the nlpsol; do-mpc: "
              "`make_step`); load: reading and checking the solution.", ""]  # fmt: skip
    if extra.get("profile"):
        lines += ["## Persistent path profile", "", extra["profile"], ""]
    if extra.get("targets"):
        lines += ["## Targets", ""] + [f"- {t}" for t in extra["targets"]] + [""]
    return "\n".join(lines)


def targets(df: pd.DataFrame) -> list[str]:
    """The issue's targets, each read from the table and marked met or not."""
    out = []
    sc = df[(df.section == "scenario") & (df.n > 0)].set_index(["path", "nmpc"])
    for kind in ("healthy", "fault"):
        if ("persistent", kind) not in sc.index:
            continue
        r = sc.loc[("persistent", kind)]
        out.append(f"persistent {kind}: median {r.median_ms:.3f} ms <= 1 ms: "
                   f"{'met' if r.median_ms <= 1 else 'NOT met'}; p99 {r.p99_ms:.3f} ms <= 5 ms: "
                   f"{'met' if r.p99_ms <= 5 else 'NOT met'}; {r.speedup_vs_paper:.0f}x faster "
                   f"than the paper (>= 50x: {'met' if r.speedup_vs_paper >= 50 else 'NOT met'})")
        out.append(f"persistent {kind}: median / floor = {r.ratio_to_floor_median:.2f} "
                   f"(<= 1.5: {'met' if r.ratio_to_floor_median <= 1.5 else 'NOT met'})")
        if ("do-mpc", kind) in sc.index:
            d = sc.loc[("do-mpc", kind)]
            faster = r.median_ms < d.median_ms
            out.append(f"persistent {kind} median {r.median_ms:.3f} ms vs do-mpc "
                       f"{d.median_ms:.3f} ms: {'faster' if faster else 'NOT faster'}")
    return out


# ------------------------------------------------------------------ figures
def plot_per_step(steps: pd.DataFrame, path: str) -> None:
    """Per-step solve time of each path, one panel per NMPC (cf. the paper's Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, kind in zip(axes, ("healthy", "fault"), strict=True):
        sub = steps[(steps.nmpc == kind) & (steps["round"] == 0)]  # one replay per path
        for name in PATH_ORDER:
            s = sub[sub.path == name]
            if not s.empty:
                ax.plot(s.t, s.total_ms, ".", ms=3, label=name)
        ax.axhline(PERIOD_MS, color="k", lw=0.8, ls="--", label="10 ms period")
        ax.axhline(PAPER_MS[kind], color="r", lw=0.8, ls=":", label="paper mean")
        ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.set_title(f"{kind} NMPC")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("solve time per step [ms]")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)


def plot_horizon(df: pd.DataFrame, path: str) -> None:
    """Median (markers) and p95 (bars) solve time against the horizon N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sub = df[(df.section == "horizon") & (df.n > 0)]
    fig, ax = plt.subplots(figsize=(6, 4))
    for (name, kind), g in sub.groupby(["path", "nmpc"]):
        g = g.sort_values("horizon")
        ax.errorbar(g.horizon, g.median_ms, yerr=[0 * g.median_ms, g.p95_ms - g.median_ms],
                    marker="o" if kind == "healthy" else "s", capsize=3,
                    ls="-" if name == FLOOR else "--", label=f"{name}, {kind}")  # fmt: skip
    ax.axhline(PERIOD_MS, color="k", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("horizon N")
    ax.set_ylabel("solve time per step [ms] (median, bar to p95)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)
