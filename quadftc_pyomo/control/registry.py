"""Named controller configurations, and controllers named by their import path.

``controller.kind`` of a scenario is a name of :data:`CONTROLLERS` or the import path
``package.module:Class`` of a user's class implementing
:class:`~quadftc_pyomo.control.protocol.Controller` (docs/controllers.md). Importing a
module runs its code: name only modules you trust.

Each configuration is also a baseline of a campaign (``axes.baseline``): the scenario
keys it sets (:attr:`Configuration.keys`) are what a campaign writes into its cases. The
paper's baselines set ``fdi.mode`` (as campaigns did before the registry, so the case
hashes of existing stores are kept); a new configuration is one line of
:data:`CONTROLLERS`.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from ..errors import ScenarioError
from ..spec import kinds as spec_kinds
from .protocol import CHECK_OPTIONS, FACTORY, check_columns, missing_members

IMPORT_PATH = re.compile(spec_kinds.IMPORT_PATH)
"""``package.module:Class`` (the class may be nested: ``module:Outer.Inner``)."""


def _paper(scenario, params, *, omega0, trajectory, fdi_mode: str | None = None):
    from .ftc import FaultTolerantController

    if fdi_mode is not None:
        scenario = replace(scenario, fdi=replace(scenario.fdi, mode=fdi_mode))
    return FaultTolerantController.from_scenario(scenario, params, omega0=omega0,
                                                 trajectory=trajectory)


@dataclass(frozen=True)
class Configuration:
    """A named controller configuration.

    Attributes
    ----------
    name : str
    doc : str
        One line for docs/controllers.md and messages.
    build : callable
        ``build(scenario, params, *, omega0, trajectory) -> Controller``.
    keys : mapping
        Dotted scenario keys that select it (what a campaign baseline writes).
    """

    name: str
    doc: str
    build: Callable[..., Any]
    keys: Mapping[str, Any]


def _thrust_dir(fdi_mode: str | None) -> Callable[..., Any]:
    def build(scenario, params, *, omega0, trajectory):
        from .thrust_dir import ThrustDirController

        if fdi_mode is not None:
            scenario = replace(scenario, fdi=replace(scenario.fdi, mode=fdi_mode))
        return ThrustDirController.from_scenario(scenario, params, omega0=omega0,
                                                 trajectory=trajectory)

    return build


def _fixed(mode: str) -> Callable[..., Any]:
    def build(scenario, params, *, omega0, trajectory):
        return _paper(scenario, params, omega0=omega0, trajectory=trajectory, fdi_mode=mode)

    return build


CONTROLLERS: dict[str, Configuration] = {c.name: c for c in (
    Configuration("paper", "the paper's FTC (FaultTolerantController); `fdi.mode` says what "
                  "its FDI does", _paper, {"fdi.mode": "paper"}),
    Configuration("no_ftc", "the paper's controller, its FDI only observing (no "
                  "reconfiguration)", _fixed("observe"), {"fdi.mode": "observe"}),
    Configuration("oracle", "the paper's controller told each fault exactly at its onset",
                  _fixed("oracle"), {"fdi.mode": "oracle"}),
    Configuration("thrust_dir", "the paper's FTC with the thrust-direction fault mode "
                  "(docs/thrust_direction.md); its FDI isolates", _thrust_dir(None),
                  {"controller.kind": "thrust_dir"}),
    Configuration("thrust_dir_oracle", "the thrust-direction controller told each fault "
                  "exactly at its onset", _thrust_dir("oracle"),
                  {"controller.kind": "thrust_dir_oracle"}),
)}  # fmt: skip
"""The named configurations: ``controller.kind`` and campaign baselines (their names are
also :data:`quadftc_pyomo.spec.kinds.ControllerName`, which the scenario schema reads)."""

DEFAULT = "paper"


class ControllerImportError(ValueError):
    """An import path that does not name a usable controller class (message: one line)."""


def is_import_path(kind: str) -> bool:
    return isinstance(kind, str) and IMPORT_PATH.fullmatch(kind) is not None


def import_class(path: str) -> type:
    """The class ``package.module:Class`` names, checked for the protocol's methods.

    Raises
    ------
    ControllerImportError
        The module cannot be imported (or fails while importing), it has no such
        attribute, or the attribute is not a class with the protocol's methods and
        ``from_scenario``.
    """
    module_name, _, qual = path.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise ControllerImportError(
            f"cannot import module {module_name!r} ({exc}); it must be importable where the "
            f"run is made (installed, or on PYTHONPATH; docs/controllers.md)") from None
    except (Exception, SystemExit) as exc:  # the module's own code failed (or exited)
        raise ControllerImportError(f"importing module {module_name!r} failed: "
                                    f"{type(exc).__name__}: {exc}") from None
    for part in qual.split("."):
        if not hasattr(obj, part):
            raise ControllerImportError(f"module {module_name!r} has no {qual!r}")
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise ControllerImportError(f"{path} is not a class; got {type(obj).__name__}")
    lacks = missing_members(obj, methods_only=True)
    if not callable(getattr(obj, FACTORY, None)):
        lacks.append(FACTORY)
    if lacks:
        raise ControllerImportError(
            f"{path} does not implement the Controller protocol: lacks {', '.join(lacks)} "
            f"(docs/controllers.md)")
    return obj


def check_kind(kind: str, options: Mapping[str, Any]) -> tuple[str, str] | None:
    """(key, problem) of ``controller.kind`` and ``controller.options``, or None.

    A user's class is imported here (its module's code runs) and checks its own options.
    """
    if kind in CONTROLLERS:
        if options:
            return "controller.options", (f"controller.kind {kind} takes no options; got "
                                          f"{', '.join(map(str, options))}")
        return None
    try:
        cls = import_class(kind)
    except ControllerImportError as exc:
        return "controller.kind", str(exc)
    check = getattr(cls, CHECK_OPTIONS, None)
    if check is None:
        if options:
            return "controller.options", (f"{kind} takes no options (it has no "
                                          f"{CHECK_OPTIONS}); got {', '.join(map(str, options))}")
        return None
    try:
        check(dict(options))
    except (ValueError, TypeError, KeyError) as exc:  # the class refuses the options
        text = " ".join(str(exc).split()) or type(exc).__name__
        return "controller.options", text
    except Exception as exc:  # the class's own check failed: its error, on one line
        text = " ".join(str(exc).split())
        return "controller.options", (f"{kind}.{CHECK_OPTIONS} failed: "
                                      f"{type(exc).__name__}{': ' + text if text else ''}")
    return None


def build_controller(scenario, params, *, omega0, trajectory):
    """The controller ``scenario.controller.kind`` names, built for the run.

    Raises
    ------
    ScenarioError
        A user's class that fails to import, or whose instance lacks the protocol's
        members or the loop's log columns (naming the scenario file and
        ``controller.kind``; the CLI prints it on one line and exits 2).
    """
    kind = scenario.controller.kind
    entry = CONTROLLERS.get(kind)
    if entry is not None:
        return entry.build(scenario, params, omega0=omega0, trajectory=trajectory)
    try:
        cls = import_class(kind)
    except ControllerImportError as exc:
        raise ScenarioError(scenario.source or "<scenario>", "controller.kind", str(exc)) from None
    try:
        ctrl = getattr(cls, FACTORY)(scenario, params, omega0=omega0, trajectory=trajectory)
    except Exception as exc:  # the user's factory failed: name it, on one line
        text = " ".join(str(exc).split())
        raise ScenarioError(scenario.source or "<scenario>", "controller.kind",
                            f"{kind}.{FACTORY} failed: {type(exc).__name__}"
                            f"{': ' + text if text else ''}") from None
    lacks = missing_members(ctrl)
    problem = (f"{kind}.{FACTORY} returned an object that lacks {', '.join(lacks)} of the "
               f"Controller protocol" if lacks else check_columns(ctrl.log_columns))
    if problem:
        raise ScenarioError(scenario.source or "<scenario>", "controller.kind",
                            f"{kind}: {problem}")
    return ctrl


def baseline_keys(name: str) -> dict:
    """The scenario keys of a campaign baseline: a configuration's, or an import path's."""
    if name in CONTROLLERS:
        return dict(CONTROLLERS[name].keys)
    return {"controller.kind": name}


def baseline_of(resolved: Mapping[str, Any]) -> str:
    """The baseline name of a resolved scenario (its ``controller.kind`` if not ``paper``,
    else the configuration its ``fdi.mode`` selects)."""
    kind = resolved.get("controller", {}).get("kind", DEFAULT)
    if kind != DEFAULT:
        return kind
    mode = resolved.get("fdi", {}).get("mode", "paper")
    for c in CONTROLLERS.values():
        if c.keys == {"fdi.mode": mode}:
            return c.name
    return kind
