"""FDI under measurement errors: false alarms and detection delay over beta x noise level.

Extends ``results/noise_study.md`` (gyro noise only). Every
flight runs with ``fdi.mode: observe`` (the FDI computes and is logged, never
switches), so the flight does not depend on beta or on the residual filter and
one flight gives the FDI's decisions for every beta and filter: they are
recomputed here from the logged residual (34), sample by sample, with the
threshold (42) and the isolation of Table 1 (``fdi.isolate``) -- the same
decision the FDI in the loop makes. Two flight sets:

* **fault-free**: a circle (0.5 m, 6 s per lap) for :data:`FREE_DURATION` s,
  :data:`SEEDS` seeds per cell: false alarms per minute;
* **faulty**: the paper's first event (rotor 4 stuck at its speed at 2.5 s) on
  two family members (today's, and one with a lateral move at the fault):
  detection delay and missed detections (none within :data:`WINDOW_S`).

Noise level k scales the typical values of docs/sensors.md (:data:`TYPICAL`).
An **alarm** is a control period (10 ms) in which some FDI sample is over the
threshold with a consistent isolation: in the loop each such period sets a
decision that the next control step applies, a reconfiguration (docs/fdi.md
D10: the samples between two commits make at most one event). The optional **residual
filter** (an extension beyond the paper) is a moving mean of d over
:data:`FILTER_S`; at 1 kHz it averages the observer's backward differences,
which telescope to (omega(k) - omega(k - n)) / (n Delta_FDI).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from ...atomic import REPO_ROOT
from ...control.fdi import isolate, threshold
from ...paper import DETECTION_DELAY_S, STUCK_ROTOR

TYPICAL = {"gyro_std": 5e-3, "gyro_bias_std": 1.7e-3, "attitude_std": 1e-2,
           "position_std": 1e-3, "velocity_std": 1e-2}
"""Level 1 (docs/sensors.md): BMI088 rate noise per 1 kHz sample, bias after a rest
calibration (0.1 deg/s), an onboard attitude estimate, motion capture, a state
estimator's velocity."""

FREE_LEVELS = (0.1, 0.3, 1.0)
"""Noise levels of the fault-free flights (3 min per cell and FDI rate)."""

FAULT_LEVELS = (0.0, 0.1, 0.3, 1.0)
FAULT_MEMBERS = ("a0_h0_climb", "a0.8_h270_climb")
"""Today's flight, and a member with a lateral move at the fault (detected in 1 ms noise-free)."""
BETAS = (1e-3, 2e-3, 5e-3, 0.01, 0.02, 0.05, 0.1)
FDI_HZ = (1000.0, 100.0)
FILTERS = {"none": 0.0, "mean20ms": 0.02}
FILTER_S = 0.02
"""[s] window of the moving-mean filter: the paper's detection budget."""

SEEDS = (1, 2, 3)
FREE_DURATION = 60.0
"""[s] per fault-free flight: 3 seeds make 3 min per cell; no alarm in 3 min bounds
the rate below 1 per minute at 95 % (Poisson: 3 / 3 min)."""

WINDOW_S = 0.5
"""[s] a fault not detected within this (the paper's next event) is missed."""

CONTROL_S = 0.01


def noisy(sc, level: float, seed: int):
    """``sc`` with every channel of :data:`TYPICAL` scaled by ``level``, seeded."""
    return replace(sc, noise=replace(sc.noise, seed=int(seed),
                                     **{k: level * v for k, v in TYPICAL.items()}))


def free_scenario(base, level: float, fdi_hz: float, seed: int):
    """A fault-free circle flight, FDI observing only."""
    from ...spec.trajectories import TrajectorySettings

    traj = TrajectorySettings(kind="circle", params={
        "centre": (0.0, 0.0), "height": 1.0, "radius": 0.5, "period": 6.0,
        "turns": 9, "ramp": 1.0})
    sc = replace(base, name="roc_free", duration=FREE_DURATION, trajectory=traj, faults=(),
                 fdi=replace(base.fdi, mode="observe"),
                 rates=replace(base.rates, fdi_hz=fdi_hz))
    return noisy(sc, level, seed)


def filtered(d: np.ndarray, n: int) -> np.ndarray:
    """Moving mean of the rows of ``d`` over the last ``n`` samples (n = 1: unchanged)."""
    if n <= 1:
        return d
    c = np.cumsum(np.vstack([np.zeros((1, 3)), d]), axis=0)
    out = np.empty_like(d)
    k = np.arange(1, len(d) + 1)
    lo = np.maximum(k - n, 0)
    out[:] = (c[k] - c[lo]) / (k - lo)[:, None]
    return out


def decisions(fdi_log: pd.DataFrame, params, filt_s: float, fdi_hz: float):
    """Times, ||d|| and isolated rotor (0: none) of every FDI sample, after the filter."""
    ok = fdi_log["norm_d"].notna().to_numpy()
    t = fdi_log["t"].to_numpy()[ok]
    d = fdi_log[["d1", "d2", "d3"]].to_numpy()[ok]
    d = filtered(d, max(1, round(filt_s * fdi_hz)))
    rotor = np.array([isolate(x) or 0 for x in d])
    return t, np.linalg.norm(d, axis=1), rotor


def count_alarms(t: np.ndarray, norm: np.ndarray, rotor: np.ndarray, gamma: float) -> int:
    """Control periods with an isolated sample over ``gamma`` (module docstring)."""
    hit = (norm > gamma) & (rotor > 0)
    return int(len(np.unique(np.ceil(t[hit] / CONTROL_S - 1e-6).astype(int))))


def first_detection(t, norm, rotor, gamma, t_fault) -> tuple[float | None, int]:
    """Delay to the first isolated sample over ``gamma`` after ``t_fault``, and its rotor."""
    idx = np.flatnonzero((t > t_fault + 1e-9) & (t <= t_fault + WINDOW_S + 1e-9)
                         & (norm > gamma) & (rotor > 0))
    if not len(idx):
        return None, 0
    return float(t[idx[0]] - t_fault), int(rotor[idx[0]])


def free_rows(args) -> list[dict]:
    """One fault-free flight: alarm counts for every beta and filter."""
    base, level, fdi_hz, seed = args
    from ...loop.simulation import raise_if_interrupted, simulate

    res = raise_if_interrupted(simulate(free_scenario(base, level, fdi_hz, seed)))
    minutes = (float(res.fdi_log["t"].iloc[-1]) - float(res.fdi_log["t"].iloc[0])) / 60.0
    rows = []
    for fname, fs in FILTERS.items():
        t, norm, rotor = decisions(res.fdi_log, res.params, fs, fdi_hz)
        rows += [{"set": "free", "level": level, "fdi_hz": fdi_hz, "filter": fname,
                  "seed": seed, "beta": b, "minutes": minutes, "outcome": res.outcome.value,
                  "alarms": count_alarms(t, norm, rotor, threshold(res.params, b))}
                 for b in BETAS]
    return rows


def faulty_rows(args) -> list[dict]:
    """One faulty flight (FDI observing): delay and isolated rotor per beta and filter."""
    base, member, level, fdi_hz, seed = args
    from ...loop.simulation import raise_if_interrupted, simulate
    from ...spec.config import FaultEvent
    from ...spec.trajectories import TrajectorySettings
    from ..family import parse_label

    tr = parse_label(member).trajectory()
    sc = replace(base, name="roc_fault", duration=2.5 + WINDOW_S + 0.01,
                 trajectory=TrajectorySettings(kind=tr["kind"], params=tr["params"]),
                 faults=(FaultEvent(t=2.5, rotor=STUCK_ROTOR, alpha="hold"),),
                 fdi=replace(base.fdi, mode="observe"), rates=replace(base.rates, fdi_hz=fdi_hz))
    res = raise_if_interrupted(simulate(noisy(sc, level, seed)))
    rows = []
    for fname, fs in FILTERS.items():
        t, norm, rotor = decisions(res.fdi_log, res.params, fs, fdi_hz)
        for b in BETAS:
            delay, r = first_detection(t, norm, rotor, threshold(res.params, b), 2.5)
            rows.append({"set": "fault", "member": member, "level": level, "fdi_hz": fdi_hz,
                         "filter": fname, "seed": seed, "beta": b, "delay_s": delay,
                         "rotor": r, "outcome": res.outcome.value})
    return rows


def tasks(base) -> list[tuple]:
    """Every flight of the study: (function, args), the long ones first."""
    out = [(free_rows, (base, lv, hz, s)) for lv in FREE_LEVELS for hz in FDI_HZ for s in SEEDS]
    out += [(faulty_rows, (base, m, lv, hz, s)) for lv in FAULT_LEVELS for hz in FDI_HZ
            for m in FAULT_MEMBERS for s in (SEEDS if lv > 0 else SEEDS[:1])]
    return out


def _call(task):
    fn, args = task
    return fn(args)


def run_roc(base, workers: int = 2) -> pd.DataFrame:
    """All flights on a pool of ``workers`` spawn processes; one row per flight, beta, filter."""
    import multiprocessing as mp

    rows: list[dict] = []
    with mp.get_context("spawn").Pool(workers) as pool:
        for part in pool.imap_unordered(_call, tasks(base)):
            rows += part
    return pd.DataFrame(rows)


def roc_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per noise level, FDI rate, filter and beta: false alarms per minute, delays, misses."""
    keys = ["level", "fdi_hz", "filter", "beta"]
    free = df[df["set"] == "free"].groupby(keys).agg(alarms=("alarms", "sum"),
                                                      minutes=("minutes", "sum"))
    free["per_min"] = free["alarms"] / free["minutes"]
    free["per_min_ub95"] = np.where(free["alarms"] == 0, 3.0 / free["minutes"], np.nan)
    fault = df[df["set"] == "fault"].assign(
        ok=lambda x: x["delay_s"].notna() & (x["rotor"] == STUCK_ROTOR),
        fast=lambda x: x["ok"] & (x["delay_s"].fillna(math.inf) <= DETECTION_DELAY_S + 1e-9))
    fa = fault.groupby(keys).agg(flights=("ok", "size"), detected=("ok", "sum"),
                                 within_20ms=("fast", "sum"),
                                 median_delay_s=("delay_s", "median"))
    fa["missed"] = fa["flights"] - fa["detected"]
    return free.join(fa, how="outer").reset_index()


def recommend(tab: pd.DataFrame, level: float = 1.0) -> dict:
    """Per FDI rate and filter, the smallest beta without a false alarm at noise ``level``.

    Returns ``{"options": {label: row}, "best": label or None}``; each row has
    ``beta``, ``within`` (share of the faulty flights isolated as rotor 4 within
    0.02 s at that beta) and ``missed``. ``best`` has the largest ``within``;
    ties go to no filter, then the smaller beta.
    """
    options = {}
    sub = tab[(tab["level"] == level) & (tab["alarms"] == 0) & tab["flights"].notna()]
    for (hz, filt), g in sub.groupby(["fdi_hz", "filter"]):
        r = g.sort_values("beta").iloc[0]
        options[f"Delta_FDI {1e3 / hz:g} ms, filter {filt}"] = {
            "beta": float(r["beta"]), "within": float(r["within_20ms"] / r["flights"]),
            "missed": int(r["missed"]), "minutes": float(r["minutes"]), "filter": filt}
    best = max(options, key=lambda k: (options[k]["within"], options[k]["filter"] == "none",
                                       -options[k]["beta"]), default=None)
    return {"options": options, "best": best}


def recommendation_lines(rec: dict) -> list[str]:
    """The recommended beta and its reason, as Markdown lines."""
    if rec["best"] is None:
        return ["- no beta of the grid is free of false alarms at typical noise (k = 1)."]
    lines = [f"- {k}: beta = {v['beta']:g} (no alarm in {v['minutes']:.0f} min, rate < "
             f"{3.0 / v['minutes']:.1f}/min at 95 %); within 0.02 s: {100 * v['within']:.0f} % "
             f"of the faulty flights, missed {v['missed']}" for k, v in rec["options"].items()]
    b = rec["options"][rec["best"]]
    lines += ["", f"**Recommended: {rec['best']}, beta = {b['beta']:g}.** It is the smallest "
              "beta of the grid without a false alarm at typical noise for that FDI, and of "
              "all such choices it detects the most faulty flights within the paper's 0.02 s "
              "(the observer (32) divides the gyro noise by Delta_FDI, so a faster FDI needs "
              "a larger beta, which then misses the quiet faults)."]
    return lines


def roc_markdown(tab: pd.DataFrame, rec: dict) -> str:
    """``results/fdi_roc.md``: the table, how to read it, the recommended beta."""
    lines = [
        "# FDI under measurement errors: false alarms and detection over beta x noise",
        "",
        "Generated by `make sweeps` (`quadftc_pyomo.studies.sweeps.roc`); do not edit by hand.",
        "Noise level k scales the typical values of docs/sensors.md on every channel: "
        + ", ".join(f"{k} {v:g}" for k, v in TYPICAL.items()) + ".",
        f"False alarms: fault-free circle flights, FDI observing only, {len(SEEDS)} seeds x "
        f"{FREE_DURATION:g} s per cell; an alarm is a 10 ms control period with an isolated",
        "sample over the threshold (a reconfiguration in the loop); `ub95`: the 95 % upper",
        "bound of the rate when none was seen. Detection: rotor 4 stuck at its speed at "
        f"2.5 s on {', '.join(FAULT_MEMBERS)} (FDI observing);",
        f"`missed`: the first isolated detection within {WINDOW_S:g} s is not rotor 4, or "
        f"none. Filter `mean20ms`: moving mean of the residual over {1e3 * FILTER_S:g} ms",
        "(an extension beyond the paper).",
        "",
        "| k | Delta_FDI | filter | beta | false alarms / min | ub95 | detected | within "
        "0.02 s | missed | median delay [s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]

    def cell(v, spec):
        return "—" if v is None or pd.isna(v) else format(v, spec)

    for r in tab.sort_values(["fdi_hz", "filter", "level", "beta"],
                             ascending=[False, True, True, True]).itertuples(index=False):
        lines.append(
            f"| {r.level:g} | {1e3 / r.fdi_hz:g} ms | {r.filter} | {r.beta:g} "
            f"| {cell(r.per_min, '.1f')} | {cell(r.per_min_ub95, '.2f')} "
            f"| {cell(r.detected, '.0f')}/{cell(r.flights, '.0f')} "
            f"| {cell(r.within_20ms, '.0f')} | {cell(r.missed, '.0f')} "
            f"| {cell(r.median_delay_s, '.3f')} |")
    lines += ["", "## Recommended beta", "", *recommendation_lines(rec)]
    lines += ["", "![ROC](fdi_roc.png)", ""]
    return "\n".join(lines)


def roc_figure(tab: pd.DataFrame, path) -> None:
    """False alarms per minute against the share detected within 0.02 s, per beta."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True, sharey=True)
    for ax, hz in zip(axes, FDI_HZ, strict=True):
        for (lv, filt), g in tab[(tab["fdi_hz"] == hz) & tab["per_min"].notna()
                                 & tab["flights"].notna()].groupby(["level", "filter"]):
            g = g.sort_values("beta")
            x = np.maximum(g["per_min"].to_numpy(), 0.1)
            y = g["within_20ms"] / g["flights"]
            ax.plot(x, y, "o-" if filt == "none" else "s--", label=f"k = {lv:g}, {filt}")
            for xb, yb, b in zip(x, y, g["beta"], strict=True):
                ax.annotate(f"{b:g}", (xb, yb), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
        ax.set_xscale("log")
        ax.set_xlabel("false alarms per minute (0 drawn at 0.1)")
        ax.set_title(f"Delta_FDI = {1e3 / hz:g} ms", fontsize=9)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("share detected within 0.02 s")
    fig.suptitle("FDI ROC over beta (labels) x noise level k", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_roc(out, workers: int = 2) -> pd.DataFrame:
    """Run the study, write ``fdi_roc.csv`` (raw rows), then :func:`write_roc_tables`."""
    from pathlib import Path

    from ...atomic import atomic_write_text
    from ...spec.scenario import load_scenario

    root = REPO_ROOT
    df = run_roc(load_scenario(root / "scenarios" / "alpha_change.yaml"), workers)
    atomic_write_text(Path(out) / "fdi_roc.csv", df.to_csv(index=False, lineterminator="\n"))
    return write_roc_tables(out)


def read_roc(out) -> pd.DataFrame:
    """The raw rows of ``fdi_roc.csv`` (missing delays as None)."""
    from pathlib import Path

    df = pd.read_csv(Path(out) / "fdi_roc.csv")
    return df.assign(delay_s=df["delay_s"].astype(object).where(df["delay_s"].notna(), None))


def write_roc_tables(out) -> pd.DataFrame:
    """``fdi_roc.md`` and ``fdi_roc.png`` from the committed ``fdi_roc.csv``."""
    from pathlib import Path

    from ...atomic import atomic_write_text

    tab = roc_table(read_roc(out))
    atomic_write_text(Path(out) / "fdi_roc.md", roc_markdown(tab, recommend(tab)))
    roc_figure(tab, Path(out) / "fdi_roc.png")
    return tab
