"""Case hashes survive new keys: values equal to their defaults are left out of the hash,
and the committed stores hold the hashes of today's cases."""

import copy
import json

import pytest

from quadftc_pyomo.spec.scenario import scenario_from_dict, scenario_to_dict
from quadftc_pyomo.studies.campaign.canonical import canonical
from quadftc_pyomo.studies.campaign.cases import case_hash, expand
from quadftc_pyomo.studies.campaign.rehash import committed_stores, rehash_store


def _resolved(**extra) -> dict:
    return scenario_to_dict(scenario_from_dict({
        "name": "h", "duration": 3.0, "faults": [{"t": 2.5, "rotor": 4, "alpha": "hold"}],
        **extra}))


def _without(d: dict, dotted: str) -> dict:
    d = copy.deepcopy(d)
    *head, last = dotted.split(".")
    sub = d
    for k in head:
        sub = sub[k]
    del sub[last]
    return d


@pytest.mark.parametrize("added", ["controller.cost_reading", "vehicle.tau_m",
                                   "controller.rotor_model", "noise.velocity_bias_std", "noise",
                                   "schema_version", "description"])
def test_a_key_added_with_its_default_keeps_every_hash(added):
    # a store written before the key existed: its resolved scenario lacked it
    now = _resolved()
    assert case_hash(_without(now, added)) == case_hash(now)


def test_a_value_off_its_default_changes_the_hash():
    base = case_hash(_resolved())
    assert case_hash(_resolved(controller={"cost_reading": "literal"})) != base
    assert case_hash(_resolved(noise={"seed": 1})) != base
    assert case_hash(_resolved(duration=3.5)) != base
    assert case_hash(_resolved(trajectory={"kind": "hover",
                                           "params": {"position": [0, 0, 1]}})) != base


def test_the_canonical_form_keeps_the_duration_and_the_kind_and_drops_the_defaults():
    c = canonical(_resolved())
    assert c == {"duration": 3.0, "trajectory": {"kind": "paper"},
                 "faults": [{"t": 2.5, "rotor": 4, "alpha": "hold"}]}


def test_a_trajectory_param_at_its_default_is_left_out_and_a_required_one_kept():
    circle = {"kind": "circle", "params": {"centre": [0, 0], "radius": 0.5, "period": 4.0}}
    plain = _resolved(trajectory=circle)
    given = _resolved(trajectory={**circle, "params": {**circle["params"], "height": 1.0}})
    higher = _resolved(trajectory={**circle, "params": {**circle["params"], "height": 1.5}})
    assert case_hash(given) == case_hash(plain) != case_hash(higher)
    assert canonical(plain)["trajectory"]["params"] == {"centre": [0.0, 0.0], "radius": 0.5,
                                                        "period": 4.0}
    wider = _resolved(trajectory={**circle, "params": {**circle["params"], "radius": 0.6}})
    assert case_hash(wider) != case_hash(plain)


STORES = {folder.name: (folder, campaign) for folder, campaign in committed_stores()}


@pytest.mark.parametrize("name", list(STORES))
def test_the_committed_stores_hold_the_hashes_of_todays_cases(name):
    folder, campaign = STORES[name]
    hashes = {c.hash for c in expand(campaign)}
    rows = [json.loads(x) for x in (folder / "rows.jsonl").read_text().splitlines()]
    stored = [r["hash"] for r in rows]
    assert set(stored) == hashes, f"{folder}: run python -m quadftc_pyomo.studies.campaign.rehash"
    assert len(stored) == len(set(stored)) == len(hashes)  # one row per case, no duplicate


def test_rehash_matches_rows_by_their_labels_and_keeps_the_rest(tmp_path):
    from quadftc_pyomo.studies.campaign.cases import Case

    cases = [Case(0, {"rotor": 1}, {}, "a" * 16), Case(1, {"rotor": 2}, {}, "b" * 16)]
    rows = [{"hash": "old1", "index": 0, "case.rotor": 1, "rms_m": 0.1},
            {"hash": "old2", "index": 1, "case.rotor": 2, "rms_m": 0.2},
            {"hash": "old3", "index": 2, "case.rotor": 3, "rms_m": 0.3}]
    (tmp_path / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert rehash_store(tmp_path, cases) == (2, 1, 0)
    out = [json.loads(x) for x in (tmp_path / "rows.jsonl").read_text().splitlines()]
    assert [r["hash"] for r in out] == ["a" * 16, "b" * 16, "old3"]
    assert [r["rms_m"] for r in out] == [0.1, 0.2, 0.3]


def test_rehash_keeps_the_last_row_of_a_case_moves_the_others_and_renews_checksums(tmp_path):
    from quadftc_pyomo.studies.campaign.cases import Case
    from quadftc_pyomo.studies.campaign.store import encode_row, scan

    cases = [Case(0, {"rotor": 1}, {}, "a" * 16), Case(1, {"rotor": 2}, {}, "b" * 16)]
    old = {"index": 0, "outcome": "completed", "case.rotor": 1}
    lines = [encode_row({**old, "hash": "1" * 16, "rms_m": 0.1}),  # an older generation
             encode_row({**old, "hash": "2" * 16, "rms_m": 0.11}),
             encode_row({**old, "hash": "3" * 16, "index": 1, "case.rotor": 2, "rms_m": 0.2})]
    (tmp_path / "rows.jsonl").write_bytes(b"".join(lines))
    assert rehash_store(tmp_path, cases) == (3, 0, 1)
    rows, rejected = scan((tmp_path / "rows.jsonl").read_bytes())
    assert not rejected and [r["hash"] for _, r in rows] == ["a" * 16, "b" * 16]
    assert [r["rms_m"] for _, r in rows] == [0.11, 0.2]  # the last of the case, checksum valid
    (moved,) = [json.loads(x) for x in (tmp_path / "rows.rejected.jsonl").read_text().splitlines()]
    assert moved["line"] == 1 and json.loads(moved["text"])["rms_m"] == 0.1


def test_a_field_added_to_list_items_with_its_default_keeps_every_hash(monkeypatch):
    # as if FaultEvent gained a field `kind` with the default "stuck": an old row's
    # fault entries lack it, today's resolved entries carry it
    from quadftc_pyomo.studies.campaign import canonical as canon

    real = canon._item_defaults

    def with_kind():
        out = real()
        out[("faults",)] = {**out[("faults",)], "kind": "stuck"}
        return out

    # where the pruning looks the name up (its module's globals, wherever it lives)
    monkeypatch.setitem(canon._prune_items.__globals__, "_item_defaults", with_kind)
    old = _resolved()
    new = copy.deepcopy(old)
    new["faults"][0]["kind"] = "stuck"
    assert case_hash(new) == case_hash(old)
    new["faults"][0]["kind"] = "other"
    assert case_hash(new) != case_hash(old)
