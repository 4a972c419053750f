"""Scoring a new fault controller against the paper's scheme.

``python -m quadftc_pyomo.studies.thrust_dir [--set NAME CAMPAIGN STORE]... [--new NAME]``
(docs/thrust_direction_eval.md) reads campaign stores, matches their cases across
stores by (plant, trajectory, rotor, alpha, t_fault) (and the second event's, if any),
and computes, per set of cases and per plant, over the cases the analysis calls
flyable (:func:`flyable`):

* of the cases the reference (``paper``) does not keep (verdict not ``control kept``),
  the share the new controller keeps (target >= :data:`SHARE_TARGET`);
* the cases the reference keeps and the new one does not (target 0);
* where both keep control, ``rms_after_fault_m`` new minus reference, max and median
  (target max <= :data:`RMS_TARGET_M`);
* the cases where the new one has more FDI events than the reference (target 0):
  ``n_detections`` when the rows carry it, and ``unisolated`` (samples with the
  residual over the threshold and no isolation);

each over all the flyable cases, those within the gyro's range and those beyond it
(:func:`beyond`). It writes ``results/thrust_dir.md`` and ``results/thrust_dir.png``:
the verdict heatmaps of the baselines side by side on the realistic plant, and one flight
that the reference loses and the new one keeps, re-run from its store, with the thrust
direction against its reference (:func:`thrust_direction`).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import REPO_ROOT, atomic_savefig, atomic_write_text
from ..errors import UserError
from ..loop.settle import BEYOND, KEPT, LOST, UNSETTLED

REFERENCE = "paper"
"""The baseline the new controller is scored against."""

NEW = "thrust_dir"
"""The baseline scored (registered in control/registry.py CONTROLLERS)."""

PANELS = ("paper", "thrust_dir", "oracle", "thrust_dir_oracle", "no_ftc")
"""The baselines of the heatmaps, left to right: each scheme, then its oracle variant."""

NOT_FLYABLE = ("harmless", "unrecoverable")
"""Classes of :func:`quadftc_pyomo.studies.campaign.analysis.classify` that are not scored:
a harmless fault needs no controller, an unrecoverable one has no answer. Any other class
(``recoverable``, or a class such as "beyond range" that splits it) is flyable."""

SHARE_TARGET = 0.8
"""Share of the reference's lost flyable cases the new controller must keep."""

RMS_TARGET_M = 0.01
"""[m] largest RMS after the fault above the reference's where both keep control."""

KEY = ("plant", "trajectory", "rotor", "alpha", "t_fault", "rotor2", "alpha2", "t_fault2")
"""What makes two rows of different baselines (and stores) the same case."""

EVENTS = (("n_detections", "detections"), ("unisolated", "unisolated samples"))
"""(row column, label) of the FDI event counts compared: more than the reference's on the
same case is an extra event."""

PLANT_ORDER = ("realistic", "paper")
"""The realistic preset first: the issue's targets are on it (the paper's plant: no target)."""

SETS = (("grid", "campaigns/stuck_grid_plants.yaml", "results/campaigns/stuck_grid_plants"),
        ("grid", "campaigns/thrust_dir_grid.yaml", "results/campaigns/thrust_dir_grid"),
        ("held-out", "campaigns/thrust_dir_heldout.yaml", "results/campaigns/thrust_dir_heldout"),
        ("held-out", "campaigns/thrust_dir_heldout_family.yaml",
         "results/campaigns/thrust_dir_heldout_family"))  # fmt: skip
"""The default (set, campaign file, store) triples, relative to the repository."""

VERDICT_CODES = {KEPT: 0, UNSETTLED: 1, BEYOND: 2, LOST: 3}
"""Verdict -> colour index of the heatmaps (no row: grey)."""

VERDICT_COLOURS = ("#2ca02c", "#f2c744", "#ff7f0e", "#d62728")


# ------------------------------------------------------------------ reading the stores
def _label(v) -> str:
    """A key value as text: numbers to 9 significant digits (0.15000000000000002 is 0.15),
    a missing value as ''."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        return f"{float(v):.9g}"
    return str(v)


def case_keys(rows: pd.DataFrame) -> pd.Series:
    """The matching key (:data:`KEY`) of each row, as a tuple of labels.

    The plant is ``case.plant`` (the paper's without that axis, as the campaign report),
    the trajectory the ``case.trajectory`` label when the campaign has that axis, else
    the trajectory's kind.
    """
    from .campaign.report import plants

    plant = plants(rows)
    traj = rows["trajectory"] if "trajectory" in rows else pd.Series("", index=rows.index)
    if "case.trajectory" in rows:
        traj = rows["case.trajectory"].where(rows["case.trajectory"].notna(), traj)
    cols = {"plant": plant, "trajectory": traj}
    parts = [cols[k] if k in cols else rows.get(k, pd.Series(None, index=rows.index))
             for k in KEY]  # fmt: skip
    return pd.Series([tuple(_label(v) for v in vals) for vals in zip(*parts, strict=True)],
                     index=rows.index, dtype=object)


def _check_store(store: Path, campaign: str) -> None:
    """UserError (one line) unless ``store`` is a folder holding ``rows.jsonl``."""
    if not (store / "rows.jsonl").is_file():
        what = "does not exist" if not store.exists() else "holds no rows.jsonl"
        raise UserError(f"{store}: {what}: not a campaign store; run its campaign first "
                        f"(python -m quadftc_pyomo campaign {campaign} --out {store})")


def _classes(rows: pd.DataFrame, campaign) -> pd.DataFrame:
    """``fault_class``, ``alpha_lo``, ``alpha_hi`` per row, computed once per case key
    (the class depends on the case, not the baseline)."""
    from .campaign.analysis import classify
    from .campaign.cases import expand

    scenarios = {c.hash: c.scenario for c in expand(campaign)}
    first = rows.drop_duplicates("_key")
    classes = classify(first, scenarios)
    if classes is None:
        return rows
    by_key = first[["hash", "_key"]].merge(classes, on="hash").drop(columns="hash")
    return rows.merge(by_key, on="_key", how="left")


def load_store(set_name: str, campaign_file: str | Path, store: str | Path) -> pd.DataFrame:
    """The valid rows of one store, with ``_set``, ``_source``, ``_plant``, ``_verdict``,
    ``_key`` and (unless the rows carry it) ``fault_class``.

    Raises
    ------
    UserError
        A store that is not a campaign folder, or a bad campaign file (one line).
    """
    from .campaign.spec import load_campaign
    from .campaign.store import read_rows

    store = Path(store)
    _check_store(store, str(campaign_file))
    campaign = load_campaign(campaign_file)
    rows = read_rows(store)
    if not len(rows):
        return rows
    rows = annotate(rows, set_name, str(campaign_file))
    if "fault_class" not in rows:
        rows = _classes(rows, campaign)
    return rows


def annotate(rows: pd.DataFrame, set_name: str, source: str) -> pd.DataFrame:
    """``rows`` with ``_set``, ``_source`` (the campaign file), ``_plant``, ``_verdict``
    (the campaign report's) and ``_key`` (:func:`case_keys`)."""
    from .campaign.report import plants, verdicts

    return rows.assign(_set=set_name, _source=source, _plant=plants(rows),
                       _verdict=verdicts(rows), _key=case_keys(rows))  # fmt: skip


def load_sets(sets) -> pd.DataFrame:
    """The rows of every (set, campaign file, store) triple of ``sets``, concatenated."""
    frames = [load_store(*s) for s in sets]
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


# ------------------------------------------------------------------ matching and scoring
def match(rows: pd.DataFrame) -> pd.DataFrame:
    """One line per (set, case key): per baseline ``b`` the columns ``verdict:b``,
    ``rms:b``, ``hash:b``, ``source:b`` and each event count of :data:`EVENTS`, plus the
    case's ``fault_class`` and key columns.

    Raises
    ------
    UserError
        Two rows of one baseline for the same case in one set (two stores overlap).
    """
    dup = rows.duplicated(["_set", "_key", "baseline"], keep=False)
    if dup.any():
        r = rows[dup].iloc[0]
        raise UserError(f"set {r['_set']}: baseline {r['baseline']} has {int(dup.sum())} rows "
                        f"for the same case(s), e.g. {dict(zip(KEY, r['_key'], strict=True))}; "
                        "each case may come from one store only")
    out = {}
    for (set_name, key), g in rows.groupby(["_set", "_key"], sort=False):
        line = {"set": set_name, "_key": key, **dict(zip(KEY, key, strict=True))}
        cls = g["fault_class"].dropna() if "fault_class" in g else pd.Series(dtype=object)
        line["fault_class"] = cls.iloc[0] if len(cls) else None
        for _, r in g.iterrows():
            b = r["baseline"]
            line[f"verdict:{b}"] = r["_verdict"]
            line[f"rms:{b}"] = r.get("rms_after_fault_m")
            line[f"hash:{b}"] = r["hash"]
            line[f"source:{b}"] = r["_source"]
            for col, _ in EVENTS:
                line[f"{col}:{b}"] = r.get(col)
        out[(set_name, key)] = line
    return pd.DataFrame(list(out.values()))


def flyable(cases: pd.DataFrame, classes: tuple[str, ...] | None = None) -> pd.Series:
    """Whether each case is scored: its class is in ``classes``, or (None) any class but
    :data:`NOT_FLYABLE` (a missing class is not flyable)."""
    cls = cases["fault_class"] if "fault_class" in cases else pd.Series(None, index=cases.index)
    if classes is not None:
        return cls.isin(classes)
    return cls.notna() & ~cls.isin(NOT_FLYABLE)


def beyond(cases: pd.DataFrame, ref: str, new: str) -> pd.Series:
    """Whether each case lies beyond the gyro's range: its class says so ("beyond" in it),
    or the reference's or the new controller's verdict is ``beyond the sensor's range``."""
    cls = cases["fault_class"] if "fault_class" in cases else pd.Series(None, index=cases.index)
    by_class = cls.map(lambda c: isinstance(c, str) and "beyond" in c.lower())
    by_verdict = pd.Series(False, index=cases.index)
    for b in (ref, new):
        if f"verdict:{b}" in cases:
            by_verdict |= cases[f"verdict:{b}"] == BEYOND
    return by_class.astype(bool) | by_verdict


def _col(cases: pd.DataFrame, name: str) -> pd.Series:
    return cases[name] if name in cases else pd.Series(None, index=cases.index, dtype=object)


def figures(cases: pd.DataFrame, ref: str = REFERENCE, new: str = NEW) -> dict:
    """The scores of ``new`` against ``ref`` over ``cases`` (lines of :func:`match`).

    Returns
    -------
    dict
        ``cases`` (both verdicts present), ``missing`` (a verdict absent: no row, or a
        crash), ``ref_lost``, ``new_keeps``, ``share`` (None without a lost case),
        ``regressions``, ``both_kept``, ``rms_delta_max_m`` / ``rms_delta_median_m``
        (None without a case both keep); beside them, for the cases beyond the sensor's
        range (never control kept, docs/campaign.md): ``ref_loses`` (verdict loss of
        control), ``new_holds`` (of those, ``new`` not lost: control kept or beyond the
        sensor's range, the position within the loss bounds to the settle with the angles
        measured) and ``hold_regressions`` (``ref`` not lost, ``new`` lost); and per event
        column ``more_<col>`` (cases where ``new`` has more) and ``compared_<col>`` (cases
        where both rows have the count).
    """
    v_ref, v_new = _col(cases, f"verdict:{ref}"), _col(cases, f"verdict:{new}")
    both = v_ref.notna() & v_new.notna()
    ref_lost = both & (v_ref != KEPT)
    new_keeps = ref_lost & (v_new == KEPT)
    regress = both & (v_ref == KEPT) & (v_new != KEPT)
    kept = both & (v_ref == KEPT) & (v_new == KEPT)
    holds = v_new.isin((KEPT, BEYOND))  # within the loss bounds to the settle, angles measured
    ref_loses = both & (v_ref == LOST)
    delta = (pd.to_numeric(_col(cases, f"rms:{new}"), errors="coerce")
             - pd.to_numeric(_col(cases, f"rms:{ref}"), errors="coerce"))[kept].dropna()
    out = {"cases": int(both.sum()), "missing": int((~both).sum()),
           "ref_lost": int(ref_lost.sum()), "new_keeps": int(new_keeps.sum()),
           "share": float(new_keeps.sum() / ref_lost.sum()) if ref_lost.any() else None,
           "regressions": int(regress.sum()), "both_kept": int(kept.sum()),
           "ref_loses": int(ref_loses.sum()), "new_holds": int((ref_loses & holds).sum()),
           "hold_regressions": int((both & v_ref.isin((KEPT, BEYOND)) & (v_new == LOST)).sum()),
           "rms_delta_max_m": float(delta.max()) if len(delta) else None,
           "rms_delta_median_m": float(delta.median()) if len(delta) else None}
    for col, _ in EVENTS:
        a = pd.to_numeric(_col(cases, f"{col}:{new}"), errors="coerce")
        b = pd.to_numeric(_col(cases, f"{col}:{ref}"), errors="coerce")
        ok = both & a.notna() & b.notna()
        out[f"compared_{col}"] = int(ok.sum())
        out[f"more_{col}"] = int((ok & (a > b)).sum())
    return out


def _given(v) -> bool:
    """Whether a figure is present (None and NaN, as a DataFrame holds None, are not)."""
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def targets_met(f: dict) -> dict[str, bool | None]:
    """Each target (docs/thrust_direction_eval.md) on the figures ``f``: met, missed, or
    None (no case to judge it on)."""
    events = [f[f"more_{c}"] == 0 for c, _ in EVENTS if f[f"compared_{c}"]]
    rms = f["rms_delta_max_m"]
    return {"share": f["share"] >= SHARE_TARGET if _given(f["share"]) else None,
            "regressions": f["regressions"] == 0 if f["cases"] else None,
            "rms": rms <= RMS_TARGET_M if _given(rms) else None,
            "events": all(events) if events else None}


SUBSETS = ("flyable", "flyable, within range", "flyable, beyond range")


def score(cases: pd.DataFrame, ref: str = REFERENCE, new: str = NEW,
          classes: tuple[str, ...] | None = None) -> pd.DataFrame:  # fmt: skip
    """:func:`figures` per set, plant and subset (:data:`SUBSETS`) of the flyable cases."""
    if not len(cases):
        return pd.DataFrame()
    fly = flyable(cases, classes)
    far = beyond(cases, ref, new)
    out = []
    for set_name in dict.fromkeys(cases["set"]):
        for plant in _plant_order(cases["plant"]):
            here = (cases["set"] == set_name) & (cases["plant"] == plant)
            if not here.any():
                continue
            for subset, mask in zip(SUBSETS, (fly, fly & ~far, fly & far), strict=True):
                out.append({"set": set_name, "plant": plant, "subset": subset,
                            **figures(cases[here & mask], ref, new)})
    return pd.DataFrame(out)


def _plant_order(plants) -> list[str]:
    names = list(dict.fromkeys(plants))
    return [p for p in PLANT_ORDER if p in names] + sorted(set(names) - set(PLANT_ORDER))


# ------------------------------------------------------------------ the flight shown
def pick_flight(cases: pd.DataFrame, ref: str = REFERENCE, new: str = NEW,
                plant: str = "realistic", classes: tuple[str, ...] | None = None):  # fmt: skip
    """The case shown: on ``plant``, flyable, lost by ``ref`` and kept by ``new``; the
    first by (set in the order given, fault time, rotor, alpha). None if there is none."""
    if not len(cases) or f"verdict:{new}" not in cases or f"verdict:{ref}" not in cases:
        return None
    v_ref, v_new = cases[f"verdict:{ref}"], cases[f"verdict:{new}"]
    ok = (flyable(cases, classes) & (cases["plant"] == plant) & v_ref.notna()
          & (v_ref != KEPT) & (v_new == KEPT))  # fmt: skip
    if not ok.any():
        return None
    order = {name: k for k, name in enumerate(dict.fromkeys(cases["set"]))}
    pick = cases[ok].assign(_s=cases["set"].map(order), _t=cases["t_fault"].astype(float),
                            _r=cases["rotor"].astype(float),
                            _a=pd.to_numeric(cases["alpha"], errors="coerce"))
    return pick.sort_values(["_s", "_t", "_r", "_a"], kind="stable").iloc[0]


def rerun(case, baseline: str, out: Path) -> Path:
    """Re-run ``baseline``'s row of ``case`` (a line of :func:`match`) from its campaign
    file into ``out/<baseline>_<hash>/`` (``--rerun HASH`` of the campaign command); an
    existing run folder of that hash is reused. Returns the run folder."""
    from .campaign.command import rerun as campaign_rerun
    from .campaign.spec import load_campaign

    h = case[f"hash:{baseline}"]
    folder = out / f"{baseline}_{h}"
    if not (folder / "log.csv").is_file():
        campaign_rerun(load_campaign(case[f"source:{baseline}"]), h, str(folder))
    if not (folder / "log.csv").is_file():
        raise UserError(f"{folder}: the re-run of case {h} ({baseline}) wrote no log.csv")
    return folder


STATE_COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "wx", "wy", "wz")
"""log.csv columns of the state vector, in its order (physics/state.py)."""


def thrust_direction(log: pd.DataFrame, scenario) -> pd.DataFrame:
    """The thrust direction n = R e_z (2) of each logged step and its reference n_ref.

    log.csv holds no reference for n. ``phi_r``, ``theta_r`` are the FL references held
    since the last position update (10 Hz in the paper's scheme): at the yaw of that
    update, which the spin has left behind. So n_ref is the direction the FL law (17)
    asks for *at that step*: its virtual acceleration at the logged state and reference
    point, inverted (1b)-(2) at the logged yaw psi and limited as in (17)
    (:class:`~quadftc_pyomo.control.position.PositionController` of the run's own
    scenario), then R3(phi, theta, psi) e_z. Columns: ``t``, ``nx``, ``ny``, ``nx_ref``,
    ``ny_ref``, ``error_deg`` (angle between n and n_ref).
    """
    from ..control.position import PositionController
    from ..control.trajectory import make_trajectory
    from ..physics.dynamics import FLOAT, NUMPY, thrust_axis
    from ..physics.params import QuadParams

    vehicle = getattr(scenario, "vehicle", None)
    params = vehicle.params() if vehicle is not None else QuadParams()
    fl = PositionController(params, scenario.controller.position)
    ref = make_trajectory(scenario.trajectory, scenario.duration)
    states = log[list(STATE_COLUMNS)].to_numpy(float)
    n = np.array(thrust_axis(NUMPY, (states[:, 6], states[:, 7], states[:, 8]))).T
    n_ref = np.empty_like(n)
    for i, (t, x) in enumerate(zip(log["t"].to_numpy(float), states, strict=True)):
        cmd = fl(x, ref(float(t)))
        n_ref[i] = thrust_axis(FLOAT, (cmd.phi, cmd.theta, float(x[8])))
    cos = np.clip(np.sum(n * n_ref, axis=1) / (np.linalg.norm(n, axis=1)
                                               * np.linalg.norm(n_ref, axis=1)), -1.0, 1.0)
    return pd.DataFrame({"t": log["t"].to_numpy(float), "nx": n[:, 0], "ny": n[:, 1],
                         "nx_ref": n_ref[:, 0], "ny_ref": n_ref[:, 1],
                         "error_deg": np.degrees(np.arccos(cos))})


def flight_directions(folder: Path) -> pd.DataFrame:
    """:func:`thrust_direction` of a run folder (its ``log.csv`` and ``config.yaml``)."""
    from ..spec.scenario import load_scenario

    return thrust_direction(pd.read_csv(folder / "log.csv"), load_scenario(folder / "config.yaml"))


# ------------------------------------------------------------------ the figure
def verdict_grid(rows: pd.DataFrame) -> tuple[np.ndarray, list, list]:
    """rotor x alpha matrix of verdict codes (:data:`VERDICT_CODES`; NaN: no verdict) of
    one baseline and fault time (the campaign report's grid helper)."""
    from .campaign.report import _grid

    coded = rows.assign(_code=rows["_verdict"].map(VERDICT_CODES))
    return _grid(coded, "_code", 1.0)


def _heatmaps(fig, spec, rows: pd.DataFrame, panels: tuple[str, ...], plant: str) -> None:
    """Verdict per (rotor, alpha), one row per fault time, one column per baseline."""
    import matplotlib
    from matplotlib.colors import ListedColormap

    from .campaign.report import _bracket, _mark_harmless

    cm = ListedColormap(VERDICT_COLOURS).with_extremes(bad="0.85")
    sub_all = rows[rows["_plant"] == plant]
    times = sorted(sub_all["t_fault"].dropna().unique())
    alphas = sorted(sub_all["alpha"].dropna().unique(), key=float)
    rotors = sorted(sub_all["rotor"].dropna().unique())
    for i, t in enumerate(times):
        for j, b in enumerate(panels):
            ax = fig.add_subplot(spec[i, j])
            sub = sub_all[(sub_all["baseline"] == b) & (sub_all["t_fault"] == t)]
            grid = np.full((len(rotors), len(alphas)), np.nan)
            if len(sub):
                g, r_here, a_here = verdict_grid(sub)
                for ri, r in enumerate(r_here):
                    for ai, a in enumerate(a_here):
                        grid[rotors.index(r), alphas.index(a)] = g[ri, ai]
                if "alpha_lo" in sub:
                    _bracket(ax, sub, rotors, alphas)
                    _mark_harmless(ax, sub, rotors, alphas)
            ax.imshow(grid, aspect="auto", cmap=cm, vmin=-0.5, vmax=len(VERDICT_COLOURS) - 0.5,
                      origin="lower", interpolation="nearest")  # fmt: skip
            ax.set_yticks(range(len(rotors)), [f"rotor {int(r)}" for r in rotors], fontsize=6)
            ticks = list(range(0, len(alphas), max(1, len(alphas) // 5)))
            ax.set_xticks(ticks, [f"{float(alphas[k]):.2f}" for k in ticks], fontsize=6)
            ax.set_title(f"{b}{'' if len(sub) else ' (no rows)'}, fault at {t:g} s", fontsize=7)
    handles = [matplotlib.patches.Patch(color=c, label=v)
               for v, c in zip(VERDICT_CODES, VERDICT_COLOURS, strict=True)]
    fig.legend(handles=handles + [matplotlib.patches.Patch(color="0.85", label="no row")],
               loc="upper center", bbox_to_anchor=(0.5, 0.955), fontsize=7, ncol=5)


def _flight_panels(fig, spec, flights: dict[str, pd.DataFrame], t_fault: float) -> None:
    """Per controller: n_x, n_y against n_ref; then the angle between n and n_ref."""
    axes = [fig.add_subplot(spec[0, k]) for k in range(len(flights) + 1)]
    for ax, (name, d) in zip(axes, flights.items(), strict=False):
        after = d[d["t"] >= t_fault - 0.2]
        for comp, colour in (("nx", "C0"), ("ny", "C1")):
            ax.plot(after["t"], after[comp], color=colour, lw=0.9, label=f"{comp} (flown)")
            ax.plot(after["t"], after[f"{comp}_ref"], color=colour, lw=0.9, ls="--",
                    label=f"{comp} reference")
        ax.axvline(t_fault, color="0.5", lw=0.6)
        ax.set(xlabel="t [s]", ylabel="horizontal thrust direction [-]", title=name)
        ax.title.set_fontsize(8)
        ax.legend(fontsize=6)
    ax = axes[-1]
    for name, d in flights.items():
        after = d[d["t"] >= t_fault - 0.2]
        ax.plot(after["t"], after["error_deg"], lw=0.9, label=name)
    ax.axvline(t_fault, color="0.5", lw=0.6)
    ax.set(xlabel="t [s]", ylabel="angle between n and n_ref [deg]", title="thrust-direction error")
    ax.title.set_fontsize(8)
    ax.legend(fontsize=6)


def write_figure(rows: pd.DataFrame, path: Path, flight: dict | None, plant: str = "realistic",
                 panels: tuple[str, ...] = PANELS) -> Path:  # fmt: skip
    """``thrust_dir.png``: the verdict heatmaps of ``panels`` on ``plant`` and, when given,
    the flight (``{"flights": {name: thrust_direction frame}, "t_fault": s, "title": str}``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .campaign.report import grid_rows

    rows = grid_rows(rows)  # a rotor x alpha grid: the family's "hold" events are not cells
    n_times = max(1, rows.loc[rows["_plant"] == plant, "t_fault"].nunique())
    extra = 1 if flight else 0
    fig = plt.figure(figsize=(3.2 * len(panels), 1.9 * n_times + 3.2 * extra + 0.8))
    outer = fig.add_gridspec(1 + extra, 1, height_ratios=[1.9 * n_times] + [3.0] * extra,
                             hspace=0.3)  # fmt: skip
    _heatmaps(fig, outer[0].subgridspec(n_times, len(panels), hspace=0.6, wspace=0.35),
              rows, panels, plant)
    if flight:
        n = len(flight["flights"]) + 1
        _flight_panels(fig, outer[1].subgridspec(1, n, wspace=0.3), flight["flights"],
                       flight["t_fault"])
    fig.suptitle(f"{plant} plant: verdict per rotor and stuck value alpha (blue bracket: the "
                 "range the analysis calls recoverable; ring: harmless)"
                 + (f"\nbottom: {flight['title']}" if flight else ""), fontsize=9, y=0.999)
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)
    return path


# ------------------------------------------------------------------ the page
def _share(k: int, n: int) -> str:
    return f" = {100 * k / n:.0f} %" if n else ""


def _cm(v) -> str:
    return f"{100.0 * v:+.2f}" if _given(v) else "-"


def _mark(ok: bool | None) -> str:
    return {True: "met", False: "**missed**", None: "n/a"}[ok]


def score_table(scores: pd.DataFrame, new: str, ref: str) -> list[str]:
    """The scores as Markdown table lines, one line per set, plant and subset."""
    from .campaign.report import PAPER_PLANT, plant_title

    events = " | ".join(f"more {label} than {ref}" for _, label in EVENTS)
    lines = [f"| set | plant | cases | {ref} not kept | {new} keeps of those | {ref} keeps, "
             f"{new} not | both keep | RMS {new} - {ref} max / median [cm] | {events} | "
             f"{ref} loses control | {new} not lost of those | {ref} not lost, {new} lost | "
             f"no verdict | targets: share / none lost / RMS / events |",
             "|" + " --- |" * (12 + len(EVENTS))]
    for _, s in scores.iterrows():
        t = targets_met(s.to_dict())
        ev = " | ".join(f"{s[f'more_{c}']} of {s[f'compared_{c}']}" if s[f"compared_{c}"]
                        else "no counts" for c, _ in EVENTS)
        share = _share(s["new_keeps"], s["ref_lost"])
        marks = ("no target: " if s["plant"] == PAPER_PLANT else "") + " / ".join(
            _mark(t[k]) for k in ("share", "regressions", "rms", "events"))
        lines.append(
            f"| {s['set']} | {plant_title(s['plant'])}, {s['subset']} | {s['cases']} | "
            f"{s['ref_lost']} | "
            f"{s['new_keeps']}{share} | {s['regressions']} | {s['both_kept']} | "
            f"{_cm(s['rms_delta_max_m'])} / {_cm(s['rms_delta_median_m'])} | {ev} | "
            f"{s['ref_loses']} | {s['new_holds']}{_share(s['new_holds'], s['ref_loses'])} | "
            f"{s['hold_regressions']} | {s['missing']} | {marks} |")
    return lines


def _shown(path) -> str:
    """A path as the page shows it: relative to the repository when inside it."""
    p = Path(path).resolve()
    return p.relative_to(REPO_ROOT).as_posix() if p.is_relative_to(REPO_ROOT) else str(path)


def render(scores: pd.DataFrame, rows: pd.DataFrame, sets, flight_text: list[str],
           figure: str, new: str = NEW, ref: str = REFERENCE, skipped=()) -> str:  # fmt: skip
    """The text of ``results/thrust_dir.md`` (``skipped``: default sets not run yet)."""
    counts = rows.groupby(["_set", "_plant", "baseline"]).size() if len(rows) else {}
    stores = [f"- {s}: `{_shown(c)}` -> `{_shown(d)}`" for s, c, d in sets]
    stores += [f"- {s}: `{_shown(c)}` -> `{_shown(d)}`: **not run yet** (no store)"
               for s, c, d in skipped]
    have = ", ".join(f"{k[0]} / {k[1]} / {k[2]}: {n}" for k, n in
                     (counts.items() if len(rows) else []))
    parts = [
        f"# The {new} fault controller against the paper's scheme", "",
        "Generated by `python -m quadftc_pyomo.studies.thrust_dir` (`make thrust-dir`) from "
        "the campaign stores below; definitions and targets: docs/thrust_direction_eval.md.",
        "", "Stores (set: campaign file -> store):", "", *stores, "",
        f"Rows read (set / plant / baseline: rows): {have or 'none'}.", "",
        "## Scores", "",
        f"Over the cases the analysis calls flyable (studies/campaign/analysis.py classes other "
        f"than {', '.join(NOT_FLYABLE)}), matched across stores by {', '.join(KEY)}. *Not "
        f"kept*: a verdict other than `{KEPT}` (loss of control, beyond the sensor's range, "
        f"unsettled). *Beyond range*: the class says so, or either verdict is `{BEYOND}`. "
        f"Targets (docs/thrust_direction_eval.md; on the realistic plant; the paper's plant "
        f"has none: its spin is unbounded): {new} keeps >= {100 * SHARE_TARGET:.0f} % of what "
        f"{ref} does not keep; "
        f"loses none that {ref} keeps; RMS after the fault at most {100 * RMS_TARGET_M:g} cm "
        f"above {ref}'s where both keep control; no more FDI events on the same case. "
        "*No verdict*: a case without both rows (not run yet, or crashed). The RMS is each "
        "row's `rms_after_fault_m`, from the fault to the end of that case's own run (its "
        "settle time): the two windows of a case may differ (docs/thrust_direction_eval.md).",
        "",
        *(score_table(scores, new, ref) if len(scores) else ["No matched cases yet."]),
        "", "## Figure", "", f"![verdicts and one flight]({figure})", "",
        "## The flight shown", "", *flight_text, ""]
    return "\n".join(parts)


def _events_text(folder: Path) -> str:
    """The FDI events of a run folder's ``summary.json``: detections (time, rotor) and
    unisolated samples (the rows of a store hold no detection count)."""
    import json

    s = json.loads((folder / "summary.json").read_text())
    det = ", ".join(f"{d['t']:.3f} s rotor {d['rotor']}" for d in s["detections"]) or "none"
    return f"{len(s['detections'])} detection(s) ({det}), {s['unisolated']} unisolated samples"


def _flight(cases: pd.DataFrame, out: Path, new: str, ref: str, do_rerun: bool, plant: str,
            classes: tuple[str, ...] | None):  # fmt: skip
    """(figure part, page lines) of the flight shown; reruns both rows of the case."""
    case = pick_flight(cases, ref, new, plant, classes)
    if case is None:
        return None, [f"No flyable case on the {plant} plant that {ref} does not keep and "
                      f"{new} keeps (yet)."]
    what = (f"rotor {case['rotor']} stuck at alpha = {case['alpha']} at {case['t_fault']} s "
            f"({case['set']} set, trajectory {case['trajectory']}, {plant} plant)")
    lines = [f"{what}: {ref} `{case[f'verdict:{ref}']}` (case {case[f'hash:{ref}']} of "
             f"`{_shown(case[f'source:{ref}'])}`), {new} `{case[f'verdict:{new}']}` (case "
             f"{case[f'hash:{new}']} of `{_shown(case[f'source:{new}'])}`)."]
    if not do_rerun:
        return None, lines + ["", "Not re-run (`--no-rerun`)."]
    folders = {b: rerun(case, b, out) for b in (ref, new)}
    flights = {b: flight_directions(f) for b, f in folders.items()}
    t0 = float(case["t_fault"])
    for b, d in flights.items():
        after = d[d["t"] >= t0]
        lines.append(f"- {b}: run folder `{_shown(folders[b])}`; thrust-direction error after the "
                     f"fault: median {after['error_deg'].median():.1f} deg, max "
                     f"{after['error_deg'].max():.1f} deg; {_events_text(folders[b])}")
    lines += ["", "n = R e_z of (2) from log.csv's phi, theta, psi; n_ref: the FL law (17) "
              "at each logged step, inverted at the logged yaw (docs/thrust_direction_eval.md)."]
    return {"flights": flights, "t_fault": t0, "title": what}, lines


def write_page(sets, page: Path, new: str = NEW, ref: str = REFERENCE,
               classes: tuple[str, ...] | None = None, do_rerun: bool = True,
               flight_out: Path | None = None, plant: str = "realistic",
               skipped=()) -> Path:  # fmt: skip
    """Read the stores of ``sets``, score, write ``page`` and its figure (``.png`` beside
    it), atomically; returns the page. ``plant``: the plant of the heatmaps and the flight;
    the flight's run folders go to ``flight_out`` (default ``thrust_dir_flight/`` beside
    the page); ``skipped``: sets listed as not run yet."""
    page = Path(page)
    rows = load_sets(sets)
    cases = match(rows) if len(rows) else pd.DataFrame()
    scores = score(cases, ref, new, classes)
    fig_path = page.with_suffix(".png")
    flight, flight_text = _flight(cases, flight_out or page.parent / "thrust_dir_flight", new,
                                  ref, do_rerun, plant, classes) if len(cases) else (
        None, ["No rows yet."])
    if len(rows):  # the heatmaps of the first set (the grid): one cell per rotor and alpha
        write_figure(rows[rows["_set"] == rows["_set"].iloc[0]], fig_path, flight, plant)
    text = render(scores, rows, sets, flight_text, fig_path.name, new, ref, skipped)
    return atomic_write_text(page, text)


# ------------------------------------------------------------------ the held-out family file
def family_campaign() -> dict:
    """The campaign of the held-out family flights (docs/claims.md): the paper's scenario
    (both fault events) over every member of the family grid of the claims sweeps, on the
    realistic preset, ``paper`` and ``thrust_dir``, windows that settle as in the grid."""
    from .family import trajectory_axis
    from .sweeps.choices import family_grid

    return {
        "name": "thrust_dir_heldout_family",
        "description": "Held-out set: the family of plausible paper flights of docs/claims.md "
                       "(studies/family.py, the claims sweeps' grid) with the paper's two fault "
                       "events, the paper's FTC and the thrust-direction FTC, realistic preset.",
        "base": "../scenarios/alpha_change.yaml",
        "duration_after_fault": 1.5,
        "settle": {"tol": 0.02, "over_s": 1.0, "max_after_fault_s": 8.0},
        "timeout_s": 900,
        "axes": {"plant": {"realistic": {"vehicle.physics": "realistic"}},
                 "controller.solver": ["sqp"],  # both on the new FTC's path (500 Hz)
                 "trajectory": trajectory_axis(family_grid()),
                 "baseline": [REFERENCE, NEW]},  # the pair innermost: a cut store holds pairs
    }


FAMILY_HEADER = """\
# GENERATED by `python -m quadftc_pyomo.studies.thrust_dir --write-family FILE` from
# quadftc_pyomo/studies/family.py (do not edit; tests/test_thrust_dir_eval.py checks it).
# Held-out set of the thrust-direction FTC, RUN ONLY AFTER ITS PARAMETERS ARE FROZEN:
# the family of plausible paper flights of docs/claims.md (42 members) with the paper's two
# fault events (rotor 4 held at 2.5 s, 0.68 at 3 s), paper vs thrust_dir, realistic plant,
# both on the SQP path. 42 trajectories x 2 baselines = 84 cases.
"""


def write_family(path: str | Path) -> Path:
    """Write the family campaign file (:func:`family_campaign`) to ``path``."""
    import yaml

    text = yaml.safe_dump(family_campaign(), sort_keys=False, width=100)
    return atomic_write_text(path, FAMILY_HEADER + text)


# ------------------------------------------------------------------ command line
def default_sets() -> tuple[list[tuple], list[tuple]]:
    """(sets, skipped): the :data:`SETS` whose store exists, and those not run yet (the
    held-out campaigns run only once the controller is frozen). A store named with
    ``--set`` must exist."""
    sets = [(n, str(REPO_ROOT / c), str(REPO_ROOT / d)) for n, c, d in SETS]
    have = [s for s in sets if (Path(s[2]) / "rows.jsonl").is_file()]
    return have, [s for s in sets if s not in have]


def build_parser() -> argparse.ArgumentParser:
    from ..cli import OneLineParser

    p = OneLineParser(prog="python -m quadftc_pyomo.studies.thrust_dir",
                      description="Score a fault controller against the paper's scheme "
                                  "(docs/thrust_direction_eval.md).")
    p.add_argument("--set", nargs=3, action="append", metavar=("NAME", "CAMPAIGN", "STORE"),
                   help="a set of cases: its name, a campaign file and its store folder "
                        "(repeat; default: the grid and held-out stores, "
                        "docs/thrust_direction_eval.md)")
    p.add_argument("--new", default=NEW, help=f"the baseline scored (default {NEW})")
    p.add_argument("--reference", default=REFERENCE,
                   help=f"the baseline it is scored against (default {REFERENCE})")
    p.add_argument("--flyable", default=None, metavar="CLASS,...",
                   help="the fault classes scored (default: all but " + ", ".join(NOT_FLYABLE)
                        + ")")
    p.add_argument("--page", default=str(REPO_ROOT / "results" / "thrust_dir.md"),
                   help="the page to write (its figure: the same name, .png)")
    p.add_argument("--plant", default="realistic",
                   help="the plant of the heatmaps and of the flight shown (default realistic)")
    p.add_argument("--no-rerun", action="store_true",
                   help="do not re-run the flight shown (no flight panel)")
    p.add_argument("--write-family", default=None, metavar="FILE",
                   help="only write the held-out family campaign file and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (2 with one line for a user error)."""
    from ..spec.schema import printable

    args = build_parser().parse_args(argv)
    try:
        if args.write_family:
            print(write_family(args.write_family))
            return 0
        sets, skipped = ([tuple(s) for s in args.set], []) if args.set else default_sets()
        classes = tuple(c.strip() for c in args.flyable.split(",")) if args.flyable else None
        page = write_page(sets, Path(args.page), args.new, args.reference, classes,
                          do_rerun=not args.no_rerun, plant=args.plant, skipped=skipped)
    except UserError as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        return exc.exit_code
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
