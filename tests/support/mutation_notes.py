"""One-line reasons for the mutants of ``make mutants`` that are not killed.

Keys are mutmut 3 mutant names. A reason is either the argument that the mutant
is equivalent (no input can tell it from the original) or the test that now
kills it; results/mutation.md prints it next to the survivor.
"""

_CC = "quadftc_pyomo.allocation.x_chebyshev_centre__mutmut_"
_NEW_TEST = ("killed now by tests/test_safe_command.py::"
             "test_chebyshev_centre_of_a_set_away_from_the_origin")

NOTES: dict[str, str] = {
    _CC + "4": _NEW_TEST + " (unscaled call)",
    _CC + "5": _NEW_TEST + " (scaled call)",
    _CC + "6": _NEW_TEST + " (unscaled call)",
    _CC + "7": _NEW_TEST + " (both calls)",
    _CC + "9": "equivalent: np.asarray of a float array or list of floats is float without dtype",
    _CC + "11": "equivalent: as _9, the dtype argument removed",
    _CC + "28": "equivalent: maximising 2 r instead of r has the same maximiser (the LP's x, r)",
    _CC + "33": _NEW_TEST + " (linprog's default bounds x >= 0 exclude the centre)",
    _CC + "44": "equivalent: scipy's linprog lower-cases the method name",
}
