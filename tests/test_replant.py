"""The curated mutants survive a refactor: moved targets and renamed parameters (slow tier)."""

from __future__ import annotations

import pytest

from tests.support import replant


@pytest.mark.slow
def test_every_curated_mutant_is_planted_and_killed_after_a_refactor(capfd):
    assert replant.main() == 0
    out = capfd.readouterr().out
    assert "FAIL" not in out and f"{len(replant_mutants())} of" in out


def replant_mutants():
    from tests.support.curated_mutants import MUTANTS

    return MUTANTS
