"""Figures of the benchmark: per-step times and horizon scaling (results/timings_*.png)."""

from __future__ import annotations

import pandas as pd

from ...atomic import atomic_savefig
from ...paper import NMPC_MEAN_MS
from .paths import FLOOR, PATH_NAMES
from .report import PERIOD_MS


def plot_per_step(steps: pd.DataFrame, path: str) -> None:
    """Per-step solve time of each path, one panel per NMPC (cf. the paper's Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, kind in zip(axes, ("healthy", "fault"), strict=True):
        sub = steps[(steps.nmpc == kind) & (steps["round"] == 0)]  # one replay per path
        for name in PATH_NAMES:
            s = sub[sub.path == name]
            if not s.empty:
                ax.plot(s.t, s.total_ms, ".", ms=3, label=name)
        ax.axhline(PERIOD_MS, color="k", lw=0.8, ls="--", label=f"{PERIOD_MS:g} ms period")
        ax.axhline(NMPC_MEAN_MS[kind], color="r", lw=0.8, ls=":", label="paper mean")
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
