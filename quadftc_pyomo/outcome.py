"""How a run ends: the outcomes, and the exit check applied after every plant step.

Following RotorPy's ``safety_exit``: a small function of the state that
returns an outcome when the run must stop, ``None`` otherwise.
"""

from __future__ import annotations

import enum

import numpy as np

from . import state as S

MAX_TILT = np.deg2rad(80.0)
"""[rad] a roll or pitch beyond this ends the run as diverged."""

MAX_POS_ERROR = 5.0
"""[m] a distance to the reference beyond this ends the run as diverged."""


class Outcome(enum.Enum):
    """How a run ended; ``value`` is what ``summary.json`` says."""

    COMPLETED = "completed"
    DIVERGED = "diverged"
    INTERRUPTED = "interrupted"

    @property
    def message(self) -> str:
        """One readable sentence."""
        return {
            Outcome.COMPLETED: "the run reached its end",
            Outcome.DIVERGED: (
                f"the run was stopped: state not finite, tilt above "
                f"{np.rad2deg(MAX_TILT):.0f} deg or position error above {MAX_POS_ERROR} m"
            ),
            Outcome.INTERRUPTED: "the run was interrupted before its end",
        }[self]


def exit_check(x: np.ndarray, pos_ref: np.ndarray) -> Outcome | None:
    """Outcome that ends the run at state ``x``, or None to go on.

    Parameters
    ----------
    x : ndarray, shape (12,)
        State after a plant step.
    pos_ref : ndarray, shape (3,)
        Reference position at the same time [m].
    """
    if not np.all(np.isfinite(x)):
        return Outcome.DIVERGED
    if max(abs(x[S.INDEX["phi"]]), abs(x[S.INDEX["theta"]])) > MAX_TILT:
        return Outcome.DIVERGED
    if np.linalg.norm(S.pos(x) - pos_ref) > MAX_POS_ERROR:
        return Outcome.DIVERGED
    return None
