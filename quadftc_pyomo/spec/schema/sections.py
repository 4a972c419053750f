"""Mappings and lists of keys: a dataclass section, a list of events, per-kind params.

A :class:`Section` reads its keys off the field metadata of a dataclass (see
:func:`~quadftc_pyomo.spec.schema.values.key`), so adding a key or a section is a
declaration in :mod:`quadftc_pyomo.spec.config`, not new code here. Keys are read in
field order; each parsed value joins the context ``ctx`` seen by later keys
(a :class:`~quadftc_pyomo.spec.schema.values.Ref` bound, a derived field, the
kind of a :class:`Variant`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping
from dataclasses import MISSING, dataclass, field
from typing import Any

from .messages import Checker, join, show
from .values import Check, Key, Row, default_of

Problem = tuple[str, str] | None
"""(sub-key, message) of a failed cross-key check, or None."""


def _given(c: Checker, key: str, k: Key, value: Any, default: Any, ctx: Mapping) -> Any:
    out = k.check.parse(c, key, value, default, ctx)
    if k.also is not None:
        problem = k.also.check(out, ctx)
        if problem:
            c.fail(key, problem)
    return out


@dataclass(frozen=True)
class Section(Check):
    """A mapping whose keys are the declared fields of dataclass ``cls``.

    ``ctx`` adds context for the keys inside (e.g. the axes of a weight);
    ``check(obj)`` is a cross-key check run on the built object; ``extra`` are
    keys checked first and not stored in the dataclass (``schema_version``);
    ``replaced`` maps a key of an older schema version to the message, from its
    value, saying what replaced it (``fdi.enabled``).
    """

    cls: type
    ctx: Mapping[str, Any] = field(default_factory=dict)
    check: Callable[[Any], Problem] | None = None
    extra: Mapping[str, Key] = field(default_factory=dict)
    replaced: Mapping[str, Callable[[Any], str]] = field(default_factory=dict)
    kind = "mapping"

    def keys(self) -> list[tuple[dataclasses.Field, Key]]:
        return [(f, f.metadata["key"]) for f in dataclasses.fields(self.cls) if "key" in f.metadata]

    def names(self) -> tuple[str, ...]:
        return (*self.extra, *(k.name or f.name for f, k in self.keys()))

    def parse(self, c: Checker, key: str, value: Any, default: Any, ctx: Mapping) -> Any:
        ctx = {**ctx, **self.ctx}
        if isinstance(value, Mapping):  # e.g. a newer schema_version before its unknown keys
            for name, k in self.extra.items():
                if name in value:
                    _given(c, join(key, name), k, value[name], None, ctx)
            for name, why in self.replaced.items():
                if name in value:
                    c.fail(join(key, name), why(value[name]))
        required = tuple(k.name or f.name for f, k in self.keys()
                         if default_of(f, default) is MISSING)
        m = c.mapping(key, value, self.names(), required)
        kwargs: dict[str, Any] = {}
        for f in dataclasses.fields(self.cls):
            if "key" in f.metadata:
                k = f.metadata["key"]
                name, d = k.name or f.name, default_of(f, default)
                v = (_given(c, join(key, name), k, m[name], d, ctx) if name in m
                     else k.check.missing(c, join(key, name), d, ctx))
            else:  # not a key; a derived value is set by its owner (schema.values.derived)
                continue
            kwargs[f.name] = v
            ctx = {**ctx, f.name: v}
        obj = self.cls(**kwargs)
        problem = self.check(obj) if self.check is not None else None
        if problem:
            c.fail(join(key, problem[0]), problem[1])
        return obj

    def missing(self, c: Checker, key: str, default: Any, ctx: Mapping) -> Any:
        return self.parse(c, key, {}, default, ctx)  # derived fields follow the context

    def dump(self, value: Any, ctx: Mapping) -> dict:
        ctx = {**ctx, **self.ctx}
        out = {name: k.value for name, k in self.extra.items()}
        for f, k in self.keys():
            v = getattr(value, f.name)
            d = k.check.dump(v, ctx)
            ctx = {**ctx, f.name: v}
            if d is not MISSING:
                out[k.name or f.name] = d
        return out

    def allowed(self) -> str:
        return "below"


@dataclass(frozen=True)
class Items(Check):
    """A list of ``item`` sections; ``pair(previous, current, previous_key)`` checks neighbours;
    at least ``least`` items."""

    item: Section
    noun: str
    pair: Callable[[Any, Any, str], Problem] | None = None
    least: int = 0
    most: int | None = None
    kind = "list"

    def parse(self, c: Checker, key: str, value: Any, default: Any, ctx: Mapping) -> tuple:
        name = key.rsplit(".", 1)[-1]
        what = f"a list of {{{', '.join(self.item.names())}}} {self.noun}"
        if not isinstance(value, list | tuple):
            none = f" (write `{name}: []` for none)" if not self.least else ""
            c.fail(key, f"must be {what}{none}; got {show(value)}")
        if len(value) < self.least:
            c.fail(key, f"must be {what}, at least {self.least}; got {len(value)}")
        if self.most is not None and len(value) > self.most:
            c.fail(key, f"must be {what}, at most {self.most} (sanity bound); got {len(value)}")
        out: list = []
        for j, v in enumerate(value):
            obj = self.item.parse(c, join(key, j), v, MISSING, ctx)
            problem = self.pair(out[-1], obj, join(key, j - 1)) if out and self.pair else None
            if problem:
                c.fail(join(join(key, j), problem[0]), problem[1])
            out.append(obj)
        return tuple(out)

    def dump(self, value: Any, ctx: Mapping) -> list:
        return [self.item.dump(v, ctx) for v in value]

    def allowed(self) -> str:
        size = f"at least {self.least} items" if self.least else "possibly empty"
        if self.most is not None:
            size += f", at most {self.most}"
        return f"a list, {size}; each item below"


@dataclass(frozen=True)
class Variant(Check):
    """A mapping whose keys depend on a sibling key parsed before (``on``), e.g. a trajectory's
    ``params`` by its ``kind``; ``variants`` maps each value of ``on`` to its keys."""

    on: str
    variants: Mapping[str, Mapping[str, Key]]
    kind = "mapping"

    def parse(self, c: Checker, key: str, value: Any, default: Any, ctx: Mapping) -> dict:
        tag = ctx[self.on]
        spec = self.variants[tag]
        if not spec:
            if value not in ({}, None):
                c.fail(key, f"{self.on} {tag!r} takes no params (remove the key)")
            return {}
        m = c.mapping(key, value, tuple(spec), tuple(n for n, k in spec.items() if k.required))
        return {n: _given(c, join(key, n), k, m[n], k.value, ctx) if n in m else k.value
                for n, k in spec.items() if n in m or k.value is not None}

    def missing(self, c: Checker, key: str, default: Any, ctx: Mapping) -> dict:
        tag = ctx[self.on]
        spec = self.variants[tag]
        if any(k.required for k in spec.values()):
            c.fail(key, f"{self.on} {tag!r} needs params: {self.example(spec)}")
        return {n: k.value for n, k in spec.items() if k.value is not None}

    @staticmethod
    def example(spec: Mapping[str, Key]) -> str:
        units = sorted({k.unit for k in spec.values() if k.unit})
        inner = ", ".join(f"{n}: {k.check.example()}" for n, k in spec.items())
        return f"{{{inner}}}" + (f" in {', '.join(units)}" if units else "")

    def dump(self, value: Any, ctx: Mapping) -> Any:
        spec = self.variants[ctx[self.on]]
        if not spec:
            return MISSING  # the key is left out, as in a hand-written file
        return {n: spec[n].check.dump(v, ctx) for n, v in value.items()}

    def allowed(self) -> str:
        return "by kind, below"


# ------------------------------------------------------------------- docs
def walk(section: Section, path: str, default: Any, ctx: Mapping
         ) -> Iterator[tuple[str, list[Row]]]:
    """Yield (dotted path, rows) for ``section`` and every section below it, in order."""
    ctx = {**ctx, **section.ctx}
    rows, below = [], []
    for name, k in section.extra.items():
        rows.append(_row(name, k, k.value))
    for f, k in section.keys():
        name, d = k.name or f.name, default_of(f, default)
        sub = join(path, name)
        shown = "see below" if isinstance(k.check, Section | Variant) else (
            "**required**" if d is MISSING else k.check.dump(d, ctx))
        rows.append(_row(name, k, shown))
        if not isinstance(k.check, Section | Items | Variant):
            ctx = {**ctx, f.name: d}
        if isinstance(k.check, Section):
            below.append((k.check, sub, d))
        elif isinstance(k.check, Items):
            below.append((k.check.item, f"{sub}[]", MISSING))
        elif isinstance(k.check, Variant):
            below += [(None, f"{sub} ({k.check.on}: {tag})", spec)
                      for tag, spec in k.check.variants.items() if spec]
    yield path, rows
    for sec, sub, d in below:
        if sec is None:  # a variant's keys, then the items of its lists
            yield sub, [_row(n, k, "**required**" if k.required else k.value)
                        for n, k in d.items()]
            for n, k in d.items():
                if isinstance(k.check, Items):
                    yield from walk(k.check.item, f"{sub}.{n}[]", MISSING, ctx)
        else:
            yield from walk(sec, sub, d, ctx)


def _row(name: str, k: Key, shown: Any) -> Row:
    return Row(name, k.check.kind, k.unit, shown, k.check.allowed(), _doc(k), k.check)


def _doc(k: Key) -> str:
    parts = [p for p in (k.doc, k.also.doc if k.also else "", k.source and f"source: {k.source}")
             if p]
    return "; ".join(parts)
