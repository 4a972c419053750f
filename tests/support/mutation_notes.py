"""One-line reasons for the mutants of ``make mutants`` that are not killed.

Keys are mutmut 3 mutant names. A reason is either the argument that the mutant
is equivalent (no input can tell it from the original) or the test that now
kills it; results/mutation.md prints it next to the survivor.
"""

NOTES: dict[str, str] = {}
