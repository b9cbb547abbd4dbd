"""cross3 against numpy.cross (an independent implementation), bit for bit."""

import numpy as np
import pytest

from dmgplan.geometry.vectors import cross3, row_norms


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


@pytest.mark.parametrize("shape", [(3,), (40, 3), (5, 7, 3), (0, 3), (6, 2)])
@pytest.mark.parametrize("keepdims", [False, True])
def test_row_norms_equal_numpy_bitwise(shape, keepdims):
    rng = np.random.default_rng(5)
    for scale in (1e-8, 1.0, 1e9):
        x = rng.normal(size=shape) * scale
        got = row_norms(x, keepdims=keepdims)
        want = np.linalg.norm(x, axis=-1, keepdims=keepdims)
        assert np.shape(got) == np.shape(want)
        assert np.asarray(got).tobytes() == np.asarray(want).tobytes()


def test_row_norms_hand_values():
    assert row_norms([3, 4]) == 5.0
    assert row_norms([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]]).tolist() == [3.0, 0.0]
    assert row_norms([[-0.0, 0.0, 0.0]], keepdims=True).tolist() == [[0.0]]


def test_wrap_of_a_python_float_equals_numpy_mod_bitwise():
    from dmgplan.geometry.arcs import TWO_PI, wrap

    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(size=2000) * 20.0, [-1e-18, -0.0, 0.0, TWO_PI, -TWO_PI, 1e-300, -5e-324]])
    for v in values.tolist():
        want = np.mod(v, TWO_PI)
        want = 0.0 if want >= TWO_PI else float(want)
        got = wrap(v)
        assert type(got) is float
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), v
    assert wrap(-1e-18) == 0.0  # the float mod gives 2 pi, wrapped to 0


def test_unit_fractions_are_linspace_and_read_only():
    from dmgplan.geometry.vectors import unit_fractions

    for n in (1, 2, 3, 7, 10, 33, 250):
        f = unit_fractions(n)
        assert f.tobytes() == np.linspace(0.0, 1.0, n + 1).tobytes()
        assert f[0] == 0.0 and f[-1] == 1.0 and len(f) == n + 1
        assert unit_fractions(n) is f
        with pytest.raises(ValueError):
            f[0] = 1.0
    assert unit_fractions(4).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
