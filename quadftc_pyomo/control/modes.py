"""Mode switch of Fig. 1: FDI decisions (every Delta_FDI) become controller modes.

The FDI (:mod:`quadftc_pyomo.control.fdi`) says, every FDI period, whether a rotor is
stuck, which one (Table 1) and at what speed (43). :class:`ModeManager` turns
those samples into mode changes applied at control steps: Proposition 2, cases
2a (healthy -> fault) and 2b (new estimate for the same rotor), and a switch of
the stuck rotor. The attitude controller reads :class:`Mode` and runs the
healthy NMPC (19) or the fault NMPC (28) of the rotor it names.

Decisions: docs/fdi.md (D10 mode logic).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from ..physics.params import ROTORS, QuadParams
from .fdi import FDIOutput

log = logging.getLogger(__name__)

@dataclass(frozen=True)
class Mode:
    """Controller mode: healthy (``rotor is None``) or fault of ``rotor`` stuck.

    Attributes
    ----------
    rotor : int or None
        Stuck rotor 1..4, None when healthy.
    Omega_alpha_sq : float or None
        Estimated squared stuck speed used by the fault NMPC (28) and (24) [rpm^2].
    """

    rotor: int | None = None
    Omega_alpha_sq: float | None = None

    def __post_init__(self) -> None:
        if self.rotor is None:
            if self.Omega_alpha_sq is not None:
                raise ValueError("a healthy Mode has no Omega_alpha_sq")
        elif self.rotor not in ROTORS or self.Omega_alpha_sq is None:
            raise ValueError(
                f"fault Mode needs rotor in 1..4 and Omega_alpha_sq, got {self!r}"
            )

    @property
    def is_fault(self) -> bool:
        """True in a fault mode."""
        return self.rotor is not None


@dataclass(frozen=True)
class DetectionEvent:
    """One reconfiguration of the controller (D10).

    Attributes
    ----------
    t_detect : float
        First FDI sample over the threshold for this event [s].
    t_applied : float
        Control step at which the controller reconfigured [s].
    rotor : int
        Isolated rotor, 1..4.
    Omega_alpha_sq : float
        Estimate (43) applied [rpm^2].
    alpha_estimated : float
        sqrt(Omega_alpha_sq) / Omega_max [-], comparable with alpha of (9).
    case : str
        "2a" (from healthy), "2b" (re-estimate, same rotor), "switch" (other rotor).
    """

    t_detect: float
    t_applied: float
    rotor: int
    Omega_alpha_sq: float
    alpha_estimated: float
    case: str


class ModeManager:
    """Mode logic between the FDI (every Delta_FDI) and the controller (every Delta t).

    Rules (docs/fdi.md, D10):

    * :meth:`observe` every FDI sample, then :meth:`commit` at each control
      step before the NMPC solve. Samples with ``t <= t_applied`` of the last
      reconfiguration describe references sent before it and are ignored.
    * ``t_detect`` of an event is the first sample of the run of detected samples
      that led to it (a run may span control steps at which nothing was applied).
    * A detected sample with a consistent isolation sets the *pending decision*
      (rotor, estimate); later consistent samples before the commit overwrite it
      (freshest estimate). A detection is latched until the commit: samples
      below the threshold do not cancel it.
    * :meth:`commit` applies the pending decision: case "2a" from healthy,
      "2b" for the same rotor, "switch" for another rotor. All samples between
      two commits make at most one event, so one fault is not counted once per
      1 ms sample; a detection after a reconfiguration is a new event because
      its residual reflects the new references.
    * A detected sample without consistent isolation changes nothing; it is
      counted in :attr:`unisolated` (number of *samples*) and logged once per
      control step.

    Parameters
    ----------
    params : QuadParams

    Attributes
    ----------
    mode : Mode
        Current mode, healthy at start.
    events : list of DetectionEvent
        Reconfigurations applied, in order.
    unisolated : int
        Number of FDI samples with ||d|| > gamma but no consistent isolation.
    """

    def __init__(self, params: QuadParams) -> None:
        self.params = params
        self.mode = Mode()
        self.events: list[DetectionEvent] = []
        self.unisolated = 0
        self._t_applied = -math.inf
        self._t_first: float | None = None  # first sample of the current detection run
        self._pending: tuple[int, float] | None = None
        self._unisolated_step = 0

    def observe(self, out: FDIOutput) -> None:
        """Take one FDI sample into account (no mode change here).

        Parameters
        ----------
        out : FDIOutput
        """
        if out.t <= self._t_applied:
            return  # stale: residual of references sent before the last reconfiguration
        if not out.detected:
            if self._pending is None:
                self._t_first = None  # the run ended without a decision
            return
        if self._t_first is None:
            self._t_first = out.t
        if out.rotor is None:
            self.unisolated += 1
            self._unisolated_step += 1
            return
        assert out.Omega_alpha_sq is not None
        self._pending = (out.rotor, out.Omega_alpha_sq)

    def inform(self, t: float, rotor: int, Omega_alpha_sq: float) -> None:
        """The oracle baseline: the fault is known exactly at its onset ``t`` [s].

        Not the paper's scheme: it sets the pending decision as an ideal FDI
        would (no detection delay, exact stuck speed), applied at the next
        :meth:`commit` like any decision. Upper bound of what the FDI can give.
        """
        if rotor not in ROTORS:
            raise ValueError(f"rotor must be one of 1, 2, 3, 4, got {rotor!r}")
        self._t_first = float(t)
        self._pending = (int(rotor), float(Omega_alpha_sq))

    def discard(self) -> None:
        """Drop the pending decision unapplied, as if the samples since the last commit had
        not detected (the thrust-direction controller, while the gyro reads beyond its
        range, (TD6) of docs/thrust_direction.md). The paper's scheme never calls it."""
        self._pending = None
        self._t_first = None
        self._unisolated_step = 0

    def commit(self, t: float) -> DetectionEvent | None:
        """Apply the pending decision at control step ``t`` [s].

        Parameters
        ----------
        t : float
            Time of the control step, before the NMPC solve [s].

        Returns
        -------
        DetectionEvent or None
            The reconfiguration applied, or None if the mode is unchanged.
        """
        t = float(t)
        if self._pending is None and self._unisolated_step:
            log.info(
                "t = %.4f s: %d FDI samples over the threshold without consistent isolation; "
                "mode kept (%s)", t, self._unisolated_step, self.mode,
            )
        event = None
        if self._pending is not None:
            rotor, est = self._pending
            if not self.mode.is_fault:
                case = "2a"
            elif rotor == self.mode.rotor:
                case = "2b"
            else:
                case = "switch"
            assert self._t_first is not None
            event = DetectionEvent(
                t_detect=self._t_first,
                t_applied=t,
                rotor=rotor,
                Omega_alpha_sq=est,
                alpha_estimated=math.sqrt(est) / self.params.Omega_max,
                case=case,
            )
            self.mode = Mode(rotor, est)
            self.events.append(event)
            self._t_applied = t
            log.info("t = %.4f s: FDI event %s", t, event)
            self._t_first = None
        self._pending = None
        self._unisolated_step = 0
        return event
