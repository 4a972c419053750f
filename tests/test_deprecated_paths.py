"""The six public names work without warnings; the old deep paths work for one release
with a DeprecationWarning naming the new path."""

import importlib
import warnings

import pytest

import quadftc_pyomo

OLD_PATHS = [  # (old module, name, new module)
    ("quadftc_pyomo.simulation", "simulate", "quadftc_pyomo.loop.simulation"),
    ("quadftc_pyomo.simulation", "ClosedLoop", "quadftc_pyomo.loop.simulation"),
    ("quadftc_pyomo.scenario", "load_scenario", "quadftc_pyomo.spec.scenario"),
    ("quadftc_pyomo.plant", "Plant", "quadftc_pyomo.physics.plant"),
    ("quadftc_pyomo.fdi", "FDI", "quadftc_pyomo.control.fdi"),
    ("quadftc_pyomo.fdi", "residual", "quadftc_pyomo.control.fdi"),
    ("quadftc_pyomo.fdi", "threshold", "quadftc_pyomo.control.fdi"),
    ("quadftc_pyomo.nmpc", "AttitudeController", "quadftc_pyomo.control.nmpc.controller"),
]


def test_the_public_names_work_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in quadftc_pyomo.__all__:
            assert getattr(quadftc_pyomo, name) is not None
        from quadftc_pyomo.runner import run

    assert quadftc_pyomo.run is run
    new = importlib.import_module("quadftc_pyomo.loop.simulation")
    assert quadftc_pyomo.simulate is new.simulate


@pytest.mark.parametrize(("old", "name", "new"), OLD_PATHS)
def test_an_old_path_warns_with_the_new_one_and_gives_the_same_object(old, name, new):
    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=f"use {new}.{name}"):
        obj = getattr(module, name)
    assert obj is getattr(importlib.import_module(new), name)


def test_from_import_of_an_old_path_warns():
    with pytest.warns(DeprecationWarning, match="quadftc_pyomo.control.fdi.FDI"):
        from quadftc_pyomo.fdi import FDI
    from quadftc_pyomo.control.fdi import FDI as new

    assert FDI is new


def test_an_unknown_name_of_an_old_path_is_an_attribute_error():
    import quadftc_pyomo.fdi as old

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AttributeError, match="no attribute 'nope'"):
            old.nope  # noqa: B018
