"""Shares of the family and "holds when" conditions, from the campaign rows.

Reads ``results/sweeps/claims_family/rows.jsonl`` and
``results/sweeps/claims_choices/rows.jsonl`` (written by ``make sweeps``) and
writes ``holds.json`` (read by ``make reproduce`` into ``results/claims.md``),
``holds.md`` and ``detection_delay.png`` beside them. Every number comes from
the rows; the tests of a claim are those of :func:`.choices.row_claims`.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..family import parse_label
from .choices import BETAS, COST_READINGS, DEFAULTS, FDI_HZ, Q_DTAU, row_claims

CLAIM_IDS = ("C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8")
HOLDS_FILE = "holds.json"


def read_rows(folder: Path) -> pd.DataFrame:
    """One campaign's rows, the last row of each case, with the family member's
    a_lat, heading and vertical as columns.

    A case is named by its axis labels (``case.*``), not by its hash, and the
    newest row of a case is the one read (a store may hold a case twice when a
    change of what it computes reran it).
    """
    df = pd.read_json(folder / "rows.jsonl", lines=True)
    keys = [c for c in df.columns if c.startswith("case.")]
    df = df.drop_duplicates(subset=keys, keep="last").sort_values("index")
    df = df.reset_index(drop=True)
    members = [parse_label(x) for x in df["case.trajectory"]]
    df["a_lat"] = [m.a_lat for m in members]
    df["heading"] = [m.heading_deg for m in members]
    df["vertical"] = [m.vertical for m in members]
    return df


def with_claims(df: pd.DataFrame, alpha_tol: float, rms_target: float) -> pd.DataFrame:
    """``df`` with one boolean column per claim id."""
    rows = [row_claims(r, alpha_tol, rms_target) for r in df.to_dict("records")]
    return pd.concat([df.reset_index(drop=True), pd.DataFrame(rows, columns=CLAIM_IDS)], axis=1)


def condition(values: list, holds: list[bool], name: str, unit: str = "") -> str:
    """Where a claim holds along one sorted axis, as a short text ("a_lat >= 0.4 m/s^2")."""
    ok = [v for v, h in zip(values, holds, strict=True) if h]
    if not ok:
        return "never"
    if len(ok) == len(values):
        return "always"
    k = values.index(ok[0])
    if ok == values[k:]:
        return f"{name} >= {ok[0]:g}{unit}"
    if ok == values[:len(ok)]:
        return f"{name} <= {ok[-1]:g}{unit}"
    return f"{name} in {_fmt_list(ok)}{unit}"


def _fmt_list(values) -> str:
    return "{" + ", ".join(f"{v:g}" for v in values) + "}"


def family_summary(fam: pd.DataFrame) -> dict:
    """Shares over the family and, per claim, the a_lat condition per heading."""
    out = {"n": len(fam), "alpha1_min": float(fam["alpha_true"].min()),
           "alpha1_max": float(fam["alpha_true"].max()), "shares": {}, "by_heading": {}}
    a_all = sorted(set(fam["a_lat"]))
    for c in CLAIM_IDS:
        out["shares"][c] = [int(fam[c].sum()), len(fam)]
        by: dict[str, list[float]] = {}
        for h in sorted(set(fam.loc[fam["a_lat"] > 0, "heading"])):
            sub = fam[(fam["heading"] == h) | (fam["a_lat"] == 0)]
            holds = [bool(sub.loc[sub["a_lat"] == a, c].all()) for a in a_all]
            by.setdefault(condition(a_all, holds, "a_lat", " m/s^2"), []).append(h)
        out["by_heading"][c] = {k: v for k, v in by.items()}
    return out


def choices_summary(ch: pd.DataFrame) -> dict:
    """Per claim and axis, where it holds with the other choices at today's values."""
    axes = {"a_lat": ("a_lat", sorted(set(ch["a_lat"])), " m/s^2"),
            "beta": ("fdi.beta", list(BETAS), ""),
            "Q_dtau": ("case.variant", sorted(Q_DTAU, key=Q_DTAU.get), ""),
            "fdi_hz": ("rates.fdi_hz", sorted(FDI_HZ), " Hz")}
    today = {"a_lat": 0.0, "fdi.beta": DEFAULTS["beta"], "case.variant": DEFAULTS["q_dtau"],
             "rates.fdi_hz": DEFAULTS["fdi_hz"]}
    ch = ch.assign(**{"fdi.beta": ch["case.fdi.beta"].astype(float),
                      "rates.fdi_hz": ch["case.rates.fdi_hz"].astype(float)})
    out = {"n": len(ch), "shares": {}, "when": {}}
    for c in CLAIM_IDS:
        out["shares"][c] = [int(ch[c].sum()), len(ch)]
        when = {}
        for name, (col, values, unit) in axes.items():
            others = [k for k in today if k != col]
            sub = ch[(ch[others] == pd.Series({k: today[k] for k in others})).all(axis=1)]
            holds = [bool(sub.loc[sub[col] == v, c].all()) and bool((sub[col] == v).any())
                     for v in values]
            shown = [Q_DTAU[v] for v in values] if name == "Q_dtau" else values
            when[name] = condition(shown, holds, name, unit)
        out["when"][c] = when
    return out


def cost_summary(cost: pd.DataFrame) -> dict:
    """Per claim, where it holds over the two cost readings of D4 on today's flight, and
    over a_lat with each reading."""
    out: dict = {"n": len(cost), "when": {}, "a_lat": {}}
    today = cost[cost["a_lat"] == 0.0]
    a_all = sorted(set(cost["a_lat"]))
    for c in CLAIM_IDS:
        holds = [bool(today.loc[today["case.controller.cost_reading"] == r, c].all())
                 and bool((today["case.controller.cost_reading"] == r).any())
                 for r in COST_READINGS]
        ok = [r for r, h in zip(COST_READINGS, holds, strict=True) if h]
        out["when"][c] = ("always" if len(ok) == len(COST_READINGS) else
                          "never" if not ok else f"cost_reading {'/'.join(ok)}")
        out["a_lat"][c] = {r: condition(a_all, [bool(cost.loc[(cost["a_lat"] == a) & (
            cost["case.controller.cost_reading"] == r), c].all()) for a in a_all], "a_lat",
            " m/s^2") for r in COST_READINGS}
    return out


def summarise(fam: pd.DataFrame, ch: pd.DataFrame, alpha_tol: float, rms_target: float,
              cost: pd.DataFrame | None = None) -> dict:  # fmt: skip
    """The summaries from the rows of the campaigns (``cost``: the D4 readings, optional)."""
    fam = with_claims(fam, alpha_tol, rms_target)
    ch = with_claims(ch, alpha_tol, rms_target)
    frames = [fam, ch]
    out = {"family": family_summary(fam), "choices": choices_summary(ch)}
    if cost is not None and len(cost):
        cost = with_claims(cost, alpha_tol, rms_target)
        frames.append(cost)
        out["cost"] = cost_summary(cost)
        for c, cond in out["cost"]["when"].items():
            out["choices"]["when"][c]["cost_reading"] = cond
    out["errors"] = int(sum((f["outcome"] == "error").sum() for f in frames))
    return out


def write_holds(folder: Path) -> dict:
    """Write ``holds.json``, ``holds.md`` and ``detection_delay.png`` into ``folder``."""
    from ...atomic import atomic_write_text
    from ..claims.targets import ALPHA_TOL, RMS_TARGET_M
    from .choices import case_counts
    from .figure import delay_figure
    from .report import holds_markdown

    fam = read_rows(folder / "claims_family")
    ch = read_rows(folder / "claims_choices")
    cost_dir = folder / "claims_cost"
    cost = read_rows(cost_dir) if (cost_dir / "rows.jsonl").exists() else None
    missing = sum(case_counts().values()) - len(fam) - len(ch) - (0 if cost is None else len(cost))
    s = summarise(fam, ch, ALPHA_TOL, RMS_TARGET_M, cost)
    s["missing"] = missing
    atomic_write_text(folder / HOLDS_FILE, json.dumps(s, indent=1, sort_keys=True) + "\n")
    atomic_write_text(folder / "holds.md", holds_markdown(s))
    delay_figure(fam, ch, folder / "detection_delay.png")
    return s


def load_holds(folder: Path) -> dict | None:
    """The committed ``holds.json``, or None when ``make sweeps`` has not run."""
    p = Path(folder) / HOLDS_FILE
    return json.loads(p.read_text()) if p.exists() else None
