"""``row_products`` (a product in blocks of rows) equals the one product ``A @ B.T`` bit for bit.

The grid of Problem 1 relies on it: the blocks keep the products single-threaded, and the plans
must not change by a bit. Shapes around the block size and its remainders, random values of
several magnitudes (fixed seeds).
"""

from __future__ import annotations

import numpy as np
import pytest

from dmgplan.geometry.vectors import SINGLE_THREAD_PRODUCT, row_products


@pytest.mark.parametrize("m", [3, 300, 1836, 5000])
def test_blocks_give_the_one_products_bits(m):
    rng = np.random.default_rng(m)
    rows = max(2, SINGLE_THREAD_PRODUCT // m)
    for n in sorted({1, 2, rows, rows + 1, rows + 2, 2 * rows + 1, 3 * rows - 1, 571, 1836}):
        A = rng.normal(size=(n, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(n, 1))
        B = rng.normal(size=(m, 3)) * 0.1
        assert np.array_equal(row_products(A, B), A @ B.T)


def test_a_small_product_is_the_product():
    A, B = np.arange(6.0).reshape(2, 3), np.arange(9.0).reshape(3, 3)
    assert np.array_equal(row_products(A, B), A @ B.T)
