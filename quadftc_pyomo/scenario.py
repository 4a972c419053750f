"""Scenario block: read, validate and write scenario YAML files.

A scenario file (schema: docs/scenario.md) loads into the frozen dataclasses of
:mod:`quadftc_pyomo.config`. Every problem -- missing or unreadable file, YAML
syntax, unknown key, wrong type, value out of range -- raises
:class:`~quadftc_pyomo.errors.ScenarioError` naming the file, the dotted key
(``faults[1].alpha``) and what is allowed, so no traceback reaches the user.

Weights are keyed by axis name (``phi``, ``theta``, ``psi``) and gains by
position axis (``x``, ``y``, ``z``), never by position in a list (house style).
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Callable, Mapping
from typing import Any, NoReturn

import yaml

from . import __version__
from .atomic import atomic_write_text
from .config import (
    HOLD,
    ControllerSettings,
    FaultEvent,
    FDISettings,
    IpoptSettings,
    NMPCSettings,
    NoiseSettings,
    PositionGains,
    Rates,
    Scenario,
    TrajectorySettings,
    fault_nmpc_defaults,
    healthy_nmpc_defaults,
)
from .errors import ScenarioError

__all__ = ["load_scenario", "scenario_from_dict", "scenario_to_dict", "dump_scenario"]

NAME_RE = re.compile(r"[A-Za-z0-9_-]+")
MAX_DURATION = 600.0  # [s] longest run accepted (documented choice, docs/scenario.md)
HEALTHY_AXES = ("phi", "theta", "psi")  # (19): roll, pitch, yaw controlled
FAULT_AXES = ("phi", "theta")  # (28): yaw uncontrolled under fault
POSITION_AXES = ("x", "y", "z")
TRAJECTORY_KINDS = ("paper", "hover")
SOLVERS = ("persistent", "rebuild")
INVERSION_RATES = ("position", "attitude")  # D14: where the FL inversion (1b)-(2) is redone
AXIS_HINTS = {"roll": "phi", "pitch": "theta", "yaw": "psi"}


# --------------------------------------------------------------------- YAML
class _Loader(yaml.SafeLoader):
    """Safe loader that also reads ``1e-8`` as a number and rejects duplicate keys.

    PyYAML follows YAML 1.1, where ``1e-8`` (no dot) is a string; YAML 1.2 and
    every user read it as a float.
    """


_Loader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> dict:
    seen: set = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
        except TypeError:  # unhashable key: construct_mapping reports it
            continue
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


_Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)


# --------------------------------------------------------- check primitives
def _kind(value: Any) -> str:
    """Readable type of a YAML value, for messages."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    return f"a {type(value).__name__} ({value!r})"


def _join(key: str, sub: str | int) -> str:
    if isinstance(sub, int):
        return f"{key}[{sub}]"
    return f"{key}.{sub}" if key else sub


class _Checker:
    """Validation helpers bound to one file name."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str) -> NoReturn:
        raise ScenarioError(self.file, key, problem)

    def mapping(self, key: str, value: Any, allowed: tuple[str, ...],
                required: tuple[str, ...] = (), notes: Mapping[str, str] | None = None) -> Mapping:
        """Check ``value`` is a mapping with only ``allowed`` keys and all ``required`` ones."""
        what = key or "the top level"
        if not isinstance(value, Mapping):
            self.fail(key, f"{what} must be a mapping with keys {', '.join(allowed)}; "
                           f"got {_kind(value)}")
        for k in value:
            if k in allowed:
                continue
            name = str(k)
            if notes and name in notes:  # a specific reason replaces the suggestion
                msg = f"unknown key ({notes[name]});"
            else:
                guess = AXIS_HINTS.get(name.lower())
                if guess not in allowed:
                    close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
                    guess = close[0] if close else None
                msg = f"unknown key; did you mean {guess!r}?" if guess else "unknown key;"
            self.fail(_join(key, name), f"{msg} allowed keys: {', '.join(allowed)}")
        for k in required:
            if k not in value:
                self.fail(_join(key, k), f"missing required key {k!r} in {what}")
        return value

    def number(self, key: str, value: Any, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
        """A finite real number in the interval given by ``lo``, ``hi`` (open or closed)."""
        if lo is None and hi is None:
            what = "a finite number" + (f" [{unit}]" if unit else "")
        else:
            a = "-inf" if lo is None else f"{lo:g}"
            b = "inf" if hi is None else f"{hi:g}"
            what = (f"a number in {'(' if lo_open or lo is None else '['}{a}, {b}"
                    f"{')' if hi_open or hi is None else ']'}" + (f" {unit}" if unit else ""))
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be {what}; got {_kind(value)}")
        x = float(value)
        bad = not math.isfinite(x)
        bad = bad or (lo is not None and (x <= lo if lo_open else x < lo))
        bad = bad or (hi is not None and (x >= hi if hi_open else x > hi))
        if bad:
            self.fail(key, f"must be {what}; got {_kind(value)}")
        return x

    def opt(self, m: Mapping, key: str, name: str, default: Any, check: Callable, *args) -> Any:
        """``check(key.name, m[name], *args)`` if ``name`` is given in ``m``, else ``default``."""
        return check(_join(key, name), m[name], *args) if name in m else default

    def integer(self, key: str, value: Any, lo: int, hi: int | None = None) -> int:
        """An integer (not a boolean, not 5.0) in ``lo..hi``."""
        rng = f"an integer in {lo}..{hi}" if hi is not None else f"an integer >= {lo}"
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be {rng}; got {_kind(value)}")
        if value < lo or (hi is not None and value > hi):
            self.fail(key, f"must be {rng}; got {value!r}")
        return int(value)

    def choice(self, key: str, value: Any, allowed: tuple[str, ...]) -> str:
        if not isinstance(value, str) or value not in allowed:
            self.fail(key, f"must be one of {', '.join(allowed)}; got {_kind(value)}")
        return value

    def string(self, key: str, value: Any) -> str:
        if not isinstance(value, str):
            self.fail(key, f"must be a string; got {_kind(value)}")
        return value

    def boolean(self, key: str, value: Any) -> bool:
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false; got {_kind(value)}")
        return value

    def axes(self, key: str, value: Any, axes: tuple[str, ...], defaults: tuple[float, ...],
             check: Callable[[str, Any], float], notes: Mapping[str, str] | None = None,
             ) -> tuple[float, ...]:
        """Per-axis values keyed by name; missing axes take ``defaults``."""
        if isinstance(value, list | tuple):
            self.fail(key, f"must be a mapping keyed by axis name ({', '.join(axes)}), "
                           "not a list: values are named, never positional")
        m = self.mapping(key, value, axes, notes=notes)
        return tuple(
            check(_join(key, a), m[a]) if a in m else d for a, d in zip(axes, defaults, strict=True)
        )


# ----------------------------------------------------------------- sections
def _rates(c: _Checker, data: Any) -> Rates:
    names = ("plant_hz", "attitude_hz", "position_hz", "fdi_hz")
    m = c.mapping("rates", data, names)
    d = Rates()
    v = {n: c.opt(m, "rates", n, getattr(d, n), c.number, 0.0, None, True, False, "Hz")
         for n in names}
    for fast, slow in (("plant_hz", "attitude_hz"), ("plant_hz", "fdi_hz"),
                       ("attitude_hz", "position_hz")):
        ratio = v[fast] / v[slow]
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            c.fail(f"rates.{slow}", f"{fast} ({v[fast]:g} Hz) must be an integer multiple of "
                                    f"{slow} ({v[slow]:g} Hz); the ratio is {ratio:.6g}")
    return Rates(**v)


def _trajectory(c: _Checker, data: Any) -> TrajectorySettings:
    m = c.mapping("trajectory", data, ("kind", "params"))
    kind = c.choice("trajectory.kind", m.get("kind", "paper"), TRAJECTORY_KINDS)
    params = m.get("params", {})
    if kind == "paper":
        if params not in ({}, None):
            c.fail("trajectory.params", "kind 'paper' takes no params (remove the key)")
        return TrajectorySettings(kind="paper", params={})
    if "params" not in m:
        c.fail("trajectory.params", "kind 'hover' needs params: {position: [x, y, z]} in m")
    p = c.mapping("trajectory.params", params, ("position",), required=("position",))
    pos = p["position"]
    if not isinstance(pos, list | tuple) or len(pos) != 3:
        c.fail("trajectory.params.position", f"must be a list of 3 numbers [x, y, z] in m; "
                                             f"got {_kind(pos)}")
    xyz = tuple(c.number(f"trajectory.params.position[{j}]", x, unit="m")
                for j, x in enumerate(pos))
    return TrajectorySettings(kind="hover", params={"position": xyz})


def _nmpc(c: _Checker, key: str, data: Any, dt: float, healthy: bool) -> NMPCSettings:
    d = healthy_nmpc_defaults() if healthy else fault_nmpc_defaults()
    axes = HEALTHY_AXES if healthy else FAULT_AXES
    notes = None if healthy else {"psi": "yaw is not controlled under fault, paper (28)"}
    m = c.mapping(key, data, ("horizon", "Q_eta", "Q_dtau"))

    def weight(k: str, v: Any) -> float:
        return c.number(k, v, lo=0.0)

    horizon = c.opt(m, key, "horizon", d.horizon, c.integer, 1, 100)
    q_eta = c.axes(f"{key}.Q_eta", m.get("Q_eta", {}), axes, d.Q_eta, weight, notes)
    q_dtau = c.axes(f"{key}.Q_dtau", m.get("Q_dtau", {}), axes, d.Q_dtau, weight, notes)
    return NMPCSettings(horizon=horizon, Q_eta=q_eta, Q_dtau=q_dtau, dt=dt)


def _ipopt(c: _Checker, data: Any) -> IpoptSettings:
    m = c.mapping("controller.ipopt", data, ("max_iter", "tol", "acceptable_tol", "print_level"))
    d = IpoptSettings()
    k = "controller.ipopt"
    return IpoptSettings(
        max_iter=c.opt(m, k, "max_iter", d.max_iter, c.integer, 1, 10000),
        tol=c.opt(m, k, "tol", d.tol, c.number, 0.0, 1.0, True, True),
        acceptable_tol=c.opt(m, k, "acceptable_tol", d.acceptable_tol, c.number, 0.0, 1.0,
                             True, True),
        print_level=c.opt(m, k, "print_level", d.print_level, c.integer, 0, 12),
    )


def _hover_thrust_ratio() -> float:
    """m g / (4 K_T Omega_max^2) of the paper's vehicle (~0.449)."""
    from .params import QuadParams

    p = QuadParams()
    return p.m * p.g / p.T_max


def _position(c: _Checker, data: Any) -> PositionGains:
    key = "controller.position"
    m = c.mapping(key, data, ("kp", "kd", "eps_max_deg", "T_max_ratio", "inversion"))
    d = PositionGains()

    def gain(k: str, v: Any) -> float:
        return c.number(k, v, lo=0.0, lo_open=True)

    kp = c.axes(f"{key}.kp", m.get("kp", {}), POSITION_AXES, d.kp, gain)
    kd = c.axes(f"{key}.kd", m.get("kd", {}), POSITION_AXES, d.kd, gain)
    eps = d.eps_max
    if "eps_max_deg" in m:
        eps = math.radians(c.number(f"{key}.eps_max_deg", m["eps_max_deg"], 0.0, 90.0, True, True,
                                    "deg"))
    t_max = c.opt(m, key, "T_max_ratio", d.T_max_ratio, c.number, 0.0, 1.0, True)
    if "T_max_ratio" in m:
        hover = _hover_thrust_ratio()
        if t_max <= hover:
            c.fail(f"{key}.T_max_ratio", f"must be in ({hover:.4f}, 1]: above the hover thrust "
                                         f"m g / (4 K_T Omega_max^2) = {hover:.4f} of the "
                                         f"paper's vehicle, or it cannot hold altitude; "
                                         f"got {t_max:g}")
    inversion = c.opt(m, key, "inversion", d.inversion, c.choice, INVERSION_RATES)
    return PositionGains(kp=kp, kd=kd, eps_max=eps, T_max_ratio=t_max,  # type: ignore[arg-type]
                         inversion=inversion)


def _controller(c: _Checker, data: Any, dt: float) -> ControllerSettings:
    m = c.mapping("controller", data, ("solver", "healthy", "fault", "ipopt", "position"))
    return ControllerSettings(
        solver=c.opt(m, "controller", "solver", "persistent", c.choice, SOLVERS),
        healthy=_nmpc(c, "controller.healthy", m.get("healthy", {}), dt, healthy=True),
        fault=_nmpc(c, "controller.fault", m.get("fault", {}), dt, healthy=False),
        ipopt=_ipopt(c, m.get("ipopt", {})),
        position=_position(c, m.get("position", {})),
    )


def _fdi(c: _Checker, data: Any) -> FDISettings:
    m = c.mapping("fdi", data, ("enabled", "beta"))
    d = FDISettings()
    return FDISettings(
        enabled=c.opt(m, "fdi", "enabled", d.enabled, c.boolean),
        beta=c.opt(m, "fdi", "beta", d.beta, c.number, 0.0, 1.0, True, True),
    )


def _noise(c: _Checker, data: Any) -> NoiseSettings:
    m = c.mapping("noise", data, ("gyro_std", "seed"))
    d = NoiseSettings()
    return NoiseSettings(
        gyro_std=c.opt(m, "noise", "gyro_std", d.gyro_std, c.number, 0.0, None, False, False,
                       "rad/s"),
        seed=c.opt(m, "noise", "seed", d.seed, c.integer, 0, 2**32 - 1),
    )


def _faults(c: _Checker, data: Any, duration: float) -> tuple[FaultEvent, ...]:
    if not isinstance(data, list | tuple):
        c.fail("faults", f"must be a list of {{t, rotor, alpha}} events (write `faults: []` "
                         f"for none); got {_kind(data)}")
    events: list[FaultEvent] = []
    for j, item in enumerate(data):
        key = f"faults[{j}]"
        m = c.mapping(key, item, ("t", "rotor", "alpha"), required=("t", "rotor", "alpha"))
        t = c.number(f"{key}.t", m["t"], 0.0, duration, hi_open=True, unit="s (duration)")
        if events and t <= events[-1].t:
            c.fail(f"{key}.t", f"fault times must increase strictly; {t:g} s is not after "
                               f"faults[{j - 1}].t = {events[-1].t:g} s")
        rotor = c.integer(f"{key}.rotor", m["rotor"], 1, 4)
        a = m["alpha"]
        if isinstance(a, str):
            if a != HOLD:
                c.fail(f"{key}.alpha", f"must be a number in [0, 1] (fraction of Omega_max) "
                                       f"or {HOLD!r}; got {_kind(a)}")
            alpha: float | str = HOLD
        elif isinstance(a, bool) or not isinstance(a, int | float) or not 0.0 <= a <= 1.0:
            c.fail(f"{key}.alpha", f"must be a number in [0, 1] (fraction of Omega_max) "
                                   f"or {HOLD!r}; got {_kind(a)}")
        else:
            alpha = float(a)
        events.append(FaultEvent(t=t, rotor=rotor, alpha=alpha))
    return tuple(events)


# --------------------------------------------------------------- public API
TOP_KEYS = ("name", "description", "duration", "rates", "trajectory", "controller", "fdi",
            "noise", "faults")


def scenario_from_dict(data: dict, source: str = "<dict>") -> Scenario:
    """Validate a scenario given as nested mappings (the YAML schema) and build it.

    Parameters
    ----------
    data : dict
        The parsed YAML document; see docs/scenario.md for the schema.
    source : str
        Name used in error messages and stored as :attr:`Scenario.source`.

    Returns
    -------
    Scenario
        With every default filled in; ``NMPCSettings.dt`` = 1 / ``attitude_hz`` [s].

    Raises
    ------
    ScenarioError
        On any departure from the schema, naming ``source``, the dotted key and
        the allowed values or range.
    """
    c = _Checker(source)
    m = c.mapping("", data, TOP_KEYS, required=("name", "duration"))
    name = c.string("name", m["name"])
    if not NAME_RE.fullmatch(name):
        c.fail("name", f"must match [A-Za-z0-9_-]+ (it names the results folder); got {name!r}")
    description = c.opt(m, "", "description", "", c.string)
    duration = c.number("duration", m["duration"], 0.0, MAX_DURATION, lo_open=True, unit="s")
    rates = _rates(c, m.get("rates", {}))
    return Scenario(
        name=name,
        duration=duration,
        description=description,
        rates=rates,
        trajectory=_trajectory(c, m.get("trajectory", {})),
        controller=_controller(c, m.get("controller", {}), rates.dt_attitude),
        fdi=_fdi(c, m.get("fdi", {})),
        faults=_faults(c, m.get("faults", []), duration),
        noise=_noise(c, m.get("noise", {})),
        source=source,
    )


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read, validate and build the scenario in a YAML file.

    Parameters
    ----------
    path : str or path-like
        The scenario file. Stored as :attr:`Scenario.source`.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, not UTF-8, not YAML, empty, not a
        mapping, or does not follow the schema of docs/scenario.md.
    """
    file = os.fspath(path)
    c = _Checker(file)
    try:
        with open(file, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        c.fail("", "file not found")
    except IsADirectoryError:
        c.fail("", "is a directory, not a scenario file")
    except UnicodeDecodeError as exc:
        c.fail("", f"not UTF-8 text ({exc.reason} at byte {exc.start})")
    except OSError as exc:
        c.fail("", f"cannot read file: {exc.strerror or exc}")
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 -- _Loader is a SafeLoader
    except yaml.MarkedYAMLError as exc:
        what = "YAML error" if isinstance(exc, yaml.constructor.ConstructorError) else \
            "YAML syntax error"
        mark, cmark = exc.problem_mark, exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        ctx = ""
        if exc.context:
            ctx = f" ({exc.context}" + (f" started at line {cmark.line + 1})" if cmark else ")")
        c.fail("", f"{what}{where}: {exc.problem}{ctx}")
    except yaml.YAMLError as exc:
        c.fail("", f"YAML error: {exc}")
    if data is None:
        c.fail("", "file is empty; a scenario needs at least 'name' and 'duration'")
    if not isinstance(data, dict):
        c.fail("", f"the top level must be a mapping of keys ({', '.join(TOP_KEYS)}); "
                   f"got {_kind(data)}")
    return scenario_from_dict(data, source=file)


def _degrees(rad: float) -> float:
    """rad -> deg, rounded to 12 digits when that reads back to the same rad (30, not 30.000..4)."""
    deg = math.degrees(rad)
    short = float(f"{deg:.12g}")
    return short if math.radians(short) == rad else deg


def scenario_to_dict(sc: Scenario) -> dict:
    """The resolved scenario (every default filled in) in the YAML schema.

    ``scenario_from_dict(scenario_to_dict(sc), sc.source) == sc``. ``source`` and
    ``NMPCSettings.dt`` are not keys of the schema (dt follows from ``attitude_hz``).

    Parameters
    ----------
    sc : Scenario

    Returns
    -------
    dict
        Plain dicts, lists, str, float, int and bool only (safe to YAML-dump).
    """
    ctrl = sc.controller

    def nmpc(s: NMPCSettings, axes: tuple[str, ...]) -> dict:
        return {
            "horizon": int(s.horizon),
            "Q_eta": {a: float(q) for a, q in zip(axes, s.Q_eta, strict=True)},
            "Q_dtau": {a: float(q) for a, q in zip(axes, s.Q_dtau, strict=True)},
        }

    traj: dict[str, Any] = {"kind": sc.trajectory.kind}
    if sc.trajectory.params:
        traj["params"] = {k: [float(x) for x in v] if isinstance(v, list | tuple) else v
                          for k, v in sc.trajectory.params.items()}
    pos = ctrl.position
    return {
        "name": sc.name,
        "description": sc.description,
        "duration": float(sc.duration),
        "rates": {n: float(getattr(sc.rates, n))
                  for n in ("plant_hz", "attitude_hz", "position_hz", "fdi_hz")},
        "trajectory": traj,
        "controller": {
            "solver": ctrl.solver,
            "healthy": nmpc(ctrl.healthy, HEALTHY_AXES),
            "fault": nmpc(ctrl.fault, FAULT_AXES),
            "ipopt": {"max_iter": int(ctrl.ipopt.max_iter), "tol": float(ctrl.ipopt.tol),
                      "acceptable_tol": float(ctrl.ipopt.acceptable_tol),
                      "print_level": int(ctrl.ipopt.print_level)},
            "position": {
                "kp": {a: float(k) for a, k in zip(POSITION_AXES, pos.kp, strict=True)},
                "kd": {a: float(k) for a, k in zip(POSITION_AXES, pos.kd, strict=True)},
                "eps_max_deg": _degrees(pos.eps_max),
                "T_max_ratio": float(pos.T_max_ratio),
                "inversion": pos.inversion,
            },
        },
        "fdi": {"enabled": bool(sc.fdi.enabled), "beta": float(sc.fdi.beta)},
        "noise": {"gyro_std": float(sc.noise.gyro_std), "seed": int(sc.noise.seed)},
        "faults": [
            {"t": float(f.t), "rotor": int(f.rotor),
             "alpha": f.alpha if f.alpha == HOLD else float(f.alpha)}
            for f in sc.faults
        ],
    }


def _display_path(source: str) -> str:
    """``source`` relative to the working directory when inside it (stable in results/)."""
    if not source:
        return "<unknown>"
    rel = os.path.relpath(os.path.abspath(source))
    return source if rel.startswith("..") else rel


def dump_scenario(sc: Scenario, path: str | os.PathLike) -> None:
    """Write the resolved scenario as YAML, atomically (temp file + ``os.replace``).

    Parameters
    ----------
    sc : Scenario
    path : str or path-like
        Destination; its folder must exist. Read back by :func:`load_scenario`.
    """
    dest = os.fspath(path)
    header = (f"# Resolved scenario (all defaults filled in), written by quadftc_pyomo "
              f"{__version__}\n# from {_display_path(sc.source)}. Schema: docs/scenario.md\n")
    text = header + yaml.safe_dump(scenario_to_dict(sc), sort_keys=False,
                                   default_flow_style=False, allow_unicode=True)
    atomic_write_text(dest, text)
