"""The position part of the exit check: the distance to the reference, as a 3-D norm.

``test_ftc.py`` checks each axis against a zero reference, where the distance to the
reference and the distance to the origin are the same; here the reference is away
from the origin and the error is spread over the axes.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadftc_pyomo.loop.outcome import MAX_POS_ERROR, Outcome, exit_check
from quadftc_pyomo.physics import state as S


def _at(pos):
    return S.make_state(pos=np.asarray(pos, dtype=float))


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_the_error_is_measured_from_the_reference(axis):
    ref = np.array([7.0, -6.0, 8.0])  # every coordinate beyond MAX_POS_ERROR from 0
    near = ref.copy()
    near[axis] += 0.9 * MAX_POS_ERROR
    assert exit_check(_at(near), ref) is None  # far from the origin, near the reference
    far = ref.copy()
    far[axis] -= 1.1 * MAX_POS_ERROR
    assert exit_check(_at(far), ref) is Outcome.DIVERGED
    assert exit_check(_at(ref), ref) is None


def test_the_error_is_the_euclidean_distance():
    ref = np.array([1.0, 2.0, 3.0])
    each = 0.6 * MAX_POS_ERROR  # each axis within the limit, the distance 1.04 MAX_POS_ERROR
    assert exit_check(_at(ref + each), ref) is Outcome.DIVERGED
    assert exit_check(_at(ref + 0.55 * MAX_POS_ERROR), ref) is None  # 0.95 of the limit
