"""YAML 1.2 core schema on PyYAML, with the C loader when PyYAML was built with libyaml.

PyYAML implements YAML 1.1, where ``yes``/``no``/``on``/``off`` are booleans,
``1:30`` is the sexagesimal 90, ``017`` is octal, ``1_000`` is 1000, ``1e-8``
(no dot) is a string and dates become ``datetime``. Scenario files follow the
1.2 core schema instead (docs/scenario.md): only ``true``/``false`` are
booleans, only ``null``/``~``/empty are null, integers are decimal, ``0o17``
(octal) or ``0x1F`` (hex), floats include ``1e-8``, ``.inf`` and ``.nan``;
anything else is a string. Tags outside the core schema (``!!binary``,
``!!set``, ``!!timestamp``, ``!!python/...``) are refused, merge keys ``<<``
are plain keys, and a duplicate key is an error.

:func:`load` also refuses documents nested deeper than :data:`MAX_DEPTH`
(aliases count with the depth of what they name) before building anything,
so no input reaches Python's recursion limit.
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import BaseResolver
from yaml.scanner import Scanner

try:
    from yaml.cyaml import CParser
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    CParser = None

from .messages import LongInteger

MAX_DEPTH = 32  # [levels] of nested mappings/lists; scenario files use 4
MAX_INT_DIGITS = 4300  # Python's default limit of int(str) (sys.get_int_max_str_digits)

_CORE = {  # YAML 1.2.2, 10.3.2 "Tag Resolution" of the core schema
    "tag:yaml.org,2002:null": (r"~|null|Null|NULL|", "~nN"),
    "tag:yaml.org,2002:bool": (r"true|True|TRUE|false|False|FALSE", "tTfF"),
    "tag:yaml.org,2002:int": (r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
    "tag:yaml.org,2002:float": (
        r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+.0123456789"),
}
_PATTERNS = {tag: re.compile(f"^(?:{rx})$") for tag, (rx, _) in _CORE.items()}


class CoreResolver(BaseResolver):
    """Implicit tags of the YAML 1.2 core schema (int is tried before float)."""

    yaml_implicit_resolvers: dict = {}
    yaml_path_resolvers: dict = {}


for _tag, (_rx, _first) in _CORE.items():
    CoreResolver.add_implicit_resolver(_tag, _PATTERNS[_tag], list(_first))
CoreResolver.add_implicit_resolver(  # the empty plain scalar is null
    "tag:yaml.org,2002:null", _PATTERNS["tag:yaml.org,2002:null"], [""])


def _scalar(loader: SafeConstructor, node: yaml.Node, tag: str) -> str:
    text = loader.construct_scalar(node)
    if not _PATTERNS[tag].match(text):
        raise ConstructorError(None, None, f"{tag.rsplit(':', 1)[-1]} {text[:40]!r} is not "
                               "in the YAML 1.2 core schema", node.start_mark)
    return text


def _int(loader: SafeConstructor, node: yaml.Node) -> int | LongInteger:
    text = _scalar(loader, node, "tag:yaml.org,2002:int")
    digits = text.lstrip("+-")
    if len(digits) > MAX_INT_DIGITS:  # int() would raise ValueError
        return LongInteger(len(digits))
    if digits.startswith(("0o", "0x")):
        return int(digits[2:], 8 if digits[1] == "o" else 16)
    return int(text)


def _float(loader: SafeConstructor, node: yaml.Node) -> float:
    text = _scalar(loader, node, "tag:yaml.org,2002:float").lower()
    if text.lstrip("+-") == ".inf":
        return float(text.replace(".", ""))
    return float("nan") if text == ".nan" else float(text)


def _bool(loader: SafeConstructor, node: yaml.Node) -> bool:
    return _scalar(loader, node, "tag:yaml.org,2002:bool").lower() == "true"


def _null(loader: SafeConstructor, node: yaml.Node) -> None:
    _scalar(loader, node, "tag:yaml.org,2002:null")


def _map(loader: SafeConstructor, node: yaml.MappingNode) -> dict:
    if not isinstance(node, yaml.MappingNode):
        raise ConstructorError(None, None, f"expected a mapping node, but found {node.id}",
                               node.start_mark)
    seen: set = set()
    for key_node, _ in node.value:
        k = loader.construct_object(key_node, deep=True)
        try:
            duplicate = k in seen
        except TypeError:  # unhashable key: construct_mapping reports it
            continue
        if duplicate:
            raise ConstructorError(None, None, f"duplicate key {k!r}", key_node.start_mark)
        seen.add(k)
    return loader.construct_mapping(node, deep=True)


class CoreConstructor(SafeConstructor):
    """Builds only the core schema's types: null, bool, int, float, str, list, dict."""

    yaml_constructors: dict = {}

    def flatten_mapping(self, node: yaml.MappingNode) -> None:
        """No YAML 1.1 merge keys: ``<<`` is an ordinary (and unknown) key."""


for _tag, _fn in (("null", _null), ("bool", _bool), ("int", _int), ("float", _float),
                  ("str", SafeConstructor.construct_yaml_str),
                  ("seq", SafeConstructor.construct_yaml_seq), ("map", _map)):
    CoreConstructor.add_constructor(f"tag:yaml.org,2002:{_tag}", _fn)
CoreConstructor.add_constructor(None, SafeConstructor.construct_undefined)


class PyLoader(Reader, Scanner, Parser, Composer, CoreConstructor, CoreResolver):
    """Pure-Python YAML 1.2 core loader."""

    def __init__(self, stream: str) -> None:
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        Composer.__init__(self)
        CoreConstructor.__init__(self)
        CoreResolver.__init__(self)


if CParser is not None:
    class CLoader(CParser, CoreConstructor, CoreResolver):
        """libyaml's parser with the same resolvers and constructors as :class:`PyLoader`."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            CoreConstructor.__init__(self)
            CoreResolver.__init__(self)

    Loader: type = CLoader
else:  # pragma: no cover - PyYAML without libyaml
    CLoader = None
    Loader = PyLoader


class Dumper(yaml.SafeDumper):
    """Writes plain scalars that read back with the same type under :class:`CoreResolver`."""

    yaml_implicit_resolvers = CoreResolver.yaml_implicit_resolvers
    yaml_path_resolvers: dict = {}


_BREAKS = re.compile("[\x85\u2028\u2029]")


def _represent_str(dumper: Dumper, text: str) -> yaml.ScalarNode:
    """Unicode line breaks double-quoted, so they are escaped (PyYAML folds them elsewhere)."""
    if _BREAKS.search(text):
        return dumper.represent_scalar("tag:yaml.org,2002:str", text, style='"')
    return dumper.represent_str(text)


Dumper.add_representer(str, _represent_str)


class LimitError(yaml.MarkedYAMLError):
    """A document beyond a size limit of the loader (nesting depth)."""


def check_depth(text: str, loader: type = Loader) -> None:
    """Refuse a document nested deeper than :data:`MAX_DEPTH`, reading only its events.

    An alias counts with the height of the node it names, so chains of
    aliases cannot build a deep object either.
    """
    heights: dict[str, int] = {}
    stack: list[list] = []  # [anchor, tallest child] per open collection
    for ev in yaml.parse(text, Loader=loader):
        if isinstance(ev, yaml.CollectionStartEvent):
            stack.append([ev.anchor, 0])
            if len(stack) > MAX_DEPTH:
                raise LimitError(None, None, f"nested deeper than {MAX_DEPTH} levels",
                                 ev.start_mark)
            continue
        if isinstance(ev, yaml.CollectionEndEvent):
            anchor, tallest = stack.pop()
            h = tallest + 1
            if anchor is not None:
                heights[anchor] = h
        elif isinstance(ev, yaml.AliasEvent):
            h = heights.get(ev.anchor, 0)  # unknown or still open: the composer reports it
        elif isinstance(ev, yaml.ScalarEvent):
            h = 0
            if ev.anchor is not None:
                heights[ev.anchor] = 0
        else:
            continue
        if stack:
            stack[-1][1] = max(stack[-1][1], h)
            if len(stack) + h > MAX_DEPTH:
                raise LimitError(None, None, f"nested deeper than {MAX_DEPTH} levels "
                                 "(through aliases)", ev.start_mark)


def load(text: str, loader: type = Loader) -> Any:
    """The single YAML 1.2 core document in ``text`` (depth checked first)."""
    check_depth(text, loader)
    return yaml.load(text, Loader=loader)  # noqa: S506 -- a SafeConstructor subclass
