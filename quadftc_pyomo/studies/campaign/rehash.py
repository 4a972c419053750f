"""Give the rows of a campaign store the hashes of today's cases, matched by their axis labels.

A row names its case twice: by hash and by the labels of its axes
(``case.*`` columns). When the hash of a resolved scenario changes while the
runs do not (the canonical form of :mod:`.canonical`, taken once for every
store), this rewrites each row's ``hash`` (and ``index``) to those of the case
with the same labels, so a resumed campaign runs nothing it has a row for.
``python -m quadftc_pyomo.studies.campaign.rehash`` does it for the stores
committed under ``results/``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ...atomic import REPO_ROOT, atomic_write_text
from .cases import Case, expand
from .spec import Campaign, load_campaign
from .store import CRC, REJECTED, ROWS, encode_row


def label_key(labels: dict) -> str:
    """A case's axis labels as one comparable text."""
    return json.dumps(labels, sort_keys=True)


def row_labels(row: dict) -> dict:
    """The axis labels of a stored row (its ``case.*`` columns)."""
    return {k[len("case."):]: v for k, v in row.items() if k.startswith("case.")}


def rehash_store(folder: Path, cases: list[Case]) -> tuple[int, int, int]:
    """Rewrite ``folder``/rows.jsonl with the hash and index of the case of each row's labels.

    A row with a ``crc32`` gets its checksum anew (:func:`.store.encode_row`). Where
    several rows carry the labels of one case (generations of the same case, once under
    different hashes), the last is kept and the earlier ones are moved, whole, to
    ``rows.rejected.jsonl`` with their line numbers: nothing is deleted.

    Returns
    -------
    tuple of int
        (rows changed, rows whose labels match no case (left as they were), rows moved
        aside as superseded).
    """
    by_labels = {label_key(c.key): c for c in cases}
    path = folder / ROWS
    rows, changed, unmatched = [], 0, 0
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        row = json.loads(line)
        case = by_labels.get(label_key(row_labels(row)))
        if case is None:
            unmatched += 1
        elif (row.get("hash"), row.get("index")) != (case.hash, case.index):
            row = {**row, "hash": case.hash, "index": case.index}  # key order kept
            if CRC in row:
                row = json.loads(encode_row(row))
            changed += 1
        rows.append((n, line, row))
    last = {r["hash"]: n for n, _, r in rows}
    kept = [json.dumps(r, allow_nan=False) for n, _, r in rows if last[r["hash"]] == n]
    moved = [{"line": n, "reason": "superseded by a later row of the same case (rehash)",
              "text": line, "file": ROWS} for n, line, r in rows if last[r["hash"]] != n]
    if moved:
        with open(folder / REJECTED, "a", encoding="utf-8") as fh:
            fh.write("".join(json.dumps(e) + "\n" for e in moved))
    atomic_write_text(path, "\n".join(kept) + "\n")
    return changed, unmatched, len(moved)


def committed_stores(root: Path = REPO_ROOT) -> list[tuple[Path, Campaign]]:
    """The campaign stores committed under ``results/``, each with its campaign."""
    from ..sweeps.choices import base_scenario, choices_campaign, cost_campaign, family_campaign

    out = [(root / "results" / "campaigns" / n, load_campaign(root / "campaigns" / f"{n}.yaml"))
           for n in ("stuck_grid", "d14_check")]
    base = base_scenario()
    out += [(root / "results" / "sweeps" / c.name, c)
            for c in (build(base) for build in (family_campaign, choices_campaign,
                                                cost_campaign))]
    return out


def main(argv: list[str] | None = None) -> int:
    """Rehash every committed store; exit 1 if a row matches no case."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m quadftc_pyomo.studies.campaign.rehash",
        description="Give the rows of the campaign stores committed under results/ the hashes "
                    "of today's cases (matched by their axis labels); earlier rows of the same "
                    "case are moved to rows.rejected.jsonl.")  # fmt: skip
    parser.parse_args(argv)
    bad = 0
    for folder, campaign in committed_stores():
        changed, unmatched, moved = rehash_store(folder, expand(campaign))
        bad += unmatched
        print(f"{folder.relative_to(REPO_ROOT)}: {changed} rows rehashed, {unmatched} unmatched,"
              f" {moved} superseded rows moved to {REJECTED}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
