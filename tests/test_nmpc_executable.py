"""The rebuild path through Pyomo's SolverFactory('ipopt') and an ``ipopt`` executable.

No real executable exists here, so a stand-in speaking the AMPL protocol
(tests/support/ipopt_shim.py, over casadi's IPOPT) is put on PATH
(tests/support/ipopt_exe.py): this exercises the route a user with
`idaes get-extensions` or conda would take.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from quadftc_pyomo.control.nmpc.factory import make_solver
from quadftc_pyomo.control.nmpc.model import build_fault_model, build_healthy_model
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.spec.config import IpoptSettings, fault_nmpc_defaults, healthy_nmpc_defaults

from .support import ipopt_exe
from .test_nmpc_solvers import _agree

P = QuadParams()


@pytest.fixture
def ipopt_on_path(tmp_path):
    with ipopt_exe.ipopt_on_path(tmp_path) as exe:
        yield exe


def test_rebuild_uses_the_executable_and_agrees_with_persistent(ipopt_on_path):
    rb = make_solver("rebuild", P, build_healthy_model(P, healthy_nmpc_defaults()),
                     IpoptSettings())
    assert rb.use_exe
    assert rb.info["route"] == "Pyomo SolverFactory('ipopt') executable"
    assert Path(rb.info["ipopt_path"]).resolve() == ipopt_on_path.resolve()
    assert "3.14" in rb.info["ipopt_version"]
    ps = make_solver("persistent", P, build_healthy_model(P, healthy_nmpc_defaults()),
                     IpoptSettings())
    _agree([ps, rb], np.random.default_rng(7), n_cases=1)  # each solve starts an interpreter


@pytest.mark.slow
def test_executable_route_fault_model(ipopt_on_path):
    rb = make_solver("rebuild", P, build_fault_model(P, fault_nmpc_defaults(), 4),
                     IpoptSettings())
    ps = make_solver("persistent", P, build_fault_model(P, fault_nmpc_defaults(), 4),
                     IpoptSettings())
    assert rb.use_exe
    _agree([ps, rb], np.random.default_rng(8), n_cases=1)


def test_executable_route_reports_an_unconverged_solve(ipopt_on_path):
    rb = make_solver("rebuild", P, build_healthy_model(P, healthy_nmpc_defaults()),
                     IpoptSettings(max_iter=1))
    r = rb.solve(np.array([0.3, -0.2, 0.1]), np.array([1.0, -1.0, 0.5]),
                 np.array([-0.2, 0.2, 0.0]), P.m * P.g, np.zeros(3))
    assert not r.ok and not r.converged
    assert "maxIterations" in r.status or "iteration" in r.status.lower()
