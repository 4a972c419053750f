"""Keys of older schema versions: what a file that still has them is told.

The version history is in docs/scenario.md ("Schema version"); the current
version and the check of a newer one are in :mod:`.scenario`.
"""

from __future__ import annotations

from typing import Any


def enabled_replaced(value: Any) -> str:
    same = {True: "paper", False: "observe"}
    hint = (f"write `mode: {same[value]}` for `enabled: {str(value).lower()}`"
            if isinstance(value, bool) else "`enabled: true` is `mode: paper`, "
            "`enabled: false` is `mode: observe`")
    return f"replaced by `fdi.mode` (schema version 2): {hint}"


FDI_REPLACED = {"enabled": enabled_replaced}
"""Keys of the ``fdi`` section that a later version replaced."""
