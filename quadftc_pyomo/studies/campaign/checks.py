"""Re-runs that check a campaign's verdicts: the settle tolerance halved, the plant step halved.

A verdict must not hang on the settle rule or on the integration:

* **tolerance halved**: a sample of rows (the worst-spin rows, the rows nearest the
  analytic feasibility boundary, :mod:`.analysis`, and rows at a verdict or class edge in
  alpha, each per plant) re-run with ``settle.tol / 2`` must keep their verdict;
* **step halved**: the worst-spin rows (per plant) re-run at twice the plant rate
  (``rates.plant_hz``) must keep their verdict and their tracking RMS after the fault
  within :data:`RMS_TOL`.

Run (after the campaign)::

    python -m quadftc_pyomo.studies.campaign.checks campaigns/stuck_grid.yaml \\
        --out results/campaigns/stuck_grid [--spin 3] [--boundary 2] [--edges 6]

It prints one line per re-run and exits 1 if a verdict changed or an RMS moved by more
than :data:`RMS_TOL` (2 on bad input).
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
from dataclasses import dataclass

import pandas as pd

RMS_TOL = 0.01
"""Largest relative change of ``rms_after_fault_m`` at half the plant step."""


@dataclass(frozen=True)
class Recheck:
    """One re-run against its stored row."""

    hash: str
    what: str  # "half tol" or "half step"
    describe: str
    verdict: str | None
    verdict_again: str | None
    rms: float | None
    rms_again: float | None

    @property
    def rms_change(self) -> float | None:
        """Relative change of the RMS after the fault (None when either is missing)."""
        if self.rms is None or self.rms_again is None or not self.rms:
            return None
        return abs(self.rms_again - self.rms) / abs(self.rms)

    @property
    def ok(self) -> bool:
        """Same verdict, and (step halved) the RMS within :data:`RMS_TOL`."""
        if self.verdict != self.verdict_again:
            return False
        if self.what == "half step":
            ch = self.rms_change
            return ch is not None and ch <= RMS_TOL
        return True

    def line(self) -> str:
        ch = self.rms_change
        rms = "" if ch is None else f"; RMS {self.rms:.4g} -> {self.rms_again:.4g} m " \
                                    f"({100 * ch:.2f} %)"
        return (f"{'ok ' if self.ok else 'BAD'} {self.what}: {self.describe}: "
                f"{self.verdict} -> {self.verdict_again}{rms}")


def _num(v) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def worst_spin(rows: pd.DataFrame, n: int) -> list[str]:
    """Hashes of the ``n`` rows with the largest settled (else largest) yaw rate."""
    if not len(rows) or n <= 0:
        return []
    spin = rows.get("yaw_rate_settled_rad_s")
    spin = (spin.abs() if spin is not None else pd.Series(float("nan"), index=rows.index))
    spin = spin.fillna(rows["max_yaw_rate_rad_s"].abs())
    ok = rows["outcome"] != "error"
    return rows[ok].assign(_s=spin[ok]).sort_values("_s", ascending=False)["hash"].head(n).tolist()


def boundary(rows: pd.DataFrame, n: int) -> list[str]:
    """Hashes of the ``n`` rows whose alpha lies nearest an end of its feasible range."""
    if "alpha_lo" not in rows or n <= 0:
        return []
    df = rows.dropna(subset=["alpha_lo", "alpha_hi", "alpha_true"])
    df = df[df["outcome"] != "error"]
    if not len(df):
        return []
    a = df["alpha_true"].astype(float)
    gap = pd.concat([(a - df["alpha_lo"]).abs(), (a - df["alpha_hi"]).abs()], axis=1).min(axis=1)
    return df.assign(_g=gap).sort_values("_g")["hash"].head(n).tolist()


EDGE_KEYS = ("case.plant", "rotor", "t_fault", "baseline")
"""A row's neighbours in alpha share these (those the rows have)."""


def edges(rows: pd.DataFrame, n: int) -> list[str]:
    """Hashes of ``n`` rows at a verdict edge: rows whose neighbour in alpha (the next or
    previous stuck value of the same plant, rotor, fault time and baseline) has another
    verdict, or whose analysis class differs from a neighbour's; spread evenly over them
    in (plant, fault time, baseline, rotor, alpha) order."""
    if n <= 0 or not len(rows) or "verdict" not in rows:
        return []
    keys = [k for k in EDGE_KEYS if k in rows]
    df = rows[rows["outcome"] != "error"].sort_values([*keys, "alpha"])
    cols = ["verdict"] + (["fault_class"] if "fault_class" in df else [])
    edge = pd.Series(False, index=df.index)
    for _, g in df.groupby(keys, sort=False) if keys else [(None, df)]:
        v = g[cols].astype(str)
        prev = (v != v.shift(1)).any(axis=1) & v.shift(1).notna().all(axis=1)
        nxt = (v != v.shift(-1)).any(axis=1) & v.shift(-1).notna().all(axis=1)
        edge.loc[g.index] = (prev | nxt).to_numpy()
    at = df[edge]
    if len(at) <= n:
        return at["hash"].tolist()
    pick = sorted({round(i * (len(at) - 1) / (n - 1)) for i in range(n)}) if n > 1 else [0]
    return at["hash"].iloc[pick].tolist()


def _per_plant(rows: pd.DataFrame, pick, n: int) -> list[str]:
    """``pick(rows, n)`` within each plant (``case.plant``), so every plant is sampled."""
    if "case.plant" not in rows or rows["case.plant"].isna().all():
        return pick(rows, n)
    return [h for _, g in rows.groupby("case.plant", sort=True) for h in pick(g, n)]


def halved(scenario: dict, what: str) -> dict:
    """The scenario with its settle tolerance (``half tol``) or plant step (``half step``)
    halved."""
    sc = copy.deepcopy(scenario)
    if what == "half tol":
        sc["settle"]["tol"] = float(sc["settle"]["tol"]) / 2.0
    else:
        sc["rates"]["plant_hz"] = 2.0 * float(sc["rates"]["plant_hz"])
    return sc


def recheck(rows: pd.DataFrame, scenarios: dict[str, dict], spin: int = 4,
            near: int = 4, edge: int = 0) -> list[Recheck]:  # fmt: skip
    """Re-run the sample: tolerance halved on the worst-spin, feasibility-boundary and
    verdict-edge rows, step halved on the worst-spin rows; each pick made per plant."""
    from .worker import run_case

    by_hash = rows.set_index("hash")
    spun = _per_plant(rows, worst_spin, spin)
    sample = list(dict.fromkeys(spun + _per_plant(rows, boundary, near)
                                + _per_plant(rows, edges, edge)))
    jobs = [(h, "half tol") for h in sample] + [(h, "half step") for h in spun]
    out = []
    for h, what in jobs:
        r = by_hash.loc[h]
        again = run_case(halved(scenarios[h], what), source=f"<{what} of case {h}>")
        desc = ", ".join(f"{k[5:]}={r[k]}" for k in by_hash.columns if k.startswith("case."))
        out.append(Recheck(h, what, desc or h, r.get("verdict"), again.get("verdict"),
                           _num(r.get("rms_after_fault_m")),
                           _num(again.get("rms_after_fault_m"))))  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    """The command of the module docstring."""
    from ...errors import UserError
    from .analysis import classify
    from .cases import expand
    from .spec import load_campaign
    from .store import read_rows

    p = argparse.ArgumentParser(prog="python -m quadftc_pyomo.studies.campaign.checks",
                                description=__doc__.splitlines()[0])
    p.add_argument("campaign")
    p.add_argument("--out", required=True, help="the campaign folder (its rows.jsonl)")
    p.add_argument("--spin", type=int, default=3, help="worst-spin rows per plant (default 3)")
    p.add_argument("--boundary", type=int, default=2, help="rows nearest the feasibility "
                                                           "boundary, per plant (default 2)")
    p.add_argument("--edges", type=int, default=6, help="rows at a verdict or class edge in "
                                                        "alpha, per plant (default 6)")
    a = p.parse_args(argv)
    try:
        campaign = load_campaign(a.campaign)
        cases = expand(campaign)
        if campaign.settle is None:
            raise UserError(f"{a.campaign}: settle: the campaign has no settle rule to check")
        rows = read_rows(a.out)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    scenarios = {c.hash: c.scenario for c in cases}
    rows = rows[rows["hash"].isin(scenarios)]
    if not len(rows):
        print(f"error: {a.out}: no rows of this campaign", file=sys.stderr)
        return 2
    classes = classify(rows, scenarios)
    if classes is not None:
        rows = rows.merge(classes, on="hash", how="left")
    results = recheck(rows, scenarios, a.spin, a.boundary, a.edges)
    for r in results:
        print(r.line())
    bad = sum(not r.ok for r in results)
    print(f"{len(results) - bad} of {len(results)} re-runs agree")
    return 1 if bad else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
