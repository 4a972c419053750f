"""Test suite of quadftc_pyomo (layers: analytic, model structure, closed loop, CLI)."""
