"""quadftc_pyomo: hierarchical fault-tolerant control of a quadcopter under a stuck rotor.

Reproduces "Hierarchical Control of a Quadcopter under Stuck Actuator Fault":
a feedback-linearisation position controller (17), attitude NMPCs in Pyomo
(19)-(28) solved with IPOPT, a speed calculator (21)-(26) and an FDI module
(29)-(43).
"""

__version__ = "0.1.0"

_EXPORTS = {
    "FaultTolerantController": "control.ftc",
    "Measurement": "physics.sensors",
    "QuadParams": "physics.params",
    "load_scenario": "spec.scenario",
    "simulate": "loop.simulation",
    "run": "runner",
}
"""Public names, imported on first use (``import quadftc_pyomo`` stays light)."""

__all__ = ["__version__", *_EXPORTS]


def _public(module) -> dict[str, object]:
    """The public names of ``module`` (its ``__all__``, else what it defines, not what it
    imports), each mapped to ``module``: what a deprecated path forwards."""
    import types

    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items() if not n.startswith("_")
                 and not isinstance(v, types.ModuleType)
                 and getattr(v, "__module__", module.__name__) == module.__name__]
    return {n: module for n in names}


def _moved(old: str, new: dict[str, object]):
    """``__getattr__`` of a deprecated module path ``old``: each name of ``new`` (name ->
    the module now holding it) is returned with a DeprecationWarning naming the new path.

    The paths of before the layout by role (``quadftc_pyomo.simulation``, ...) are kept
    this way for one release; see docs/architecture.md.
    """

    def getattr_(name: str):
        if name not in new:
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        module = new[name]
        import warnings

        warnings.warn(f"{old}.{name} is deprecated: use {module.__name__}.{name}",
                      DeprecationWarning, stacklevel=2)
        return getattr(module, name)

    return getattr_


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
