"""``results/sweeps/detection_delay.png``: detection delay of the first fault event.

Three panels, each a heatmap of the delay from 2.5 s to the first detection
(log colour scale; bold black: within the paper's 0.02 s; "—": not detected):
the family's lateral acceleration x heading (climbing members), then at
heading 0 the lateral acceleration x beta and x Q_dtau, today's other choices.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...paper import DETECTION_DELAY_S
from .choices import DEFAULTS, Q_DTAU


def _grid(df: pd.DataFrame, rows: str, cols: str) -> tuple[list, list, np.ndarray]:
    r, c = sorted(set(df[rows])), sorted(set(df[cols]))
    z = np.full((len(r), len(c)), np.nan)
    for row in df.itertuples(index=False):
        d = row.delay_s
        if d is not None and d == d:
            z[r.index(getattr(row, rows)), c.index(getattr(row, cols))] = d
    return r, c, z


def _panel(ax, r, c, z, xlabel, ylabel, title):
    from matplotlib.colors import LogNorm

    im = ax.imshow(np.where(np.isnan(z), np.nan, np.maximum(z, 1e-3)), origin="lower",
                   aspect="auto", cmap="viridis_r", norm=LogNorm(1e-3, 0.5))
    for i in range(len(r)):
        for j in range(len(c)):
            v = z[i, j]
            txt = "—" if np.isnan(v) else f"{1e3 * v:.0f}"
            ok = not np.isnan(v) and v <= DETECTION_DELAY_S + 1e-9
            ax.text(j, i, txt, ha="center", va="center", fontsize=7,
                    color="black" if ok else "white", fontweight="bold" if ok else None)
    ax.set_xticks(range(len(c)), [f"{v:g}" for v in c])
    ax.set_yticks(range(len(r)), [f"{v:g}" for v in r])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    return im


def delay_figure(fam: pd.DataFrame, ch: pd.DataFrame, path: Path) -> None:
    """Write the figure (module docstring) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ch = ch.assign(beta=ch["case.fdi.beta"].astype(float),
                   fdi_hz=ch["case.rates.fdi_hz"].astype(float),
                   q=[Q_DTAU[v] for v in ch["case.variant"]])
    climb = fam[fam["vertical"] == "climb"]
    zero = climb[climb["a_lat"] == 0]
    climb = pd.concat([climb[climb["a_lat"] > 0]] + [zero.assign(heading=h) for h in
                                                      sorted(set(climb["heading"]))])
    at_1k = ch[ch["fdi_hz"] == DEFAULTS["fdi_hz"]]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    im = _panel(axes[0], *_grid(climb, "a_lat", "heading"), "heading of the lateral move [deg]",
                "a_lat at 2.5 s [m/s^2]", "family (climbing), today's choices")
    _panel(axes[1], *_grid(at_1k[at_1k["case.variant"] == DEFAULTS["q_dtau"]], "a_lat", "beta"),
           "beta of (42)", "a_lat [m/s^2]", "heading 0, Q_dtau 0.1, FDI 1 kHz")
    _panel(axes[2], *_grid(at_1k[at_1k["beta"] == DEFAULTS["beta"]], "a_lat", "q"),
           "Q_dtau (D3 scaling)", "a_lat [m/s^2]", "heading 0, beta 0.01, FDI 1 kHz")
    fig.colorbar(im, ax=axes, label="detection delay [s] (cells: ms)")
    fig.suptitle("Detection delay of 'rotor 4 stuck at its previous speed' (2.5 s); "
                 f"bold black: within the paper's {DETECTION_DELAY_S:g} s", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
