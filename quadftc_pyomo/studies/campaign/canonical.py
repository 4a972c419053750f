"""The canonical form of a case's resolved scenario: what its hash is taken of.

A resolved scenario lists every key with its value, defaults included, so a
key added to the schema with a default would change every hash and orphan
the rows of every store. The canonical form leaves out each value equal to
its default, so such a key changes nothing: a case that does not set it
hashes as before. Defaults are those of a scenario of the same duration and
trajectory kind (a kind's required ``params`` are kept, its other params are
compared with their defaults; the duration and the kind are always kept);
``name``, ``description`` and
``schema_version`` do not change a run and are left out. The items of a
list (fault events, step moves, waypoints) keep their order and number; in
each, a field equal to its declared default is left out, so a field added to
an item with a default keeps every hash too.
"""

from __future__ import annotations

import copy
import json
from functools import lru_cache
from typing import Any

_SAME = object()
IGNORED = ("name", "description", "schema_version")
"""Top-level keys that do not change what a case computes."""


def _plain(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


@lru_cache(maxsize=64)
def _defaults(duration: float, kind: str, required: str) -> dict:
    """The resolved scenario of nothing but ``duration`` and the trajectory ``kind`` with its
    ``required`` params (JSON text): every other value is its default."""
    from ...spec.scenario import scenario_from_dict, scenario_to_dict

    params = json.loads(required)
    return scenario_to_dict(scenario_from_dict(
        {"name": "defaults", "duration": duration,
         "trajectory": {"kind": kind, "params": params}}, source="<defaults>"))


def _item_defaults() -> dict[tuple[str, ...], dict]:
    """Declared defaults of the fields of each list's items, by the list's path."""
    from dataclasses import MISSING, fields

    from ...spec.config import FaultEvent
    from ...spec.trajectories import StepMove, Waypoint

    def of(cls) -> dict:
        out = {}
        for f in fields(cls):
            if f.default is not MISSING:
                out[f.name] = f.default
            elif f.default_factory is not MISSING:
                out[f.name] = f.default_factory()
        return json.loads(_plain(out))

    return {("faults",): of(FaultEvent), ("trajectory", "params", "moves"): of(StepMove),
            ("trajectory", "params", "points"): of(Waypoint)}


def _prune_items(body: dict) -> dict:
    """``body`` with each list item's fields at their declared default left out."""
    body = copy.deepcopy(body)
    for path, defaults in _item_defaults().items():
        parent = body
        for k in path[:-1]:
            parent = parent.get(k) if isinstance(parent, dict) else None
        items = parent.get(path[-1]) if isinstance(parent, dict) else None
        if not defaults or not isinstance(items, list):
            continue
        parent[path[-1]] = [
            {k: v for k, v in item.items() if not (k in defaults and _plain(v) ==
                                                   _plain(defaults[k]))}
            if isinstance(item, dict) else item for item in items]
    return body


def _prune(value: Any, default: Any) -> Any:
    """``value`` without what equals ``default``, recursively in mappings; ``_SAME`` if all."""
    if isinstance(value, dict) and isinstance(default, dict):
        out = {}
        for k, v in value.items():
            p = _prune(v, default[k]) if k in default else v
            if p is not _SAME:
                out[k] = p
        return out if out else _SAME
    return _SAME if _plain(value) == _plain(default) else value


def canonical(resolved: dict) -> dict:
    """``resolved`` (:func:`quadftc_pyomo.spec.scenario.scenario_to_dict`) without the
    values equal to their defaults; ``duration`` and ``trajectory.kind`` are always kept."""
    from ...spec.trajectories import TRAJECTORY_PARAMS

    traj = resolved.get("trajectory", {})
    kind = traj.get("kind", "paper")
    params = traj.get("params", {})
    keys = TRAJECTORY_PARAMS.get(kind, {})
    required = {k: v for k, v in params.items() if k in keys and keys[k].required}
    default = copy.deepcopy(_defaults(resolved["duration"], kind, _plain(required)))
    dparams = default["trajectory"].get("params")
    if dparams is not None:  # a kind's required params are kept, the others compared
        default["trajectory"]["params"] = {k: v for k, v in dparams.items() if k not in required}
    body = _prune_items({k: v for k, v in resolved.items() if k not in IGNORED})
    out = _prune(body, {k: v for k, v in default.items() if k not in IGNORED})
    out = {} if out is _SAME else out
    out["duration"] = resolved["duration"]  # what the defaults were taken for: always kept
    out.setdefault("trajectory", {})["kind"] = kind
    return out


def canonical_text(resolved: dict) -> str:
    """:func:`canonical` as compact JSON with sorted keys: the text a case hash is taken of."""
    return _plain(canonical(resolved))
