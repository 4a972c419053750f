"""``report.md``, ``results.csv`` and the figures of a campaign, built from its rows.

Figures (PNG, in the campaign folder):

* ``heatmap_<metric>.png``: rotor x alpha, one panel per fault time (columns)
  and baseline (rows), for the tracking RMS after the fault, the detection
  delay and loss of control; the analytic feasibility range of each rotor is
  drawn as a bracket on its row, and harmless cases are ringed
  (:mod:`.analysis`);
* ``baselines.png``: the paper's FTC against ``no_ftc`` and ``oracle`` per alpha;
* ``spin.png``: the analytic equilibrium yaw rate r* (:mod:`quadftc_pyomo.studies.spin`)
  against the settled yaw rate of each row, per plant (rows with a settle rule).

The headline table of ``report.md`` counts the verdicts
(:func:`quadftc_pyomo.loop.settle.verdict`) per fault time and baseline, the plants
(axis ``plant``; a campaign without it flies the paper's plant) side by side. The
paper's drag-free plant is marked :data:`UNBOUNDED` wherever its verdicts are shown.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ...atomic import atomic_savefig, atomic_write_text
from ...loop.settle import BEYOND, KEPT, LOST, UNSETTLED
from .analysis import CLASSES, classify, disagreements, row_verdict
from .cases import expand
from .spec import BASELINES

UNBOUNDED = "yaw spin unbounded in this model"
"""The mark of the paper's drag-free plant: nothing opposes a stuck rotor's yaw torque."""

PAPER_PLANT = "paper"
"""The label of the paper's plant (and the plant of a campaign without a ``plant`` axis)."""

HEATMAPS = (
    ("rms_after_fault_m", "tracking RMS after the fault [cm]", 100.0, "viridis", 100.0),
    ("delay_s", "detection delay [ms]", 1000.0, "magma", None),
    ("loss_of_control", "loss of control (1 = lost)", 1.0, "Reds", None),
)
"""(column, title, scale, colour map, top of the colour scale or None) of each heatmap; the
RMS scale stops at 100 cm (loss of control is 1 m) so that diverged runs do not flatten it."""


def _numeric(col: pd.Series) -> pd.Series:
    """A column as floats: booleans as 0/1, missing values as NaN."""
    return pd.to_numeric(col.map(lambda v: float(v) if v is not None else np.nan),
                         errors="coerce")


def _grid(rows: pd.DataFrame, column: str, scale: float) -> tuple[np.ndarray, list, list]:
    """rotor x alpha matrix of ``column`` (mean over any other axis)."""
    rotors = sorted(rows["rotor"].dropna().unique())
    alphas = sorted(rows["alpha"].dropna().unique(), key=float)
    vals = _numeric(rows[column])
    table = (rows.assign(_v=vals * scale).pivot_table(index="rotor", columns="alpha",
                                                      values="_v", aggfunc="mean"))  # fmt: skip
    return table.reindex(index=rotors, columns=alphas).to_numpy(float), rotors, alphas


def _bracket(ax, feas: pd.DataFrame | None, rotors: list, alphas: list) -> None:
    """The analytic alpha range of each rotor row, as a blue bracket."""
    if feas is None or not len(feas) or feas["alpha_lo"].isna().all():
        return
    step = float(alphas[1]) - float(alphas[0]) if len(alphas) > 1 else 1.0
    for i, rotor in enumerate(rotors):
        sub = feas[feas["rotor"] == rotor].dropna(subset=["alpha_lo"])
        if not len(sub):
            continue
        lo, hi = float(sub["alpha_lo"].iloc[0]), float(sub["alpha_hi"].iloc[0])
        x0 = (lo - float(alphas[0])) / step
        x1 = (hi - float(alphas[0])) / step
        ax.plot([x0, x0, x1, x1], [i + 0.3, i + 0.42, i + 0.42, i + 0.3], color="deepskyblue",
                lw=1.6)


def _mark_harmless(ax, sub: pd.DataFrame, rotors: list, alphas: list) -> None:
    """A blue ring on each harmless case (not detected, not needed)."""
    h = sub[sub["fault_class"] == "harmless"]
    if len(h):
        xs = [alphas.index(a) for a in h["alpha"]]
        ys = [rotors.index(r) for r in h["rotor"]]
        ax.scatter(xs, ys, s=16, facecolors="none", edgecolors="deepskyblue", linewidths=1.0)


def heatmap(rows: pd.DataFrame, column: str, title: str, scale: float, cmap: str,
            cap: float | None, path: Path, plant: str | None = None):  # fmt: skip
    """One figure: panels per baseline (rows) and fault time (columns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bases = _baselines(rows)
    times = sorted(rows["t_fault"].dropna().unique())
    fig, axes = plt.subplots(len(bases), len(times), squeeze=False, layout="constrained",
                             figsize=(4.2 * len(times), 2.0 * len(bases) + 0.8))  # fmt: skip
    cm = matplotlib.colormaps[cmap].copy()
    cm.set_bad("0.85")  # undefined cells in light grey
    finite = _numeric(rows[column]) * scale
    vmax = float(np.nanmax(finite)) if finite.notna().any() else 1.0
    vmax = min(vmax, cap) if cap is not None else vmax
    for i, b in enumerate(bases):
        for j, t in enumerate(times):
            ax = axes[i][j]
            sub = rows[(rows["baseline"] == b) & (rows["t_fault"] == t)]
            grid, rotors, alphas = _grid(sub, column, scale)
            im = ax.imshow(grid, aspect="auto", cmap=cm, vmin=0.0, vmax=vmax or 1.0,
                           origin="lower", interpolation="nearest")  # fmt: skip
            if "alpha_lo" in sub:
                _bracket(ax, sub, rotors, alphas)
                _mark_harmless(ax, sub, rotors, alphas)
            ax.set_yticks(range(len(rotors)), [f"rotor {int(r)}" for r in rotors], fontsize=7)
            ticks = range(0, len(alphas), max(1, len(alphas) // 5))
            ax.set_xticks(list(ticks), [f"{float(alphas[k]):.2f}" for k in ticks], fontsize=7)
            ax.set_title(f"{b}, fault at {t:g} s", fontsize=8)
            if i == len(bases) - 1:
                ax.set_xlabel("stuck value alpha", fontsize=7)
    fig.colorbar(im, ax=axes, shrink=0.8, label=title, extend="max" if cap else "neither")
    on = "" if plant is None else f"{plant_title(plant)}: "
    fig.suptitle(f"{on}{title}; grey: undefined (not detected, or crashed); blue bracket: alpha "
                 "range the analysis calls recoverable; ring: harmless", fontsize=9)
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
    return path


def _baselines(rows: pd.DataFrame) -> list[str]:
    """The baselines of ``rows``: the named configurations in their order, then the others
    (users' controllers) sorted."""
    present = {b for b in rows["baseline"] if isinstance(b, str)}
    return [b for b in BASELINES if b in present] + sorted(present - set(BASELINES))


def baselines_plot(rows: pd.DataFrame, path: Path, plant: str | None = None) -> Path:
    """Share of cases that lost control, and median tracking RMS, per alpha and baseline."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.4))
    for b in _baselines(rows):
        sub = rows[rows["baseline"] == b]
        if not len(sub):
            continue
        g = sub.assign(lost=sub["loss_of_control"].fillna(False).astype(float)).groupby("alpha")
        a1.plot(g["lost"].mean(), marker=".", label=b)
        a2.semilogy(100 * g["rms_after_fault_m"].median(), marker=".", label=b)
    a1.set(xlabel="stuck value alpha", ylabel="share of cases that lost control",
           title="loss of control (all rotors and fault times)"
           + ("" if plant is None else f"\n{plant_title(plant)}"))
    a2.set(xlabel="stuck value alpha", ylabel="median tracking RMS after the fault [cm]",
           title="tracking")
    a1.legend()
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
    return path


def grid_rows(rows: pd.DataFrame) -> pd.DataFrame:
    """The rows of a rotor x alpha heatmap: those with a numeric stuck value (not "hold")."""
    return rows[pd.to_numeric(rows["alpha"], errors="coerce").notna()]


def plants(rows: pd.DataFrame) -> pd.Series:
    """The plant label of each row: its ``case.plant``, else the paper's."""
    if "case.plant" not in rows:
        return pd.Series(PAPER_PLANT, index=rows.index, dtype=object)
    return rows["case.plant"].where(rows["case.plant"].notna(), PAPER_PLANT).astype(str)


def label_plants(rows: pd.DataFrame, scenarios: dict[str, dict]) -> pd.DataFrame:
    """Rows with ``case.plant`` filled where no ``plant`` axis gave it: the case's
    ``vehicle.physics`` preset (a campaign whose base flies the realistic preset is on the
    realistic plant, not on the paper's); a row whose case is not in ``scenarios`` keeps
    the paper's label."""
    def preset(h):
        vehicle = scenarios.get(h, {}).get("vehicle") or {}
        return str(vehicle.get("physics") or PAPER_PLANT)

    given = rows["case.plant"] if "case.plant" in rows else pd.Series(None, index=rows.index)
    fill = rows["hash"].map(preset) if "hash" in rows else PAPER_PLANT
    return rows.assign(**{"case.plant": given.where(given.notna(), fill)})


def plant_title(plant: str) -> str:
    """A plant's label as shown beside its verdicts (the paper's marked :data:`UNBOUNDED`)."""
    return f"{plant} ({UNBOUNDED})" if plant == PAPER_PLANT else plant


def verdicts(rows: pd.DataFrame) -> pd.Series:
    """The verdict of each row (:func:`.analysis.row_verdict`)."""
    return pd.Series([row_verdict(r) for _, r in rows.iterrows()], index=rows.index, dtype=object)


def headline(rows: pd.DataFrame) -> pd.DataFrame:
    """Per fault time and baseline, per plant: cases, loss of control, beyond the sensor's
    range, unsettled, and recoverable cases not kept (``fault_class`` recoverable)."""
    df = rows.assign(_plant=plants(rows), _verdict=verdicts(rows))
    rec = (df["fault_class"] == "recoverable") if "fault_class" in df else False
    df = df.assign(_rec_lost=rec & df["_verdict"].notna() & (df["_verdict"] != KEPT))
    out = []
    keys = sorted({(float(t), b) for t, b in zip(df["t_fault"], df["baseline"], strict=True)
                   if not pd.isna(t) and isinstance(b, str)},
                  key=lambda k: (k[0], _baselines(df).index(k[1])))  # fmt: skip
    order = list(dict.fromkeys([PAPER_PLANT, *sorted(set(df["_plant"]))]))
    names = [p for p in order if (df["_plant"] == p).any()]
    for t, b in keys:
        line = {"fault at [s]": t, "baseline": b}
        for p in names:
            sub = df[(df["t_fault"] == t) & (df["baseline"] == b) & (df["_plant"] == p)]
            tag = f" ({p})" if len(names) > 1 else ""
            line[f"cases{tag}"] = len(sub)
            for v, short in ((LOST, "loss of control"), (BEYOND, "beyond range"),
                             (UNSETTLED, "unsettled")):
                line[f"{short}{tag}"] = int((sub["_verdict"] == v).sum())
            line[f"recoverable lost{tag}"] = int(sub["_rec_lost"].sum())
        out.append(line)
    return pd.DataFrame(out)


def _headline_lines(rows: pd.DataFrame) -> list[str]:
    names = list(dict.fromkeys(plants(rows)))
    marks = "; ".join(plant_title(p) for p in sorted(names, key=lambda p: p != PAPER_PLANT))
    return [f"Plants: {marks}. A verdict is one of: {LOST}, {BEYOND} (the gyro clipped for "
            f"more than 0.1 s: no attitude estimator, docs/sensors.md), {UNSETTLED} (the case "
            f"reached its longest window before its verdict settled), {KEPT}; only the last "
            f"keeps control. *Recoverable lost*: cases the analysis calls recoverable whose "
            f"verdict is not {KEPT}.{_window_note(rows)}", "", _table(headline(rows))]


def _window_note(rows: pd.DataFrame) -> str:
    """A warning for rows run over a fixed window, without a settle rule (``settled`` unset)."""
    settled = rows["settled"] if "settled" in rows else pd.Series(None, index=rows.index)
    ran = rows["loss_of_control"].notna() if "loss_of_control" in rows else True  # not crashed
    fixed = int((settled.isna() & ran).sum())
    if not fixed:
        return ""
    return (f" **{fixed} of {len(rows)} rows ran over a fixed window without a settle rule**: "
            f"their verdict holds for that window only, and later the spin may change it "
            f"(a `settle` section runs each case until its verdict settles, docs/campaign.md).")


def spin_plot(rows: pd.DataFrame, scenarios: dict[str, dict], path: Path) -> Path | None:
    """Analytic r* (S1) per rotor against alpha, and the settled yaw rate of each row, one
    panel per plant; None when no row has a settled yaw rate."""
    if "yaw_rate_settled_rad_s" not in rows or rows["yaw_rate_settled_rad_s"].isna().all():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import spin
    from .analysis import _base_key, _vehicle_and_trajectory

    df = rows.assign(_plant=plants(rows), _verdict=verdicts(rows))
    names = list(dict.fromkeys(sorted(df["_plant"], key=lambda p: p != PAPER_PLANT)))
    fig, axes = plt.subplots(1, len(names), squeeze=False, figsize=(5.2 * len(names), 3.8),
                             layout="constrained")  # fmt: skip
    colours = dict(zip((1, 2, 3, 4), ("C0", "C1", "C2", "C3"), strict=True))
    for ax, p in zip(axes[0], names, strict=True):
        sub = df[(df["_plant"] == p) & df["yaw_rate_settled_rad_s"].notna()]
        bounded = False
        if len(sub) and sub.iloc[0]["hash"] in scenarios:
            params, _ = _vehicle_and_trajectory(_base_key(scenarios[sub.iloc[0]["hash"]]))
            grid = np.linspace(0.0, 1.0, 41)
            for rotor in sorted({int(r) for r in sub["rotor"].dropna()}):
                r_star = [spin.equilibrium(params, rotor, float(a)).r_star for a in grid]
                if np.isfinite(r_star).any():  # NaN: no term bounds the spin
                    bounded = True
                    ax.plot(grid, r_star, color=colours.get(rotor, "k"), lw=1.2,
                            label=f"r* rotor {rotor}")
        for v, marker in ((KEPT, "o"), (LOST, "x"), (BEYOND, "^"), (UNSETTLED, "s")):
            pts = sub[sub["_verdict"] == v]
            if len(pts):
                ax.scatter(pts["alpha_true"].astype(float), pts["yaw_rate_settled_rad_s"],
                           marker=marker, s=18, c=[colours.get(int(r), "k") for r in pts["rotor"]],
                           label=f"simulated: {v}")  # fmt: skip
        ax.axhline(0.0, color="0.7", lw=0.6)
        note = "" if bounded else "\nr* unbounded: no drag opposes the yaw torque"
        ax.set(xlabel="stuck value alpha", ylabel="yaw rate r [rad/s]",
               title=f"{plant_title(p)}{note}")
        ax.title.set_fontsize(8)
        ax.legend(fontsize=6)
    fig.suptitle("equilibrium yaw rate r* (studies/spin.py, lines) against the settled yaw "
                 "rate of each case (mean over the last settle window, markers)", fontsize=9)
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
    return path


def spin_agreement(rows: pd.DataFrame, scenarios: dict[str, dict]) -> pd.DataFrame | None:
    """The analytic r* (S1) against the settled yaw rate, per plant, fault time and baseline:
    rows that settled without losing control (a lost run ends before its spin is steady)
    and have a finite r*, and the median and largest relative
    difference |r_settled / r* - 1| (None when no plant bounds the spin)."""
    if "yaw_rate_settled_rad_s" not in rows:
        return None
    from .. import spin
    from .analysis import _base_key, _vehicle_and_trajectory

    df = rows.assign(_plant=plants(rows), _verdict=verdicts(rows))
    steady = df["_verdict"].isin([KEPT, BEYOND]) & (df.get("settled") == True)  # noqa: E712
    df = df[steady & df["yaw_rate_settled_rad_s"].notna() & df["rotor"].notna()
            & df["hash"].isin(list(scenarios))]
    if not len(df):
        return None
    memo: dict = {}

    def r_star(r) -> float:
        base = _base_key(scenarios[r["hash"]])
        key = (base, int(r["rotor"]), float(r["alpha_true"]))
        if key not in memo:
            params, _ = _vehicle_and_trajectory(base)
            memo[key] = spin.equilibrium(params, key[1], key[2]).r_star
        return memo[key]

    df = df.assign(_r_star=[r_star(r) for _, r in df.iterrows()])
    df = df[np.isfinite(df["_r_star"].astype(float)) & (df["_r_star"].abs() > 1.0)]
    if not len(df):
        return None
    rel = (df["yaw_rate_settled_rad_s"] / df["_r_star"] - 1.0).abs()
    df = df.assign(_rel=rel)
    out = []
    for (p, t, b), sub in df.groupby(["_plant", "t_fault", "baseline"], sort=True):
        out.append({"plant": p, "fault at [s]": t, "baseline": b, "rows": len(sub),
                    "median |r/r* - 1|": float(sub["_rel"].median()),
                    "max |r/r* - 1|": float(sub["_rel"].max()),
                    "same sign": int((np.sign(sub["yaw_rate_settled_rad_s"])
                                      == np.sign(sub["_r_star"])).sum())})
    return pd.DataFrame(out)


def bands(rows: pd.DataFrame) -> pd.DataFrame | None:
    """The flyable band [alpha_lo, alpha_hi] of the analysis per plant, rotor and fault time
    (the drag terms of a plant change its demand, so each plant has its own)."""
    if "alpha_lo" not in rows:
        return None
    df = rows.assign(_plant=plants(rows)).dropna(subset=["rotor", "t_fault"])
    if not len(df):
        return None
    g = df.groupby(["_plant", "rotor", "t_fault"], sort=True)[["alpha_lo", "alpha_hi"]].first()
    return g.reset_index().rename(columns={"_plant": "plant", "t_fault": "fault at [s]"})


def _table(df: pd.DataFrame) -> str:
    """A DataFrame as a Markdown table (no extra dependency)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_cell(v) for v in r.tolist()) + " |")
    return "\n".join(lines)


def _cell(v) -> str:
    if isinstance(v, float):
        return "" if np.isnan(v) else f"{v:.4g}"
    return str(v)


def write_report(campaign, run, out: str | Path, cases: list | None = None) -> Path:
    """Write ``results.csv``, the figures and ``report.md`` of a campaign; returns report.md.

    ``cases``: the campaign's cases, if already expanded.
    """
    out = Path(out)
    rows = run.rows.copy()
    scenarios = {c.hash: c.scenario for c in (expand(campaign) if cases is None else cases)}
    rows = label_plants(rows, scenarios)
    classes = classify(rows, scenarios)
    if classes is not None:
        rows = rows.merge(classes, on="hash", how="left")
    rows.to_csv(out / "results.csv", index=False)
    names = list(dict.fromkeys(sorted(plants(rows), key=lambda p: p != PAPER_PLANT)))
    figs = []
    for plant in names:  # one set per plant: a mean over two plants would describe neither
        sub = rows[plants(rows) == plant] if len(names) > 1 else rows
        tag = "_" + re.sub(r"[^A-Za-z0-9_-]", "_", plant) if len(names) > 1 else ""
        on_grid = grid_rows(sub)
        if len(on_grid):  # a rotor x alpha grid: a trajectory family with "hold" has none
            figs += [heatmap(on_grid, *spec, out / f"heatmap_{spec[0]}{tag}.png", plant=plant)
                     for spec in HEATMAPS if spec[0] in rows]
        figs.append(baselines_plot(sub, out / f"baselines{tag}.png", plant=plant))
    spin_fig = spin_plot(rows, scenarios, out / "spin.png")
    if spin_fig is not None:
        figs.append(spin_fig)
    first = next(iter(scenarios.values()))
    loop = (float(first["fdi"]["beta"]), 1.0 / float(first["rates"]["position_hz"]),
            first["controller"]["position"]["inversion"])  # beta, FL period, D14
    extra = []
    agree = spin_agreement(rows, scenarios)
    if agree is not None:
        extra += ["## Equilibrium yaw rate: analysis against simulation", "",
                  "Rows that settled without losing control (verdict control kept or beyond "
                  "the sensor's range; the settled yaw rate is the mean over the last settle "
                  "window) and a bounded r* (S1) of studies/spin.py (hover, level, the "
                  "vehicle's drag terms; |r*| > 1 rad/s). The balance is made in hover: a "
                  "fault during the manoeuvre and the FTC's own torques move it. Figure: "
                  "spin.png.", "", _table(agree), ""]
    band = bands(rows) if classes is not None else None
    if band is not None and band["plant"].nunique() > 1:
        extra += ["## The flyable band per plant", "",
                  "alpha_lo..alpha_hi of studies/feasibility.py alpha_range from the fault to "
                  "the case's end, with each plant's drag terms on the reference (docs/"
                  "feasibility.md).", "", _table(band), ""]
    text = render(campaign, run, rows, classes is not None, loop, figs, out, extra)
    return atomic_write_text(out / "report.md", text)


def _outcomes(rows: pd.DataFrame) -> pd.DataFrame:
    lost = rows["loss_of_control"].fillna(False).astype(bool)
    g = rows.assign(lost=lost).groupby("baseline")
    table = g["outcome"].value_counts().unstack(fill_value=0)
    table["lost control"] = g["lost"].sum()
    table["median RMS after fault [cm]"] = 100 * g["rms_after_fault_m"].median()
    return table.reset_index()


def _timing(run, out: Path) -> list[str]:
    rows = run.rows
    path = out / "timing.json"
    last = json.loads(path.read_text()) if path.exists() else None
    if last is None:  # written by every call that runs cases
        last = {"cases_run": run.n_run, "wall_s": run.wall_s, "load_average_at_end": run.load,
                "cores": os.cpu_count(), "executor": "this call"}
    load = last["load_average_at_end"]
    lines = [f"- last call that ran cases: {last['cases_run']} cases in {last['wall_s']:.1f} s "
             f"wall ({last['executor']}); load average at its end {load[0]:.1f} / "
             f"{load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min) on {last['cores']} cores (other "
             f"work on the machine slows the cases)"]
    if len(rows):
        lines.append(f"- per case (worker wall time, model building included): mean "
                     f"{rows['wall_s'].mean():.2f} s, max {rows['wall_s'].max():.2f} s; "
                     f"sum {rows['wall_s'].sum():.0f} s")
    sp = out / "speedup.json"
    if sp.exists():
        t = json.loads(sp.read_text())
        n = t["workers"]
        lines.append(f"- speed-up (`--compare-workers`), {t['cases']} cases spread over the "
                     f"campaign: {t['wall_s_1']:.1f} s with 1 worker, {t[f'wall_s_{n}']:.1f} s "
                     f"with {n} workers: {t['speedup']:.2f}x (load average before: "
                     f"{t.get('load_before', [float('nan')])[0]:.1f})")
    return lines


def _analysis_one(rows: pd.DataFrame, loop: tuple) -> list[str]:
    counts = rows[rows["baseline"] == "paper"]["fault_class"].value_counts()
    lines = ["Classes of the `paper` cases: " + ", ".join(
        f"{c} {int(counts.get(c, 0))}" for c in CLASSES) + ".", ""]
    harmless = rows[(rows["fault_class"] == "harmless") & (rows["baseline"] == "paper")]
    quiet = int((~harmless["detected"].fillna(False).astype(bool)).sum())
    lines.append(f"Harmless faults (stuck near the speed the rotor had anyway): {len(harmless)}; "
                 f"{quiet} of them not detected -- not detected, not needed, not a miss.")
    dis = disagreements(rows, *loop)
    rec = dis[dis["fault_class"] == "recoverable"]
    lines += ["", f"**Recoverable (and not harmless) cases where the paper's FTC fails to "
                  f"isolate the right rotor or does not keep control: {len(rec)}**; unknown "
                  f"cause: {sum(str(c).endswith('unknown') for c in dis.get('cause', []))}.", ""]
    if len(dis):
        cols = ["hash", "rotor", "alpha", "t_fault", "fault_class", "cause"]
        lines.append(_table(dis[cols]))
    return lines


def _analysis(rows: pd.DataFrame, loop: tuple) -> list[str]:
    """Classes and disagreements, per plant (one block per plant when there are several)."""
    names = list(dict.fromkeys(sorted(plants(rows), key=lambda p: p != PAPER_PLANT)))
    if len(names) <= 1:
        return _analysis_one(rows, loop)
    lines: list[str] = []
    for p in names:
        lines += [f"### Plant {plant_title(p)}", "", *_analysis_one(rows[plants(rows) == p], loop),
                  ""]
    return lines


VARIED = ("variant", "trajectory")
"""Named axes whose values the report compares (``case.<axis>`` columns of the rows)."""

MATCH = ("rotor", "alpha", "t_fault", "baseline")
"""Columns that name a case apart from its axis labels: a case is matched on these and on
every ``case.<axis>`` label but the compared one (named and dotted-key axes alike)."""


def _case_keys(df: pd.DataFrame, col: str) -> tuple[pd.DataFrame, list[str]]:
    """``df`` with its matching keys made comparable (a missing label is "-") and their
    names: :data:`MATCH` and every ``case.*`` column but ``col``."""
    keys = [c for c in MATCH if c in df]
    same = {f"case.{a}" for a in ("rotor", "alpha", "fault_time", "baseline")}  # as MATCH's
    keys += [c for c in df.columns if c.startswith("case.") and c != col and c not in same]
    fixed = {k: df[k].astype(object).where(df[k].notna(), "-") for k in keys}
    return df.assign(**fixed), keys


def per_value(rows: pd.DataFrame, axis: str) -> pd.DataFrame | None:
    """Verdict counts per value of the named axis ``axis``, and the cases whose verdict
    differs from the first value's on the same case otherwise (None without the axis)."""
    col = f"case.{axis}"
    if col not in rows or rows[col].isna().all():
        return None
    df, keys = _case_keys(rows.assign(_verdict=verdicts(rows).fillna("-")), col)
    values = list(dict.fromkeys(df.sort_values("index")[col].dropna()))
    ref = df[df[col] == values[0]].set_index(keys)["_verdict"]
    out = []
    for v in values:
        sub = df[df[col] == v]
        line = {axis: v, "cases": len(sub)}
        for verdict_name in (LOST, BEYOND, UNSETTLED, KEPT):
            line[verdict_name] = int((sub["_verdict"] == verdict_name).sum())
        mine = sub.set_index(keys)["_verdict"]
        both = mine.index.intersection(ref.index)
        line[f"verdict differs from {values[0]}"] = int((mine.loc[both] != ref.loc[both]).sum())
        line["matched"] = len(both)
        out.append(line)
    return pd.DataFrame(out)


SHORT = {LOST: "L", BEYOND: "B", UNSETTLED: "U", KEPT: "K"}
"""The one-letter verdicts of :func:`per_case` (a crashed row has none: "-")."""

CLASS_SHORT = {"harmless": "h", "recoverable": "r", "beyond range": "b", "unrecoverable": "u"}
"""The one-letter analysis classes of :func:`per_case`, beside each verdict."""

PER_CASE_MAX = 60
"""Most cases (rows of the table) for which :func:`per_case` lists the verdicts one by one."""


def per_case(rows: pd.DataFrame, axis: str) -> pd.DataFrame | None:
    """The verdict of each case per value of the named axis ``axis``, one letter each
    (:data:`SHORT`), with the analysis class of the first value's case where the rows have
    classes; None without the axis or with more than :data:`PER_CASE_MAX` cases."""
    col = f"case.{axis}"
    if col not in rows or rows[col].isna().all():
        return None
    cell = verdicts(rows).map(lambda v: SHORT.get(v, "-"))
    if "fault_class" in rows:  # the class per cell: a coefficient can move a case's class
        cell = cell + rows["fault_class"].map(lambda c: f" ({CLASS_SHORT[c]})"
                                               if c in CLASS_SHORT else "")
    df, keys = _case_keys(rows.assign(_v=cell), col)
    keys = [k for k in keys if df[k].nunique() > 1]
    if not keys or df.groupby(keys).ngroups > PER_CASE_MAX:
        return None
    if df.duplicated([*keys, col]).any():  # two rows of one cell: not a table of cases
        return None
    values = list(dict.fromkeys(df.sort_values("index")[col].dropna()))
    table = df.pivot(index=keys, columns=col, values="_v").reindex(columns=values).fillna("")
    if len(values) > max(len(table), 12):  # many values, few cases: one line per value
        table = table.T
        table.columns = [" ".join(map(str, c)) if isinstance(c, tuple) else str(c)
                         for c in table.columns]
        return table.rename_axis(col[len("case."):]).reset_index()
    table.columns = [str(c) for c in table.columns]
    return table.reset_index()


def _per_value_lines(rows: pd.DataFrame) -> list[str]:
    lines: list[str] = []
    for axis in VARIED:
        table = per_value(rows, axis)
        if table is not None:
            lines += [f"## Verdicts per {axis}", "", f"Each case is matched with the case of "
                      f"the first {axis} ({table[axis].iloc[0]}) that differs from it in the "
                      f"{axis} only.", "", _table(table), ""]
        cases = per_case(rows, axis)
        if cases is not None:
            lines += ["Per case: L loss of control, B beyond the sensor's range, U unsettled, "
                      "K control kept; in brackets the analysis' class of that case (h harmless, "
                      "r recoverable, b beyond range, u unrecoverable).", "",
                      _table(cases), ""]
    return lines


def render(campaign, run, rows: pd.DataFrame, analysed: bool, loop: tuple, figs, out,
           extra: list[str] | None = None) -> str:
    """The text of ``report.md``."""
    parts = [f"# Campaign {campaign.name}", "", campaign.description, "",
             f"Source: `{campaign.source}`; {len(rows)} of {run.n_cases} cases have a row; "
             f"{run.n_crashed} crashed. Rows: `rows.jsonl` (also `results.csv`); columns and "
             "the definition of loss of control: docs/campaign.md.", ""]
    if len(rows) and "t_fault" in rows:
        parts += ["## Headline verdicts", "", *_headline_lines(rows), ""]
        parts += _per_value_lines(rows)
    parts += ["## Outcomes per baseline", "", _table(_outcomes(rows)), "",
              "## Time", "", *_timing(run, Path(out)), "", "## Simulation against analysis", ""]
    if analysed:
        parts += _analysis(rows, loop)
    else:
        parts.append("The feasibility analysis (quadftc_pyomo/studies/feasibility.py) is not "
                     "available yet: no boundary, classes or disagreements.")
    parts += ["", *(extra or []), "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figs]
    return "\n".join(parts) + "\n"
