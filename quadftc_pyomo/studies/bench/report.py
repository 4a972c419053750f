"""Statistics and tables of the benchmark (results/timings.csv, timings.md).

Every number of ``timings.md`` comes from ``timings.csv``; both are written
atomically (temporary file + ``os.replace``). Figures: :mod:`.plots`.
"""

from __future__ import annotations

import os
import platform

import numpy as np
import pandas as pd

from ...paper import ATTITUDE_PERIOD_S, NMPC_MEAN_MS
from .replay import Record
from .sequence import previous_key

PERIOD_MS = 1e3 * ATTITUDE_PERIOD_S
"""Sampling period of the attitude NMPC [ms] (:data:`quadftc_pyomo.paper.ATTITUDE_PERIOD_S`)."""

FAST_PERIOD_MS = 2.5
"""Period of a 400 Hz attitude loop, a common autopilot rate [ms]."""

U_TOL = 1e-5
"""Accepted first-stage torque disagreement with the floor [scaled units] (IPOPT tol 1e-8)."""

COLUMNS = [
    "section", "path", "nmpc", "horizon", "n", "n_failed", "mean_ms", "median_ms", "p95_ms",
    "p99_ms", "max_ms", "mean_iter", "ratio_to_paper", "speedup_vs_paper",
    "ratio_to_floor_median", "share_over_period", "share_over_fast_period",
    "share_cpu_over_fast_period", "max_step",
    "switch_max_ms", "max_du_vs_floor", "n_du_over_tol",
    "update_ms_mean", "solve_ms_mean", "load_ms_mean", "in_loop_over_replay_median", "note",
]  # fmt: skip
"""Columns of ``timings.csv``."""


def _row(section: str, path: str, kind: str, horizon: int, n: int, n_failed: int,
         note: str = "") -> dict:  # fmt: skip
    row = dict.fromkeys(COLUMNS, np.nan)
    row.update(section=section, path=path, nmpc=kind, horizon=horizon, n=n,
               n_failed=n_failed, note=note)  # fmt: skip
    return row


def _time_stats(t: np.ndarray, kind: str) -> dict:
    """Mean, quantiles, max [ms] of the times ``t``, against the paper and the period."""
    paper = NMPC_MEAN_MS[kind]
    return dict(
        mean_ms=t.mean(), median_ms=np.median(t), p95_ms=np.percentile(t, 95),
        p99_ms=np.percentile(t, 99), max_ms=t.max(), ratio_to_paper=t.mean() / paper,
        speedup_vs_paper=paper / t.mean(), share_over_period=float((t > PERIOD_MS).mean()),
        share_over_fast_period=float((t > FAST_PERIOD_MS).mean()),
    )  # fmt: skip


def switch_steps(rec: Record) -> np.ndarray:
    """Mask of the outcomes right after a mode switch or a stuck-rotor change.

    Such a step follows an attitude step that solved another model (the first
    fault step after the switch, the first healthy step after a recovery), so
    it starts cold; the first step of a run (step 0) is not a switch.
    """
    prev, out = None, []
    for pr in rec.steps:
        out.append(pr.step > 0 and previous_key(prev, pr) != pr.key)
        prev = pr
    return np.array(out, dtype=bool)


def stats_row(section: str, rec: Record, floor: Record | None, note: str = "") -> dict:
    """One row of :data:`COLUMNS` for the record ``rec``."""
    t = rec.array("total_ms")
    ok = np.array([o.ok for o in rec.outcomes], dtype=bool)
    row = _row(section, rec.path, rec.kind, rec.horizon, len(t), int((~ok).sum()), note)
    if len(t) == 0:
        return row
    du = np.array(rec.du, dtype=float)
    switch = switch_steps(rec)
    row.update(
        **_time_stats(t, rec.kind), mean_iter=rec.array("iterations").mean(),
        max_step=rec.steps[int(np.argmax(t))].step,
        share_cpu_over_fast_period=float((rec.array("cpu_ms") > FAST_PERIOD_MS).mean()),
        switch_max_ms=float(t[switch].max()) if switch.any() else np.nan,
        max_du_vs_floor=float(np.nanmax(du)) if np.isfinite(du).any() else np.nan,
        n_du_over_tol=int((du > U_TOL).sum()),
        update_ms_mean=np.nanmean(rec.array("update_ms")),
        solve_ms_mean=np.nanmean(rec.array("solve_ms")),
        load_ms_mean=np.nanmean(rec.array("load_ms")),
    )  # fmt: skip
    if floor is not None and len(floor.outcomes):
        row["ratio_to_floor_median"] = np.median(t) / np.median(floor.array("total_ms"))
    return row


def in_loop_row(log: pd.DataFrame, kind: str, horizon: int, replay_row: dict | None) -> dict:
    """The closed loop's own NMPC times of mode ``kind`` (log column ``nmpc_ms``).

    ``nmpc_ms`` is the controller's whole attitude step (solve, checks, speed
    calculator) inside the loop that produced the problem sequence (path
    ``persistent``). ``in_loop_over_replay_median`` divides its median by the
    median of ``replay_row`` (the persistent replay of the same problems).
    """
    steps = log[(log["mode_rotor"] > 0) == (kind == "fault")]
    t = steps["nmpc_ms"].to_numpy(float)
    failed = int(steps["nmpc_fallback"].astype(bool).sum()) if len(steps) else 0
    row = _row("in_loop", "persistent", kind, horizon, len(t), failed,
               "closed-loop run of the scenario: log.csv column nmpc_ms")  # fmt: skip
    if len(t) == 0:
        return row
    row.update(_time_stats(t, kind), mean_iter=steps["nmpc_iterations"].to_numpy(float).mean())
    if replay_row is not None and replay_row["n"] > 0:
        row["in_loop_over_replay_median"] = row["median_ms"] / replay_row["median_ms"]
    return row


def skipped_row(section: str, path: str, kind: str, horizon: int, note: str) -> dict:
    """A row for a path that did not run, with the reason in ``note``."""
    return _row(section, path, kind, horizon, 0, 0, note)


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
                        "solve_ms": o.solve_ms, "load_ms": o.load_ms, "cpu_ms": o.cpu_ms,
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

    from ...control.nmpc.solvers import casadi_ipopt_info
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


HEADS = ["path", "NMPC", "N", "n", "fail", "mean", "median", "p95", "p99", "max", "max at",
         "switch", "iter", "x paper", "/ floor", f"> {PERIOD_MS:g} ms", f"> {FAST_PERIOD_MS:g} ms",
         f"CPU > {FAST_PERIOD_MS:g} ms", "max du"]  # fmt: skip
"""Columns of the timing tables of ``timings.md``."""


def _intro(info: dict, extra: dict) -> list[str]:
    return [
        "# NMPC solve times per step", "",
        f"Produced by `{extra['command']}` from the closed-loop run of "
        f"`{extra['scenario']}` ({extra['n_healthy']} healthy and {extra['n_fault']} fault "
        f"steps{', quick subset' if extra['quick'] else ''}). Method: docs/benchmark.md. "
        "Times are wall times of one solve call as seen by the benchmark (model building "
        "and solver creation excluded); in one process, after an untimed warm-up, each fast "
        f"path replays the whole sequence {extra['rounds']} time(s), the paths taking turns "
        "in a rotating order so that the machine's slow spells fall on all of them; `n` "
        "counts the solves of all rounds. `rebuild` replays once. Cold starts follow the "
        "controller's rule (`control.nmpc.solvers.starts_cold`).",
        "", "Machine: " + ", ".join(f"{k} {v}" for k, v in info.items()), "",
    ]  # fmt: skip


def _timing_table(sub: pd.DataFrame, title: str) -> list[str]:
    """One section of timing rows (``sub``: rows of one section of the table)."""
    paper = ", ".join(f"{v:g} ms {k}" for k, v in NMPC_MEAN_MS.items())
    lines = [f"## {title}", "", f"Times in ms; `x paper` = paper mean ({paper}) / our mean; "
             f"`/ floor` = median / direct-CasADi median; `> {PERIOD_MS:g} ms` = share of steps "
             f"over the sampling period ({PERIOD_MS:g} ms); `> {FAST_PERIOD_MS:g} ms` = share over "
             "the period of a 400 Hz attitude loop; `CPU > 2.5 ms` = the same for the thread's CPU "
             "time of the solve (without the time the machine gave to other processes); "
             "`max at` = log step of the worst time; "
             "`switch` = worst time of the steps right after a mode switch (the first fault step, "
             "solved cold); `max du` = largest |u(0) - u_floor(0)| (scaled torques, tolerance "
             f"{U_TOL:g}; `rti` does not converge and is not held to it).", ""]  # fmt: skip
    lines += ["| " + " | ".join(HEADS) + " |", "|" + "---|" * len(HEADS)]
    for _, r in sub.iterrows():
        if r.n == 0:
            lines.append(f"| {r.path} | {r.nmpc} | {r.horizon} | 0 | "
                         + " | ".join(["-"] * (len(HEADS) - 4)) + " |")  # fmt: skip
            continue
        cells = [r.path, r.nmpc, str(r.horizon), str(r.n), str(r.n_failed),
                 _fmt(r.mean_ms, ".3f"), _fmt(r.median_ms, ".3f"), _fmt(r.p95_ms, ".3f"),
                 _fmt(r.p99_ms, ".3f"), _fmt(r.max_ms, ".3f"), _fmt(r.max_step, ".0f"),
                 _fmt(r.switch_max_ms, ".3f"), _fmt(r.mean_iter, ".1f"),
                 _fmt(r.speedup_vs_paper, ".0f"), _fmt(r.ratio_to_floor_median, ".2f"),
                 _fmt(100 * r.share_over_period, ".1f") + " %",
                 _fmt(100 * r.share_over_fast_period, ".2f") + " %",
                 _fmt(100 * r.share_cpu_over_fast_period, ".2f") + " %",
                 _fmt(r.max_du_vs_floor, ".1e")]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    notes = sub[sub.note.astype(str).str.len() > 0]
    if not notes.empty:
        lines.append("")
        lines += [f"- {r.path}: {r.note}" for _, r in notes.drop_duplicates("note").iterrows()]
    return lines + [""]


def _in_loop_table(df: pd.DataFrame) -> list[str]:
    """In-loop NMPC times of the closed-loop run beside the replay of the same problems."""
    loop = df[(df.section == "in_loop") & (df.n > 0)]
    if loop.empty:
        return []
    sc = df[(df.section == "scenario") & (df.path == "persistent")].set_index("nmpc")
    lines = ["## In the closed loop and in the replay (persistent, scenario horizons)", "",
             "| NMPC | N | in loop: n | fallbacks | mean | median | p95 | max | "
             "replay median | in loop / replay |", "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in loop.iterrows():
        rep = sc.median_ms.get(r.nmpc, np.nan)
        lines.append(f"| {r.nmpc} | {r.horizon} | {r.n} | {r.n_failed} | {_fmt(r.mean_ms, '.3f')} "
                     f"| {_fmt(r.median_ms, '.3f')} | {_fmt(r.p95_ms, '.3f')} | "
                     f"{_fmt(r.max_ms, '.3f')} | {_fmt(rep, '.3f')} | "
                     f"{_fmt(r.in_loop_over_replay_median, '.2f')} |")  # fmt: skip
    return lines + ["", "Times in ms. In loop: the `nmpc_ms` column of the closed-loop run that "
                    "produced the problems, i.e. the controller's whole attitude step (solve, "
                    "checks, speed calculator) between the plant, FDI and logging; replay: the "
                    "same problems solved back to back (table above). The ratio is of the "
                    "medians.", ""]  # fmt: skip


def _split_table(df: pd.DataFrame) -> list[str]:
    sc = df[(df.section == "scenario") & (df.n > 0)]
    lines = ["## Where the time goes (scenario horizons, mean ms per step)", "",
             "| path | NMPC | update | solve | load |", "|---|---|---|---|---|"]  # fmt: skip
    for _, r in sc.iterrows():
        lines.append(f"| {r.path} | {r.nmpc} | {_fmt(r.update_ms_mean, '.3f')} | "
                     f"{_fmt(r.solve_ms_mean, '.3f')} | {_fmt(r.load_ms_mean, '.3f')} |")
    return lines + ["", "update: parameters and warm start (rebuild: also the NL file); solve: "
                    "the solver call (rebuild: also reading the NL file and creating the "
                    "nlpsol; do-mpc: `make_step`); load: reading and checking the solution.",
                    ""]  # fmt: skip


def markdown(df: pd.DataFrame, info: dict, extra: dict) -> str:
    """``timings.md`` from the table ``df`` (all figures read from it)."""
    lines = _intro(info, extra)
    for section, title in (("scenario", "Scenario horizons (paper: N_p = 5, N_f = 8)"),
                           ("horizon", "Horizon scaling")):  # fmt: skip
        sub = df[df.section == section]
        if not sub.empty:
            lines += _timing_table(sub, title)
    lines += _in_loop_table(df)
    lines += _split_table(df)
    if extra.get("profile"):
        lines += ["## Persistent path profile", "", extra["profile"], ""]
    if extra.get("sqp_profile"):
        lines += ["## SQP and RTI profile", "", extra["sqp_profile"], ""]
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
        out += _sqp_targets(sc, kind)
    return out


SQP_U_TOL = 1e-6
"""Target (docs/benchmark.md): sqp's first-stage torques within this of IPOPT's (scaled units)."""

SQP_RATIO, RTI_RATIO, SQP_FAST_SHARE = 0.3, 0.2, 1e-3
"""Targets (docs/benchmark.md): median / persistent median of sqp and rti; sqp's share
over 2.5 ms."""


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _sqp_targets(sc: pd.DataFrame, kind: str) -> list[str]:
    """The targets for ``sqp`` and ``rti`` (scenario horizons, same run)."""
    out = []
    pers = sc.loc[("persistent", kind)].median_ms
    if ("sqp", kind) in sc.index:
        q = sc.loc[("sqp", kind)]
        ratio = q.median_ms / pers
        out.append(f"sqp {kind}: median / persistent = {ratio:.2f} (<= {SQP_RATIO}: "
                   f"{_met(ratio <= SQP_RATIO)}); max |u - u_ipopt| = {q.max_du_vs_floor:.1e} "
                   f"(<= {SQP_U_TOL:g} on every step: {_met(q.max_du_vs_floor <= SQP_U_TOL)}); "
                   f"{100 * q.share_over_fast_period:.2f} % of steps over {FAST_PERIOD_MS:g} ms "
                   f"(<= {100 * SQP_FAST_SHARE:g} %: "
                   f"{_met(q.share_over_fast_period <= SQP_FAST_SHARE)}; in CPU time "
                   f"{100 * q.share_cpu_over_fast_period:.2f} %: "
                   f"{_met(q.share_cpu_over_fast_period <= SQP_FAST_SHARE)})")  # fmt: skip
    if ("rti", kind) in sc.index:
        q = sc.loc[("rti", kind)]
        ratio = q.median_ms / pers
        out.append(f"rti {kind}: median / persistent = {ratio:.2f} (<= {RTI_RATIO}: "
                   f"{_met(ratio <= RTI_RATIO)}); max |u - u_ipopt| = {q.max_du_vs_floor:.1e} "
                   "(not converged by design)")  # fmt: skip
    return out
