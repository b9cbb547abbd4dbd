"""The cost of WB Problem 1 (eq. 10-11): separation penalties and ``J`` of grasp pairs.

``J(p1, p2) = alpha (r1' - r2')^2 + beta |r_a x f_hat|^2 + gamma c(p_r)`` with the stick projections
``r1', r2'`` (dimensionless, WB eq. 3), the COM offset from the grasp line ``r_a`` (m, WB eq. 5), the
direction ``f_hat`` of the force at the COM (the torque term generalises WB eq. 10's ``|r_a|^2``,
docs/theory.md#torque-cost-tilted-gravity; without a direction the printed ``|r_a|^2`` is used),
``p_r = p2 - p1`` and the separation penalty ``c`` (m^2, WB eq. 11). The paper's weights assume SI
units. :func:`cost` broadcasts over grasp pairs; :func:`pair_cost_matrix` evaluates all pairs of two
candidate sets at once and :func:`pair_grid` finds their argmin in bounded memory.
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.balance.weights import BalanceWeights
from dmgplan.mechanics.wrench import (
    com_offset,
    pair_distances2,
    pair_geometry,
    stick_projections,
    unit_direction,
)

MAX_PAIRS_PER_CHUNK = 1 << 20
"""Largest number of node pairs whose costs are held in memory at once (about 8 MB per array)."""


def pair_chunks(n1: int, n2: int, max_pairs: int = MAX_PAIRS_PER_CHUNK):
    """Row slices of an (n1, n2) pair matrix with at most ``max_pairs`` pairs each.

    The one chunking rule of every all-pairs evaluation (the grid solver, the tie-break, the gait's
    goal set), so that they evaluate the same pairs in the same blocks.

    Yields
    ------
    slice
        Consecutive row ranges covering ``0 .. n1``; at least one row each.
    """
    rows = max(1, max_pairs // max(n2, 1))
    for a in range(0, n1, rows):
        yield slice(a, min(a + rows, n1))


# ---------------------------------------------------------------------------- cost
def penalty_paper(p_r, d_min: float) -> np.ndarray:
    """Separation penalty exactly as printed (WB eq. 11), vectorised.

    ``c(p_r) = 0`` if ``|p_r| > d_min``, else ``|p_r - d_min 1|^2`` with ``1 = (1, 1, 1)``.
    The penalty jumps at ``|p_r| = d_min`` (it is not 0 there), which hurts gradient methods.

    Parameters
    ----------
    p_r : array_like, shape (..., 3)
        ``p2 - p1`` (m).
    d_min : float
        Separation threshold (m).

    Returns
    -------
    ndarray, shape (...)
        Penalty (m^2).
    """
    pr = np.asarray(p_r, dtype=float)
    n = np.linalg.norm(pr, axis=-1)
    return np.where(n > d_min, 0.0, np.sum((pr - d_min) ** 2, axis=-1))


def penalty_continuous(p_r, d_min: float) -> np.ndarray:
    """Continuous separation penalty (docs/theory.md#separation-penalty): ``(d_min - |p_r|)^2`` if ``|p_r| < d_min``, else 0.

    Parameters
    ----------
    p_r : array_like, shape (..., 3)
        ``p2 - p1`` (m).
    d_min : float
        Separation threshold (m).

    Returns
    -------
    ndarray, shape (...)
        Penalty (m^2); continuous with a continuous gradient at ``|p_r| = d_min``.
    """
    n = np.linalg.norm(np.asarray(p_r, dtype=float), axis=-1)
    return np.where(n < d_min, (d_min - n) ** 2, 0.0)


def penalty(p_r, weights: BalanceWeights) -> np.ndarray:
    """``c(p_r)`` (m^2, shape (...)) of the weights' penalty kind (WB eq. 11; docs/theory.md#separation-penalty)."""
    fn = penalty_paper if weights.penalty == "paper" else penalty_continuous
    return fn(p_r, weights.d_min)


def cost(p1, p2, p_com, weights: BalanceWeights, f_dir=None) -> np.ndarray:
    """Cost of Problem 1 (WB eq. 10) for grasp pairs, vectorised over leading dimensions.

    ``J = alpha (r1' - r2')^2 + beta |r_a x f_hat|^2 + gamma c(p_r)``, with ``r1', r2'`` from WB eq. 3,
    ``r_a`` from WB eq. 5 and ``c`` from WB eq. 11 (see :class:`BalanceWeights`).

    Parameters
    ----------
    p1, p2 : array_like, shape (..., 3)
        Grasp points of grippers 1 and 2 (m, tray frame); they broadcast together.
    p_com : array_like, shape (..., 3)
        Centre of mass (m).
    weights : BalanceWeights
    f_dir : array_like, shape (3,), optional
        Direction of the force at the COM (``f_com``, any length). Given, the torque term is
        ``|r_a x f_hat|^2 = |r_a|^2 - (r_a . f_hat)^2``, so that ``beta`` times it is the squared
        torque per unit ``|f_com|^2`` (WB eq. 6); None: the printed ``|r_a|^2``.

    Returns
    -------
    ndarray, shape (...)
        ``J``; ``inf`` where ``p1 == p2`` (the grasp line is undefined).

    Notes
    -----
    For a level tray (``f_hat`` along the normal) with the grasps at one height the two forms
    differ by the constant ``beta dz^2`` of a COM at height ``dz`` above the grasp plane: the
    optimum is the same. Under tilted gravity only the perpendicular form minimises the torque
    (docs/theory.md#torque-cost-tilted-gravity).
    """
    p1, p2, pc = (np.asarray(a, dtype=float) for a in (p1, p2, p_com))
    r1p, r2p = stick_projections(p1, p2, pc)
    j = weights.gamma * penalty(p2 - p1, weights)
    if weights.alpha:
        j = j + weights.alpha * (r1p - r2p) ** 2
    if weights.beta:
        ra = com_offset(p1, p2, pc)
        ra2 = np.sum(ra * ra, axis=-1)
        if f_dir is not None:
            ra2 = ra2 - (ra @ unit_direction(f_dir)) ** 2
        j = j + weights.beta * ra2
    j = np.asarray(j, dtype=float)
    return np.where(np.isnan(j), np.inf, j)


def pair_cost_matrix(P1: np.ndarray, P2: np.ndarray, p_com: np.ndarray, weights: BalanceWeights,
                     f_dir=None) -> np.ndarray:
    """``J`` of all pairs of rows of P1 (n1, 3) and P2 (n2, 3), shape (n1, n2) (WB eq. 10).

    The same quantities as :func:`cost` (WB eq. 3, 5, 11), computed from (n1, n2) arrays and one
    matrix product instead of (n1, n2, 3) temporaries (:func:`dmgplan.mechanics.wrench.pair_geometry`
    gives ``|p_r|^2``, ``r1'`` and ``|r_a|^2``), and the printed penalty's ``|p_r - d_min 1|^2 = |p_r|^2 - 2 d_min sum_k p_rk + 3 d_min^2``.
    A pair with ``p1 == p2`` costs ``inf``. ``f_dir`` as in :func:`cost` (``|r_a x f_hat|^2``).
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    nn, penalty = _static_terms(P1, P2, weights)
    g = pair_geometry(P1, P2, p_com, f_dir, pr2=nn)
    keep = KEEP_MIN_PAIRS <= nn.size <= KEEP_MAX_PAIRS
    if keep:
        _keep_geometry(P1, P2, p_com, f_dir, g)
    ra2 = g.ra2 if g.ra2_perp is None else g.ra2_perp  # g is this function's own: reused unless kept
    J = weighted_sum(penalty, g.r1p, ra2, weights, reuse_ra2=not keep)
    np.copyto(J, np.inf, where=_degenerate(nn))  # as J[mask] = inf, without the index arrays
    np.copyto(J, np.inf, where=np.isnan(J))
    return J


def weighted_sum(penalty: np.ndarray, r1p: np.ndarray, ra2: np.ndarray, weights: BalanceWeights, *,
                 reuse_ra2: bool = False) -> np.ndarray:
    """``J = penalty + alpha (2 r1' - 1)^2 + beta |r_a|^2`` of pairs (WB eq. 10), any one shape.

    Parameters
    ----------
    penalty : ndarray
        ``gamma`` times the separation penalty of each pair (WB eq. 11), already weighted.
    r1p : ndarray
        ``r1'``, the first grasp's share of the stick (WB eq. 5); ``r1' - r2' = 2 r1' - 1``.
    ra2 : ndarray
        ``|r_a|^2`` (or ``|r_a x f_hat|^2``), the squared COM offset from the grasp line (m^2, WB eq. 3).
    weights : BalanceWeights
    reuse_ra2 : bool
        Overwrite ``ra2`` (a caller's own temporary) instead of allocating.

    Returns
    -------
    ndarray
        A new array (``penalty`` and ``r1p`` are not written). The operations are done in place in one
        fixed order, so every caller (the whole grid, the pruned grid's chunks) gets the same bits.
    """
    J = None
    with np.errstate(invalid="ignore"):
        if weights.alpha:
            t = np.multiply(2.0, r1p)
            t -= 1.0
            np.multiply(t, t, out=t)
            np.multiply(weights.alpha, t, out=t)
            J = np.add(penalty, t, out=t)
        if J is None:
            J = penalty.copy()
        if weights.beta:
            J += np.multiply(weights.beta, ra2, out=ra2 if reuse_ra2 else None)
    return J


KEEP_MIN_PAIRS = 1 << 10
"""Smallest matrix whose geometry :func:`pair_cost_matrix` keeps for :func:`kept_geometry` (a single
pair's cost, as the tie-break asks for, leaves the grid's in place)."""

KEEP_MAX_PAIRS = 1 << 18
"""Largest matrix whose geometry is kept (two float arrays of 2 MB each)."""

_KEPT: list = []
"""The last kept geometry: [(key, r1p, torque distance^2, |p_r|^2)]."""


def _geometry_key(P1: np.ndarray, P2: np.ndarray, p_com, f_dir) -> tuple:
    u = None if f_dir is None else unit_direction(f_dir).tobytes()
    return P1.shape, P1.tobytes(), P2.shape, P2.tobytes(), np.asarray(p_com, dtype=float).tobytes(), u


def _keep_geometry(P1, P2, p_com, f_dir, g) -> None:
    t = g.ra2 if g.ra2_perp is None else g.ra2_perp
    _KEPT[:] = [(_geometry_key(P1, P2, p_com, f_dir), g.r1p, t, g.pr2)]


def kept_geometry(P1: np.ndarray, P2: np.ndarray, p_com, f_dir) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``r1'``, ``|r_a x f_hat|^2`` (``|r_a|^2`` without ``f_dir``) and ``|p_r|^2`` of every pair, shapes
    (n1, n2), as the last :func:`pair_cost_matrix` call computed them (the same bits) when it was
    on exactly these points, COM and force direction; else None.

    The grid solver evaluates a small problem's pairs whole; the tie-break of the same COM then reads
    its errors from these instead of computing them again. The arrays are read-only.
    """
    if not _KEPT:
        return None
    key, r1p, t, nn = _KEPT[0]
    if key != _geometry_key(np.asarray(P1, dtype=float), np.asarray(P2, dtype=float), p_com, f_dir):
        return None
    for a in (r1p, t):
        a.setflags(write=False)
    return r1p, t, nn


_DEGENERATE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _degenerate(nn: np.ndarray) -> np.ndarray:
    """``~(nn > 0)``: the pairs with ``p1 == p2`` (or NaN), kept with the static terms' read-only arrays."""
    hit = _DEGENERATE.get(id(nn))
    if hit is not None and hit[0] is nn:
        return hit[1]
    bad = ~(nn > 0)
    if not nn.flags.writeable:
        if len(_DEGENERATE) >= 4:
            _DEGENERATE.pop(next(iter(_DEGENERATE)))
        _DEGENERATE[id(nn)] = (nn, bad)
    return bad


_STATIC: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
"""The COM-independent terms of :func:`pair_cost_matrix` for the last few candidate sets."""


def _static_terms(P1: np.ndarray, P2: np.ndarray, weights: BalanceWeights) -> tuple[np.ndarray, np.ndarray]:
    """``|p_r|^2`` and the separation penalty ``gamma * penalty`` of every pair, shapes (n1, n2).

    Neither depends on the COM, so a batch (many COMs, the same candidates) computes them once;
    they are kept for the 4 most recent (P1, P2, gamma, d_min, penalty).
    """
    key = (P1.shape, P2.shape, P1.tobytes(), P2.tobytes(), weights.gamma, weights.d_min, weights.penalty)
    hit = _STATIC.get(key)
    if hit is not None:
        return hit
    nn = pair_distances2(P1, P2)
    with np.errstate(invalid="ignore"):
        if not weights.gamma:
            J = np.zeros(nn.shape)
        elif weights.penalty == "continuous":
            n = np.sqrt(nn)
            J = weights.gamma * np.where(n < weights.d_min, (weights.d_min - n) ** 2, 0.0)
        else:
            d = weights.d_min
            spr = P2.sum(axis=1)[None, :] - P1.sum(axis=1)[:, None]
            J = weights.gamma * np.where(np.sqrt(nn) > d, 0.0, nn - 2 * d * spr + 3 * d * d)
    nn.setflags(write=False)
    J.setflags(write=False)
    if len(_STATIC) >= 4:
        _STATIC.pop(next(iter(_STATIC)))
    _STATIC[key] = (nn, J)
    return nn, J


def pair_grid(P1: np.ndarray, P2: np.ndarray, p_com, weights: BalanceWeights,
              f_dir=None) -> tuple[int, int, float, int, np.ndarray | None]:
    """Argmin of ``J`` over all pairs of rows of P1 (n1, 3) and P2 (n2, 3), chunked by rows.

    Returns (i, j, J_min, chunks, J) with ties to the smallest (i, j) in row-major order; ``J`` is
    the full (n1, n2) cost matrix when it was computed in one chunk, else None.
    """
    n1, n2 = len(P1), len(P2)
    best = (0, 0, math.inf)
    chunks = 0
    pc = np.asarray(p_com, dtype=float)
    full = None
    for sl in pair_chunks(n1, n2):
        J = pair_cost_matrix(P1[sl], P2, pc, weights, f_dir)
        chunks += 1
        if sl.start == 0 and sl.stop >= n1:
            full = J
        k = int(np.argmin(J))
        i, j = divmod(k, n2)
        if J[i, j] < best[2]:
            best = (sl.start + i, j, float(J[i, j]))
    return best[0], best[1], best[2], chunks, full
