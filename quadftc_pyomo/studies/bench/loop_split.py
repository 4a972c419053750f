"""Where a whole closed-loop run spends its time, per solve path.

The same scenario is flown on the ``persistent`` (IPOPT), ``sqp`` and ``rti``
paths, in rotating order over a few rounds, and each run's wall-time split
(:attr:`~quadftc_pyomo.loop.simulation.SimulationResult.time_split`) is recorded:
setup (model building; zero once the solver cache holds the models), the
attitude block (NMPC solve and speed calculator), FDI, position, plant, sensor,
logging and exit check. The target compares, in the same benchmark run, the
time a run on ``sqp`` spends outside the attitude block with the NMPC time of
the ``persistent`` run.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

LOOP_PATHS = ("persistent", "sqp", "rti")
BLOCKS = ("attitude", "fdi", "position", "plant", "sensor", "logging", "exit")
TARGET = 0.5
"""Time outside the NMPC on ``sqp`` at most this share of the IPOPT path's NMPC time."""


def loop_split(scenario_path: str, rounds: int = 3, duration: float | None = None
               ) -> pd.DataFrame:  # fmt: skip
    """One row per (round, path): wall time per block [s], NMPC time, time outside it."""
    from ...loop.simulation import raise_if_interrupted, simulate
    from ...spec.scenario import load_scenario

    sc = load_scenario(scenario_path)
    for path in LOOP_PATHS:  # untimed: build and cache every model of every path
        simulate(replace(sc, controller=replace(sc.controller, solver=path)), duration=0.05)
    rows = []
    for r in range(rounds):
        for k in range(len(LOOP_PATHS)):
            path = LOOP_PATHS[(r + k) % len(LOOP_PATHS)]
            res = raise_if_interrupted(simulate(
                replace(sc, controller=replace(sc.controller, solver=path)), duration=duration))
            split = res.time_split
            inside = split["attitude"]
            rows.append({"round": r, "path": path, "wall_s": res.wall_s,
                         "nmpc_s": float(res.log["nmpc_ms"].sum()) / 1e3,
                         "outside_s": res.wall_s - inside,
                         **{f"{b}_s": split[b] for b in BLOCKS}, "setup_s": split["setup"]})
    return pd.DataFrame(rows)


def markdown(df: pd.DataFrame) -> str:
    """The section of ``timings.md``: median split per path and the target, per round."""
    med = df.groupby("path", sort=False).median(numeric_only=True)
    cols = ["wall_s", "nmpc_s", "outside_s", *[f"{b}_s" for b in BLOCKS]]
    lines = ["## A whole closed-loop run: where the time goes", "",
             "Median over rounds of one run per path (rotating order; models built before, "
             "so setup is ~0). `outside` = wall time minus the attitude block (NMPC and "
             "speed calculator). Times in s.", "",
             "| path | " + " | ".join(c.removesuffix("_s") for c in cols) + " |",
             "|---|" + "---|" * len(cols)]  # fmt: skip
    for path, row in med.iterrows():
        lines.append(f"| {path} | " + " | ".join(f"{row[c]:.3f}" for c in cols) + " |")
    ratios = []
    for _, g in df.groupby("round"):
        by = g.set_index("path")
        if {"sqp", "persistent"} <= set(by.index):
            ratios.append(by.loc["sqp", "outside_s"] / by.loc["persistent", "nmpc_s"])
    if ratios:
        worst, mid = max(ratios), float(np.median(ratios))
        verdict = "met" if mid <= TARGET else "not met"
        lines += ["", f"Target (docs/benchmark.md): a run on `sqp` spends at most {TARGET:g} x the "
                      f"`persistent` run's NMPC time outside the NMPC, in the same round: "
                      f"median ratio {mid:.2f}, worst {worst:.2f} over {len(ratios)} rounds "
                      f"-- **{verdict}**."]  # fmt: skip
    return "\n".join(lines) + "\n"
