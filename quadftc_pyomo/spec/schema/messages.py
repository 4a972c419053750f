"""Messages of the scenario schema: one line, keys and values shown readably.

Every problem raises :class:`~quadftc_pyomo.errors.ScenarioError` naming the
file, the dotted key (``faults[1].alpha``) and what is allowed, on one line:
control characters in keys and file names are escaped, long values shortened.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any, NoReturn

from ...errors import ScenarioError

AXIS_HINTS = {"roll": "phi", "pitch": "theta", "yaw": "psi"}
SHORT = 80  # [characters] longest value echoed in a message


# ------------------------------------------------------------------ messages
def printable(text: str) -> str:
    """``text`` with each non-printable character escaped (newline -> ``\\n``, NUL -> ``\\x00``)."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def shorten(text: str, limit: int = SHORT) -> str:
    """``text`` cut to about ``limit`` characters, saying how long it was."""
    if len(text) <= limit:
        return text
    return f"{text[:limit - 20]}...{text[-8:]} ({len(text)} characters)"


class LongInteger:
    """An integer literal too long for Python's int parser (> 4300 digits), kept as its length."""

    def __init__(self, digits: int) -> None:
        self.digits = digits


def int_text(value: int) -> str:
    if abs(value) < 10**60:
        return repr(value)
    digits = int(value.bit_length() * math.log10(2)) + 1  # str() may refuse > 4300 digits
    return f"an integer of about {digits} digits"


def show(value: Any) -> str:
    """Readable type and value of a YAML value, for messages (one line, shortened)."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({shorten(repr(value))})"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, LongInteger):
        return f"an integer of {value.digits} digits"
    if isinstance(value, int) and abs(value) >= 10**60:
        return int_text(value)
    if isinstance(value, int | float):
        return f"the number {value!r}"
    return f"a {type(value).__name__} ({shorten(printable(repr(value)))})"


def join(key: str, sub: str | int) -> str:
    """Dotted key path: ``join("faults", 1)`` is ``faults[1]``, ``join("a", "b")`` is ``a.b``."""
    if isinstance(sub, int):
        return f"{key}[{sub}]"
    return f"{key}.{sub}" if key and sub else key or sub


class Checker:
    """Raises :class:`ScenarioError` for one file, with the message on one line."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str) -> NoReturn:
        raise ScenarioError(printable(self.file), printable(key), printable(problem))

    def mapping(self, key: str, value: Any, allowed: tuple[str, ...],
                required: tuple[str, ...] = (), notes: Mapping[str, str] | None = None) -> Mapping:
        """Check ``value`` is a mapping with only ``allowed`` keys and all ``required`` ones."""
        what = key or "the top level"
        if not isinstance(value, Mapping):
            self.fail(key, f"{what} must be a mapping with keys {', '.join(allowed)}; "
                           f"got {show(value)}")
        for k in value:
            if k not in allowed:
                self._unknown(key, shorten(str(k)), allowed, notes or {})
        for k in required:
            if k not in value:
                self.fail(join(key, k), f"missing required key {k!r} in {what}")
        return value

    def _unknown(self, key: str, name: str, allowed: tuple[str, ...],
                 notes: Mapping[str, str]) -> NoReturn:
        if name in notes:  # a specific reason replaces the suggestion
            msg = f"unknown key ({notes[name]});"
        else:
            guess = AXIS_HINTS.get(name.lower())
            if guess not in allowed:
                close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
                guess = close[0] if close else None
            msg = f"unknown key; did you mean {guess!r}?" if guess else "unknown key;"
        self.fail(join(key, name), f"{msg} allowed keys: {', '.join(allowed)}")
