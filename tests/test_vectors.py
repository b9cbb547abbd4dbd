"""cross3 against numpy.cross (an independent implementation), bit for bit."""

import numpy as np
import pytest

from dmgplan.geometry.vectors import cross3


@pytest.mark.parametrize("sa, sb", [((3,), (3,)), ((50, 3), (50, 3)), ((50, 3), (3,)), ((3,), (7, 3)),
                                    ((4, 1, 3), (1, 6, 3)), ((0, 3), (3,))])
def test_cross3_equals_numpy_bitwise(sa, sb):
    rng = np.random.default_rng(12)
    for scale in (1e-9, 1.0, 1e7):
        a = rng.normal(size=sa) * scale
        b = rng.normal(size=sb)
        got = cross3(a, b)
        want = np.cross(a, b)
        assert got.shape == want.shape
        assert got.tobytes() == want.tobytes()


def test_cross3_hand_values_and_integer_input():
    assert cross3([1, 0, 0], [0, 1, 0]).tolist() == [0.0, 0.0, 1.0]
    assert cross3([0, 0, 1], [1, 0, 0]).tolist() == [0.0, 1.0, 0.0]
    assert cross3([2.0, 3.0, 4.0], [5.0, 6.0, 7.0]).tolist() == [3 * 7 - 4 * 6, 4 * 5 - 2 * 7, 2 * 6 - 3 * 5]
    assert cross3([1, 2, 3], [4, 5, 6]).dtype == float
