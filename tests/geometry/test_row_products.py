"""``row_products`` (a product in blocks of rows) is ``A @ B.T`` to rounding, and always the same bits.

Shapes around the block size and its remainders, random values of several magnitudes (fixed seeds).
The reference is an exact sum of the three products per element (``math.fsum``), computed here; a dot
product of 3 terms rounded term by term is within 3 units in the last place of ``sum |a_k b_k|``
(Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., eq. 3.5: |error| <= gamma_3 sum |a_k b_k|).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmgplan.geometry.vectors import SINGLE_THREAD_PRODUCT, row_products

EPS = np.finfo(float).eps / 2  # unit roundoff
GAMMA3 = 3 * EPS / (1 - 3 * EPS)


def _exact(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    return np.array([[math.fsum(a * b for a, b in zip(ra, rb)) for rb in B] for ra in A])


def _shapes(m: int) -> list[int]:
    rows = max(2, SINGLE_THREAD_PRODUCT // m)
    return sorted({1, 2, rows, rows + 1, rows + 2, 2 * rows + 1, 3 * rows - 1, 571})


@pytest.mark.parametrize("m", [3, 300, 1836])
def test_blocks_are_the_product_to_rounding(m):
    rng = np.random.default_rng(m)
    for n in _shapes(m):
        A = rng.normal(size=(n, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(n, 1))
        B = rng.normal(size=(m, 3)) * 0.1
        got = row_products(A, B)
        assert got.shape == (n, m)
        # exact reference on a sample of rows (fsum per element is slow in Python)
        rows = rng.choice(n, size=min(n, 12), replace=False)
        ref = _exact(A[rows], B)
        bound = GAMMA3 * (np.abs(A[rows]) @ np.abs(B).T)
        assert np.all(np.abs(got[rows] - ref) <= bound)


@pytest.mark.parametrize("m", [300, 1836, 5000])
def test_the_same_arguments_give_the_same_bits(m):
    rng = np.random.default_rng(7 + m)
    for n in _shapes(m):
        A, B = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
        first = row_products(A, B)
        assert np.array_equal(first, row_products(A.copy(), B.copy()))


def test_a_small_product_is_the_product():
    A, B = np.arange(6.0).reshape(2, 3), np.arange(9.0).reshape(3, 3)
    assert np.array_equal(row_products(A, B), np.array([[5.0, 14, 23], [14, 50, 86]]))
