"""Small-array helpers with less call overhead than the general numpy routines.

The planner takes cross products of a few 3-vectors at a time, thousands of times per batch;
:func:`numpy.cross` spends most of that time on argument handling (axis moves, broadcasting
checks). :func:`cross3` computes the same components with the same floating-point operations
(``a1 b2 - a2 b1``, ``a2 b0 - a0 b2``, ``a0 b1 - a1 b0``: one product, one product, one
difference each), so its results are bit-identical to :func:`numpy.cross`.

:func:`sorted_unique` is :func:`numpy.unique` without its check for masked arrays, whose first use
imports ``numpy.ma`` (some 30 ms of a command's start-up).
"""

from __future__ import annotations

import numpy as np


def cross3(a, b) -> np.ndarray:
    """Cross product ``a x b`` of 3-vectors along the last axis, broadcasting leading axes.

    Parameters
    ----------
    a, b : array_like, shape (..., 3)
        Vectors (any unit); the leading shapes broadcast together.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0)``, float, equal bit for bit to
        ``numpy.cross(a, b)``.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def row_norms(x, keepdims: bool = False) -> np.ndarray:
    """Euclidean norms along the last axis, ``sqrt(sum_k x_k^2)``, shape (...) (or (..., 1)).

    The formula :func:`numpy.linalg.norm` uses for ``axis=-1`` on real arrays (the squares summed
    by ``numpy.add.reduce``, then ``numpy.sqrt``), without its argument handling: bit-identical to
    ``numpy.linalg.norm(x, axis=-1, keepdims=keepdims)``.

    Parameters
    ----------
    x : array_like, shape (..., k)
        Real vectors (any unit).
    keepdims : bool
        Keep the last axis with length 1.
    """
    x = np.asarray(x)
    if x.dtype.kind not in "fc":
        x = x.astype(float)
    if x.dtype.kind == "c":  # not used for complex vectors here: numpy's own routine
        return np.linalg.norm(x, axis=-1, keepdims=keepdims)
    return np.sqrt(np.add.reduce(x * x, axis=-1, keepdims=keepdims))


_FRACTIONS: dict[int, np.ndarray] = {}


def unit_fractions(n: int) -> np.ndarray:
    """``numpy.linspace(0.0, 1.0, n + 1)``: the fractions ``0, 1/n, ..., 1`` of ``n`` equal steps,
    shape (n + 1,).

    Kept per ``n`` and read-only (slides and rotations are sampled with the same few counts at
    every row of a batch); the values are numpy's own.
    """
    f = _FRACTIONS.get(n)
    if f is None:
        f = np.linspace(0.0, 1.0, n + 1)
        f.setflags(write=False)
        if len(_FRACTIONS) < 4096:
            _FRACTIONS[n] = f
    return f


def sorted_unique(a, axis: int | None = None) -> np.ndarray:
    """The sorted distinct values (or rows, with ``axis``) of ``a``: ``numpy.unique(a, axis=axis)``.

    Computed through :func:`numpy.unique`'s ``return_index`` path, which does not ask whether ``a``
    is a masked array: that question imports ``numpy.ma`` on first use. The values are the same
    (of equal values, such as -0.0 and 0.0, the first in a stable sort is kept).
    """
    return np.unique(a, axis=axis, return_index=True)[0]


SINGLE_THREAD_PRODUCT = 1 << 16
"""Rows x columns of one block of :func:`row_products`: with 3 columns per row its size stays under
OpenBLAS's threshold for threading a matrix product (``m n k <= 4 * 65536``)."""


def row_products(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B.T`` (shape (n, m)) of A (n, k) and B (m, k), computed in blocks of rows.

    BLAS computes each element of a product by one kernel whatever the number of rows around it
    (blocks of at least 2 rows; a single row takes another routine), so the blocks give the one
    product's values bit for bit (``tests/geometry/test_row_products.py`` checks it on this
    machine's BLAS). Small blocks are computed in the calling thread: on a loaded machine a
    threaded product of these thin matrices waits for busy cores far longer than it computes.
    """
    n = len(A)
    rows = max(2, SINGLE_THREAD_PRODUCT // max(len(B), 1))
    if n <= rows + 1:
        return A @ B.T
    out = np.empty((n, len(B)))
    starts = list(range(0, n, rows))
    if n - starts[-1] < 2:  # no single-row block
        starts.pop()
    for a, b in zip(starts, starts[1:] + [n]):
        np.matmul(A[a:b], B.T, out=out[a:b])
    return out
