"""Campaign files: a base scenario, axes and zip groups, validated before any case runs.

A campaign file (YAML 1.2, schema in docs/campaign.md)::

    name: stuck_grid
    base: ../scenarios/nominal.yaml    # a scenario file (relative to this file) or a mapping
    set: {rates.fdi_hz: 1000}          # dotted scenario keys applied to every case
    duration_after_fault: 1.5          # [s] each case ends this long after its last fault
    settle: {tol: 0.02, over_s: 1.0, max_after_fault_s: 8.0}   # or: run on until settled
    axes:                              # the cases are the product of the axes, in this order
      rotor: [1, 2, 3, 4]
      alpha: {start: 0.0, stop: 1.0, step: 0.05}
      fault_time: [1.2, 2.5, 3.6]
      baseline: [paper, no_ftc, oracle]   # or a user's controller, package.module:Class
      plant: {paper: {}, realistic: {vehicle.physics: realistic}}   # labelled dotted keys
    zip: [[fault_time, trajectory]]    # axes that vary together instead of crossed

Every problem raises :class:`CampaignError` (exit code 2), one line naming the
campaign file, the axis (or key) and, for a value the scenario schema refuses,
the case.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ...control.registry import CONTROLLERS, is_import_path
from ...errors import ScenarioError
from ...spec.schema import Checker, join, printable, shorten, show

NAMED_AXES = ("rotor", "alpha", "fault_time", "second_event", "variant", "plant",
              "trajectory", "baseline", "seed")
"""Axes with a meaning of their own; any other axis is a dotted scenario key."""

BASELINES = tuple(CONTROLLERS)
"""The named controller configurations (:data:`quadftc_pyomo.control.registry.CONTROLLERS`):
``paper``: the paper's FTC; ``no_ftc``: FDI observes only; ``oracle``: fault known at onset.
A baseline may also be the import path of a user's controller."""

TOP_KEYS = ("name", "description", "base", "set", "duration_after_fault", "settle", "timeout_s",
            "axes", "zip")
SETTLE_KEYS = ("tol", "over_s", "max_after_fault_s")
"""Keys of a campaign's ``settle`` (docs/campaign.md): each case runs from its last fault
for at least ``duration_after_fault`` and at most ``max_after_fault_s``, ending once its
verdict settles (:mod:`quadftc_pyomo.loop.settle`)."""
MAX_CASES = 20_000  # [cases] a campaign beyond this is a mistake (stuck_grid has 756)
MAX_RANGE = 10_000  # [values] of one {start, stop, step} axis
_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d{1,6})\])?$")  # a, a[3] of a.b[3].c


class CampaignError(ScenarioError):
    """A campaign file that cannot run: names the file, the axis or key, and the case."""


@dataclass(frozen=True)
class Axis:
    """One axis: its name, its values, and the label of each value in the results."""

    name: str
    values: tuple
    labels: tuple


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file (cases not yet expanded: :func:`~.cases.expand`)."""

    name: str
    source: str
    base: dict  # the base scenario, resolved (scenario_to_dict)
    axes: tuple[Axis, ...]
    zips: tuple[tuple[str, ...], ...] = ()
    overrides: Mapping[str, Any] = field(default_factory=dict)
    duration_after_fault: float | None = None
    timeout_s: float | None = None
    description: str = ""
    settle: Mapping[str, float] | None = None  # {tol, over_s, max_after_fault_s}


class Fail(Checker):
    """A :class:`Checker` raising :class:`CampaignError`."""

    def fail(self, key: str, problem: str):
        raise CampaignError(printable(self.file), printable(key), printable(problem))


# ------------------------------------------------------------------ values
def finite_number(v: Any) -> bool:
    """True for an int or float that is a finite double (an int too large for one is not)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _number(c: Fail, key: str, v: Any, lo: float | None = None) -> float:
    if not finite_number(v):
        c.fail(key, f"must be a finite number; got {show(v)}")
    if lo is not None and v <= lo:
        c.fail(key, f"must be > {lo:g}; got {v!r}")
    return float(v)


def _range(c: Fail, key: str, spec: Mapping) -> tuple:
    """The values of ``{start, stop, step}``: start, start + step, ... up to stop inclusive.

    Integers when start, stop and step are all integers (``rotor: {start: 1, stop: 4,
    step: 1}``), else floats.
    """
    c.mapping(key, spec, ("start", "stop", "step"), ("start", "stop", "step"))
    a, b = _number(c, join(key, "start"), spec["start"]), _number(c, join(key, "stop"),
                                                                    spec["stop"])
    step = _number(c, join(key, "step"), spec["step"], lo=0.0)
    if b < a:
        c.fail(join(key, "stop"), f"must be >= start ({a:g}); got {b:g}")
    span = (b - a) / step
    if not span < MAX_RANGE:  # also an overflow to inf
        c.fail(key, f"gives more than {MAX_RANGE} values; at most {MAX_RANGE} per axis")
    n = math.floor(span + 1e-9) + 1
    if n > MAX_RANGE:
        c.fail(key, f"gives {n} values; at most {MAX_RANGE} per axis")
    if all(_is_int(spec[k]) for k in ("start", "stop", "step")):
        return tuple(range(spec["start"], spec["stop"] + 1, spec["step"]))
    # rounded so that 0.05 steps give 0.15, not 0.15000000000000002
    digits = max(0, -math.floor(math.log10(step))) + 6
    return tuple(round(a + k * step, digits) for k in range(n))


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def dotted_key_problem(name: Any) -> str | None:
    """Why ``name`` is not a dotted scenario key (``rates.fdi_hz``, ``faults[1].t``), or None."""
    if not isinstance(name, str) or not name:
        return f"must be a dotted scenario key such as rates.fdi_hz; got {show(name)}"
    if len(name) > 200:
        return f"is not a scenario key: longer than 200 characters ({len(name)})"
    for part in name.split("."):
        if not _SEGMENT.match(part):
            return (f"{shorten(name)!r} is not a dotted scenario key: {shorten(part)!r} is not "
                    "a key name (letters, digits, _; an optional [index])")
    return None


def _dotted_mapping(c: Fail, key: str, raw: Any) -> dict:
    """A mapping dotted scenario key -> value (``set`` and each ``variant``)."""
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        c.fail(key, f"must be a mapping from a dotted scenario key to a value, e.g. "
                    f"{{rates.fdi_hz: 500}}; got {show(raw)}")
    for k in raw:
        problem = dotted_key_problem(k)
        if problem:
            c.fail(key, f"keys {problem}" if not isinstance(k, str) or not k else problem)
    return dict(raw)


def _labelled(c: Fail, key: str, raw: Any) -> tuple[tuple, tuple]:
    """``variant`` and ``trajectory``: a mapping label -> mapping (labels name the values)."""
    if not isinstance(raw, Mapping) or not raw:
        c.fail(key, f"must be a non-empty mapping from a label to a mapping; got {show(raw)}")
    for label, v in raw.items():
        if not isinstance(label, str) or not label:
            c.fail(key, f"labels must be non-empty strings; got {show(label)}")
        if not isinstance(v, Mapping):
            c.fail(join(key, label), f"must be a mapping; got {show(v)}")
    if key in ("axes.variant", "axes.plant"):  # each value: dotted scenario keys
        return tuple(_dotted_mapping(c, join(key, label), v) for label, v in raw.items()), \
            tuple(raw)
    return tuple(dict(v) for v in raw.values()), tuple(raw)


def _second(c: Fail, key: str, v: Any) -> Any:
    """One value of ``second_event``: ``none`` or ``{after, rotor?, alpha?}``."""
    if v is None or v == "none":
        return None
    if not isinstance(v, Mapping):
        c.fail(key, f"must be `none` or a mapping {{after, rotor, alpha}}; got {show(v)}")
    c.mapping(key, v, ("after", "rotor", "alpha"), ("after",))
    _number(c, join(key, "after"), v["after"], lo=0.0)
    return dict(v)


def _second_label(v: Any) -> str:
    if v is None:
        return "none"
    return ",".join(f"{k}={v[k]}" for k in ("after", "rotor", "alpha") if k in v)


def parse_axis(c: Fail, name: str, raw: Any) -> Axis:
    """Validate one axis; the scenario schema checks its values per case later."""
    key = join("axes", name)
    if name in ("variant", "plant", "trajectory"):
        values, labels = _labelled(c, key, raw)
        return Axis(name, values, labels)
    if isinstance(raw, Mapping):
        values = _range(c, key, raw)
    elif isinstance(raw, list):
        values = tuple(raw)
    else:
        c.fail(key, f"must be a list of values or {{start, stop, step}}; got {show(raw)}")
    if not values:
        c.fail(key, "has no values: the product of the axes would be empty")
    if name == "baseline":
        for j, v in enumerate(values):
            if v not in BASELINES and not is_import_path(v):
                c.fail(join(key, j), f"must be one of {', '.join(BASELINES)} or the import "
                                     f"path package.module:Class of a controller; got {show(v)}")
    if name == "second_event":
        values = tuple(_second(c, join(key, j), v) for j, v in enumerate(values))
        return Axis(name, values, tuple(_second_label(v) for v in values))
    for j, v in enumerate(values):
        if isinstance(v, Mapping | list):
            c.fail(join(key, j), f"must be a single value; got {show(v)}")
    return Axis(name, values, values)


def _check_axis_name(c: Fail, name: Any) -> str:
    if not isinstance(name, str) or not name:
        c.fail("axes", f"axis names must be non-empty strings; got {show(name)}")
    if name in NAMED_AXES:
        return name
    if "." in name:
        problem = dotted_key_problem(name)
        if problem:
            c.fail("axes", problem)
        return name
    c._unknown("axes", shorten(name), NAMED_AXES,
               {name: f"an axis is one of {', '.join(NAMED_AXES)} or a dotted scenario key "
                      f"such as controller.position.inversion"})


def _zips(c: Fail, raw: Any, axes: tuple[Axis, ...]) -> tuple[tuple[str, ...], ...]:
    """``zip``: groups of axes of equal length that vary together."""
    if raw is None:
        return ()
    if not isinstance(raw, list):
        c.fail("zip", f"must be a list of lists of axis names; got {show(raw)}")
    lengths = {a.name: len(a.values) for a in axes}
    seen: set[str] = set()
    groups = []
    for j, group in enumerate(raw):
        key = join("zip", j)
        if not isinstance(group, list) or len(group) < 2:
            c.fail(key, f"must be a list of at least two axis names; got {show(group)}")
        for name in group:
            if not isinstance(name, str) or name not in lengths:
                c.fail(key, f"{show(name)} is not an axis of this campaign "
                            f"(axes: {', '.join(lengths)})")
            if name in seen:
                c.fail(key, f"axis {name!r} is in more than one zip group")
            seen.add(name)
        if len({lengths[n] for n in group}) != 1:
            sizes = ", ".join(f"{n}: {lengths[n]}" for n in group)
            c.fail(key, f"zipped axes must have as many values each; got {sizes}")
        groups.append(tuple(group))
    return tuple(groups)


def count_cases(axes: tuple[Axis, ...], zips: tuple[tuple[str, ...], ...]) -> int:
    """Cases of the product of ``axes`` (a zip group counts once), from their sizes alone."""
    zipped = {n for g in zips for n in g}
    sizes = [len(a.values) for a in axes if a.name not in zipped]
    sizes += [len(next(a for a in axes if a.name == g[0]).values) for g in zips]
    return math.prod(sizes)


# ------------------------------------------------------------------ the file
def _read(path: str) -> Any:
    """The YAML document of ``path``, read as a scenario file is (bounded size and depth,
    YAML 1.2 core, regular files only), or a one-line error."""
    from ...spec.scenario import read_document

    return read_document(path, Fail(path))


def _base(c: Fail, file: str, raw: Any) -> dict:
    """The base scenario, resolved: a file named relative to the campaign file, or a mapping."""
    from ...spec.scenario import load_scenario, scenario_from_dict, scenario_to_dict

    if isinstance(raw, str):
        path = os.path.join(os.path.dirname(file), raw)
        try:
            return scenario_to_dict(load_scenario(path))
        except ScenarioError as exc:  # named from the campaign file: c.yaml: base: ...
            c.fail("base", shorten(str(exc), 400))
    if isinstance(raw, Mapping):
        return scenario_to_dict(scenario_from_dict(dict(raw), source=f"{file}: base"))
    c.fail("base", f"must be a scenario file name or a scenario mapping; got {show(raw)}")


def _settle(c: Fail, raw: Any, after: float | None) -> dict | None:
    """A campaign's ``settle``: ``{tol, over_s, max_after_fault_s}``, checked."""
    if raw is None:
        return None
    c.mapping("settle", raw, SETTLE_KEYS, SETTLE_KEYS)
    tol = _number(c, "settle.tol", raw["tol"], lo=0.0)
    if tol >= 1.0:
        c.fail("settle.tol", f"must be < 1 (a fraction, e.g. 0.02); got {raw['tol']!r}")
    over = _number(c, "settle.over_s", raw["over_s"], lo=0.0)
    most = _number(c, "settle.max_after_fault_s", raw["max_after_fault_s"], lo=0.0)
    if after is None:
        c.fail("settle", "needs duration_after_fault (the shortest window after the fault)")
    if most < after:
        c.fail("settle.max_after_fault_s", f"must be >= duration_after_fault ({after:g} s); "
                                           f"got {most:g}")
    if 2.0 * over > most:  # the rule compares two whole windows after the fault (loop/settle.py)
        c.fail("settle.over_s", f"two windows ({2.0 * over:g} s) must fit in "
                                f"settle.max_after_fault_s ({most:g} s): no case could settle; "
                                f"got {over:g}")
    return {"tol": tol, "over_s": over, "max_after_fault_s": most}


def campaign_from_dict(data: Any, file: str) -> Campaign:
    """Validate a parsed campaign document (cases are checked by :func:`~.cases.expand`)."""
    from ...spec.config import Scenario

    c = Fail(file)
    m = c.mapping("", data, TOP_KEYS, ("name", "base", "axes"))
    name = Scenario.__dataclass_fields__["name"].metadata["key"].check.parse(
        c, "name", m["name"], None, {})
    overrides = _dotted_mapping(c, "set", m.get("set"))  # the values are checked per case
    after = m.get("duration_after_fault")
    timeout = m.get("timeout_s")
    raw_axes = m["axes"]
    if not isinstance(raw_axes, Mapping) or not raw_axes:
        c.fail("axes", f"must be a non-empty mapping from axis name to values; got "
                       f"{show(raw_axes)}")
    axes = tuple(parse_axis(c, _check_axis_name(c, n), v) for n, v in raw_axes.items())
    zips = _zips(c, m.get("zip"), axes)
    after_s = None if after is None else _number(c, "duration_after_fault", after, lo=0.0)
    settle = _settle(c, m.get("settle"), after_s)
    n_cases = count_cases(axes, zips)
    if n_cases > MAX_CASES:  # from the axes' sizes: nothing is built
        c.fail("axes", f"the product of the axes has {n_cases} cases; at most {MAX_CASES}")
    return Campaign(
        name=name, source=file, base=_base(c, file, m["base"]), axes=axes,
        zips=zips, overrides=overrides,
        duration_after_fault=after_s, settle=settle,
        timeout_s=None if timeout is None else _number(c, "timeout_s", timeout, lo=0.0),
        description=str(m.get("description") or ""))  # fmt: skip


def load_campaign(path: str | os.PathLike) -> Campaign:
    """Read and validate a campaign file (the cases are expanded and checked separately)."""
    file = os.fspath(path)
    data = _read(file)
    if data is None:
        Fail(file).fail("", "file is empty; a campaign needs 'name', 'base' and 'axes'")
    return campaign_from_dict(data, file)
