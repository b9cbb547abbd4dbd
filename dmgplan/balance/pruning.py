"""The all-pairs grid of WB Problem 1 pruned with bounds: the same answer, most pairs never evaluated.

The torque term of ``J`` (WB eq. 10) is ``beta |r_a x f_hat|^2``: the squared distance of the COM
from the grasp line, seen along ``f_hat``. Projected on the plane normal to ``f_hat`` that distance
is at least the distance of the projected COM from the projected grasp line, and for one gripper-1
point ``p1`` and a small disc of gripper-2 points (a *block* of columns) the projected lines form a
wedge whose distance from the COM has a closed-form lower bound (:func:`torque_lower_bound`). With
the exact minimum of the separation penalty over the block (it does not depend on the COM) that
bounds ``J`` of every pair of the cell ``(p1, block)``; a cell whose bound exceeds the best ``J``
found so far cannot hold the argmin, nor a tie with it, and is skipped. Cells are evaluated
smallest bound first.

The pairs that are evaluated get exactly the floating-point operations of
:func:`dmgplan.balance.cost.pair_cost_matrix` and :func:`dmgplan.balance.tiebreak.pair_error_matrices`
(the same row chunks of :func:`dmgplan.balance.cost.pair_chunks`, the same matrix products, then the
same element-wise steps on the pairs kept), so the values, the argmin and its tie-break to the first
pair in row-major order are those of the full grid, bit for bit. The bounds carry a margin of about
``1e-9`` relative to the tray's size for the round-off of those values (far above it:
``docs/theory.md#pruned-grid``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dmgplan.balance.cost import kept_geometry, pair_chunks, pair_cost_matrix, pair_grid, weighted_sum
from dmgplan.balance.weights import BalanceWeights
from dmgplan.geometry.vectors import row_products
from dmgplan.mechanics.wrench import unit_direction

BLOCK_SIZE = 8
"""Gripper-2 points per block (a cell is one gripper-1 point and one block)."""

FIRST_CELLS = 0.01
"""Fraction of the tiles (smallest bound first, at least 8) evaluated before the others are bounded."""

ROUND_OFF = 1e-9
"""Margin of the bounds for round-off, relative to the squared size of the problem (see the module notes)."""


@dataclass(frozen=True)
class Blocks:
    """Gripper-2 points grouped in spatially compact blocks, with their discs in the projection plane.

    Attributes
    ----------
    order : ndarray of int, shape (n2,)
        Column indices, block after block.
    starts : ndarray of int, shape (nb + 1,)
        Offsets of the blocks in ``order``.
    basis : ndarray, shape (2, 3)
        Orthonormal axes of the plane normal to ``f_hat``.
    centre2, radius2 : ndarray, shapes (nb, 2), (nb,)
        Projected disc of each block (m).
    centre3, radius3 : ndarray, shapes (nb, 3), (nb,)
        Ball of each block in 3D (m).
    scale : float
        Largest distance of a point from the origin (m), for the round-off margin.
    padded : ndarray of int, shape (nb, size)
        Each block's indices, padded with its first.
    real : ndarray of bool, shape (nb, size)
        False in the padding.
    """

    order: np.ndarray
    starts: np.ndarray
    basis: np.ndarray
    centre2: np.ndarray
    radius2: np.ndarray
    centre3: np.ndarray
    radius3: np.ndarray
    scale: float
    padded: np.ndarray
    real: np.ndarray

    @property
    def sizes(self) -> np.ndarray:
        return np.diff(self.starts)


def _split(P: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The points P (n, k) split into parts of ``size`` points: a part of more is cut along its
    widest axis, its points in stable order along it, after ``size * ceil(parts / 2)`` points (as
    near the median as that allows), and so on down; returns the indices part after part (the
    first part's parts first) and the parts' offsets (nb + 1,).

    All parts of one level are cut at once (one stable sort by part and coordinate), which gives
    the parts a recursive cutting would, in its order."""
    order = np.arange(len(P))
    starts = np.array([0, len(P)])
    while True:
        sizes = np.diff(starts)
        cut = sizes > size
        if not cut.any():
            return order, starts
        pts = P[order]
        lo = np.minimum.reduceat(pts, starts[:-1], axis=0)
        hi = np.maximum.reduceat(pts, starts[:-1], axis=0)
        axis = np.argmax(hi - lo, axis=1)
        part = np.repeat(np.arange(len(sizes)), sizes)
        key = np.where(cut[part], pts[np.arange(len(pts)), axis[part]], 0.0)  # parts not cut keep their order
        order = order[np.lexsort((key, part))]
        half = size * ((-(-sizes[cut] // size) + 1) // 2)
        starts = np.sort(np.concatenate([starts, starts[:-1][cut] + half]))


def plane_basis(u: np.ndarray) -> np.ndarray:
    """Two orthonormal axes (2, 3) normal to the unit vector ``u``."""
    a = np.eye(3)[int(np.argmin(np.abs(u)))]
    e1 = np.cross(u, a)
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(u, e1)])


_BLOCKS: dict[tuple, Blocks] = {}


def blocks_of(P2: np.ndarray, u: np.ndarray, size: int = BLOCK_SIZE) -> Blocks:
    """:class:`Blocks` of the points P2 (n2, 3) for the force direction ``u`` (kept for the last 16)."""
    key = (P2.shape, P2.tobytes(), u.tobytes(), size)
    hit = _BLOCKS.get(key)
    if hit is not None:
        return hit
    basis = plane_basis(u)
    order, starts = _split(P2, size)
    sizes = np.diff(starts)
    nb = len(sizes)
    block = np.repeat(np.arange(nb), sizes)

    def disc(X):  # centre (nb, k) and radius (nb,) of each block's points X (n2, k), in block order
        Xo = X[order]
        c = np.add.reduceat(Xo, starts[:-1], axis=0) / sizes[:, None]
        r = np.maximum.reduceat(np.linalg.norm(Xo - c[block], axis=1), starts[:-1])
        return c, r

    c2, r2 = disc(P2 @ basis.T)
    c3, r3 = disc(P2)
    scale = float(np.max(np.linalg.norm(P2, axis=1), initial=0.0))
    pad = 1e-12 + 1e-9 * scale
    padded = np.empty((nb, size), dtype=np.intp)
    real = np.zeros((nb, size), dtype=bool)
    padded[:] = order[starts[:-1]][:, None]
    col = np.arange(len(order)) - starts[block]
    padded[block, col] = order
    real[block, col] = True
    b = Blocks(order, starts, basis, c2, r2 * (1 + 1e-9) + pad, c3, r3 * (1 + 1e-9) + pad, scale, padded, real)
    if len(_BLOCKS) >= 16:
        _BLOCKS.pop(next(iter(_BLOCKS)))
    _BLOCKS[key] = b
    return b


def _discs_seen_from(qc: np.ndarray, blocks: Blocks) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Direction (rad), half-width (rad) and nearest distance (m) of each projected disc seen from ``qc``
    (half-width pi/2 and distance 0 when ``qc`` may lie in the disc)."""
    dx = blocks.centre2[:, 0] - qc[0]
    dy = blocks.centre2[:, 1] - qc[1]
    dist = np.sqrt(dx * dx + dy * dy)
    rho = blocks.radius2
    inside = ~(dist > rho * (1 + 1e-9) + 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        half = np.arcsin(np.minimum(rho / dist, 1.0)) + 1e-9
    half[inside] = np.pi / 2
    near = np.where(inside, 0.0, dist - rho)
    return np.arctan2(dy, dx), half, near


def torque_lower_bound(p_com: np.ndarray, rows: Blocks, cols: Blocks) -> np.ndarray:
    """Lower bound (m, shape (nb1, nb2)) of ``|r_a x f_hat|`` (or ``|r_a|``) over the pairs of a block of
    gripper-1 points and a block of gripper-2 points.

    In the plane normal to ``f_hat`` (projections ``q``) ``|r_a x f_hat|`` is at least the distance
    ``h`` of ``q_com`` from the line ``q1 q2``. Seen from ``q_com`` a point at distance ``r`` of a
    line at distance ``h`` lies within ``asin(h / r)`` of the line's direction (mod pi), so when
    the two blocks' discs are seen in directions at least ``Delta`` apart (mod pi),
    ``asin(h / r1) + asin(h / r2) >= Delta`` with ``r1, r2`` the discs' nearest distances. As
    ``asin(x) <= (pi / 3) x`` for ``x <= 1 / 2`` (asin is convex, ``asin(1/2) = pi / 6``):
    ``h >= min(r1 / 2, r2 / 2, (3 / pi) Delta / (1 / r1 + 1 / r2))``.
    """
    t1, a1, r1 = _discs_seen_from(rows.basis @ p_com, rows)
    t2, a2, r2 = _discs_seen_from(cols.basis @ p_com, cols)
    gap = np.abs(t1[:, None] - t2[None, :]) % np.pi
    np.minimum(gap, np.pi - gap, out=gap)
    gap -= a1[:, None]
    gap -= a2[None, :]
    np.maximum(gap, 0.0, out=gap)
    with np.errstate(divide="ignore"):
        inv = 1.0 / r1[:, None] + 1.0 / r2[None, :]
        h = gap / inv
    h *= 3.0 / np.pi * (1 - 1e-9)
    np.minimum(h, 0.5 * np.minimum(r1[:, None], r2[None, :]), out=h)
    h -= 1e-12
    return np.maximum(np.nan_to_num(h, nan=0.0), 0.0, out=h)


@dataclass(frozen=True)
class _Static:
    """COM-independent bounds of the tiles (row block x column block)."""

    pen_min: np.ndarray   # lower bound of the separation penalty (gamma c) over each tile, (nb1, nb2)
    err: np.ndarray       # round-off margin (m^2) of the computed squared torque distance, (nb1, nb2)
    R: float              # the size (m) the margin is computed for: the points' largest distance from 0

    def margin(self, p_com: np.ndarray) -> np.ndarray:
        """The round-off margin (m^2) for a COM: with ``R' = R + |p_com|`` it grows by at most ``(R' / R)^4``."""
        return self.err * ((self.R + float(np.linalg.norm(p_com))) / self.R) ** 4


_TILES: dict[tuple, tuple[Blocks, Blocks, _Static]] = {}


def _static_bounds(rows: Blocks, cols: Blocks, weights: BalanceWeights) -> _Static:
    """:class:`_Static` of two block sets (kept for the last 8).

    The separation ``|p_r|`` of a tile's pairs is at most the distance of the blocks' balls' centres
    plus their radii, so the continuous penalty (docs/theory.md#separation-penalty) is at least
    ``gamma (d_min - that)^2`` below ``d_min``; the printed penalty (WB eq. 11) is bounded by 0 less
    its round-off.
    """
    R = max(rows.scale, cols.scale, 1e-3)
    key = (id(rows), id(cols), weights.gamma, weights.d_min, weights.penalty)
    hit = _TILES.get(key)
    if hit is not None and hit[0] is rows and hit[1] is cols:  # (the entry holds them: their ids are not reused)
        return hit[2]
    d = np.linalg.norm(rows.centre3[:, None, :] - cols.centre3[None, :, :], axis=2)
    far = (d + rows.radius3[:, None] + cols.radius3[None, :]) * (1 + 1e-9) + 1e-12
    dm = weights.d_min
    if weights.penalty == "continuous":
        pen = weights.gamma * np.maximum(dm - far, 0.0) ** 2
    else:
        pen = np.full(d.shape, -abs(weights.gamma) * 1e-9 * (R * R + dm * dm))
    d -= rows.radius3[:, None] + cols.radius3[None, :] + 1e-7 * R
    with np.errstate(divide="ignore"):
        err = ROUND_OFF * R * R * (1.0 + R / np.maximum(d, 0.0)) ** 2
    out = _Static(pen, err, R)
    if len(_TILES) >= 8:
        _TILES.pop(next(iter(_TILES)))
    _TILES[key] = (rows, cols, out)
    return out


_BOUNDS2: dict[tuple, tuple] = {}


def _torque_bound2(pc: np.ndarray, rows: Blocks, cols: Blocks, st: _Static) -> np.ndarray:
    """The squared :func:`torque_lower_bound` of the tiles less the round-off margin, at least 0
    (m^2, (nb1, nb2), read-only), kept for the last 8 (the grid and the tie-break of one COM ask
    for the same tiles)."""
    key = (id(rows), id(cols), id(st), pc.tobytes())
    hit = _BOUNDS2.get(key)
    if hit is not None and hit[0] is rows and hit[1] is cols and hit[2] is st:  # (held: their ids are not reused)
        return hit[3]
    h = torque_lower_bound(pc, rows, cols)
    h *= h
    h -= st.margin(pc)
    np.maximum(h, 0.0, out=h)
    h.setflags(write=False)
    if len(_BOUNDS2) >= 8:
        _BOUNDS2.pop(next(iter(_BOUNDS2)))
    _BOUNDS2[key] = (rows, cols, st, h)
    return h


_CHUNKS: dict[tuple, _Chunk] = {}


@dataclass(frozen=True)
class _Chunk:
    """The per-row and per-column quantities of :func:`~dmgplan.mechanics.wrench.pair_geometry` for one
    row chunk, computed by the same calls (so that gathered pairs get the same values)."""

    mm: np.ndarray        # d1 @ P2.T, (n, n2)
    e: np.ndarray         # d1 . p1, (n,)
    dd: np.ndarray        # |d1|^2, (n,)
    a1: np.ndarray | None  # p1 . u, (n,)
    a2: np.ndarray | None  # p2 . u, (n2,)
    du: np.ndarray | None  # d1 . u, (n,)
    P1: np.ndarray        # the chunk's gripper-1 points, (n, 3)
    P2: np.ndarray        # gripper-2 points, (n2, 3)

    @classmethod
    def of(cls, P1: np.ndarray, P2: np.ndarray, p_com: np.ndarray, u: np.ndarray | None) -> _Chunk:
        """The chunk's quantities, kept for the last 8 (the grid and the tie-break of one COM share them)."""
        key = (P1.shape, P1.tobytes(), P2.shape, P2.tobytes(), p_com.tobytes(), None if u is None else u.tobytes())
        hit = _CHUNKS.get(key)
        if hit is not None:
            return hit
        d1 = p_com - P1
        mm = row_products(d1, P2)  # d1 @ P2.T
        e = np.einsum("ij,ij->i", d1, P1)
        dd = np.einsum("ij,ij->i", d1, d1)
        if u is None:
            out = cls(mm, e, dd, None, None, None, P1, P2)
        else:
            out = cls(mm, e, dd, P1 @ u, P2 @ u, d1 @ u, P1, P2)
        if len(_CHUNKS) >= 8:
            _CHUNKS.pop(next(iter(_CHUNKS)))
        _CHUNKS[key] = out
        return out

    def distances2(self, r: np.ndarray, c: np.ndarray) -> np.ndarray:
        """``|p_r|^2`` of the pairs, as :func:`~dmgplan.mechanics.wrench.pair_distances2` sums it."""
        nn = np.zeros(len(r))
        for k in range(3):
            diff = self.P2[:, k].take(c) - self.P1[:, k].take(r)
            nn += diff * diff
        return nn

    def penalty(self, nn: np.ndarray, r: np.ndarray, c: np.ndarray, weights: BalanceWeights) -> np.ndarray:
        """``gamma c(p_r)`` of the pairs, as :func:`dmgplan.balance.cost._static_terms` computes it."""
        with np.errstate(invalid="ignore"):
            if not weights.gamma:
                return np.zeros(nn.shape)
            if weights.penalty == "continuous":
                n = np.sqrt(nn)
                return weights.gamma * np.where(n < weights.d_min, (weights.d_min - n) ** 2, 0.0)
            d = weights.d_min
            spr = self.P2.sum(axis=1).take(c) - self.P1.sum(axis=1).take(r)
            return weights.gamma * np.where(np.sqrt(nn) > d, 0.0, nn - 2 * d * spr + 3 * d * d)

    def geometry(self, nn: np.ndarray, r: np.ndarray, c: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``r1'`` and ``|r_a x f_hat|^2`` (``|r_a|^2`` without a direction) of the pairs ``(r[k], c[k])``
        (flat indices ``f``; ``nn``: their ``|p_r|^2``), in pair_geometry's order of operations."""
        dpr = self.mm.take(f)
        dpr -= self.e.take(r)
        with np.errstate(invalid="ignore", divide="ignore"):
            r1p = dpr / nn
            ra2 = np.multiply(r1p, dpr)
            np.subtract(self.dd.take(r), ra2, out=ra2)
            np.maximum(ra2, 0.0, out=ra2)
            if self.a2 is None:
                return r1p, ra2
            rau = np.subtract(self.a2.take(c), self.a1.take(r))
            np.multiply(r1p, rau, out=rau)
            np.subtract(self.du.take(r), rau, out=rau)
            np.multiply(rau, rau, out=rau)
            perp = np.subtract(ra2, rau, out=rau)
            np.maximum(perp, 0.0, out=perp)
        return r1p, perp


def _cost(ch: _Chunk, r, c, f, weights: BalanceWeights) -> np.ndarray:
    """``J`` of the pairs ``(r[k], c[k])`` (flat indices ``f``) of a chunk, in pair_cost_matrix's order of operations."""
    nk = ch.distances2(r, c)
    r1p, t2 = ch.geometry(nk, r, c, f)
    J = weighted_sum(ch.penalty(nk, r, c, weights), r1p, t2, weights, reuse_ra2=True)
    np.copyto(J, np.inf, where=~(nk > 0))
    np.copyto(J, np.inf, where=np.isnan(J))
    return J


def _tile_pairs(rows: Blocks, cols: Blocks, ti: np.ndarray, tj: np.ndarray,
                exact: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (row, column) of the tiles ``(ti[k], tj[k])``; a smaller block repeats its first
    point in its padding, so that pairs repeat there unless ``exact`` (each pair once)."""
    k, s1, s2 = len(ti), rows.padded.shape[1], cols.padded.shape[1]
    A = np.broadcast_to(rows.padded[ti][:, :, None], (k, s1, s2))
    B = np.broadcast_to(cols.padded[tj][:, None, :], (k, s1, s2))
    if not exact:
        return A.ravel(), B.ravel()
    keep = np.broadcast_to(rows.real[ti][:, :, None], (k, s1, s2)) & np.broadcast_to(cols.real[tj][:, None, :], (k, s1, s2))
    return A[keep], B[keep]


PRUNE_MIN_PAIRS = 1 << 15
"""Below this many pairs :func:`pruned_grid` evaluates the whole grid: its cost matrix is then as
cheap as the bounds (the COM-independent terms are kept between calls). The 300 x 300 grid of the
default 5 mm DMG is pruned: about 1.4 ms a COM instead of 2.4 ms whole (benchmarks/bench_batch.py)."""

FULL_CHUNK = 0.4
"""When more than this fraction of a chunk's tiles survive the bounds, the whole chunk is evaluated
(:func:`dmgplan.balance.cost.pair_cost_matrix`): gathering would cost more than it saves."""


def _best(best: tuple[float, int], J: np.ndarray, f: np.ndarray | None, offset: int) -> tuple[float, int]:
    """``best`` (J, flat index) updated with the costs ``J`` at flat indices ``f`` (None: ``J`` is a
    whole chunk, flat from 0) plus ``offset``: the smaller cost, on a tie the smaller index."""
    m = float(J.min())
    if not (m < best[0] or (m == best[0] and m < math.inf)):
        return best
    k = (int(np.argmin(J)) if f is None else int(np.min(f[J == m]))) + offset
    return (m, k) if m < best[0] or k < best[1] else best


@dataclass(frozen=True)
class _GridQuery:
    """What every row chunk of one :func:`pruned_grid` call shares: the gripper-2 points ``P2``
    (n2, 3), the COM ``pc`` (m), the weights, the force ``f_dir`` (or None), its unit direction ``u``
    (or None), the ``axis`` the blocks are projected along and the gripper-2 blocks ``cols``."""

    P2: np.ndarray
    pc: np.ndarray
    weights: BalanceWeights
    f_dir: np.ndarray | None
    u: np.ndarray | None
    axis: np.ndarray
    cols: Blocks


def _chunk_best(q: _GridQuery, P1c: np.ndarray, best: tuple[float, int], offset: int) -> tuple[float, int]:
    """:func:`_best` over one row chunk ``P1c`` of the grid ``q`` (its flat indices start at ``offset``):
    the tiles whose bound may beat the best, smallest bound first."""
    P2, pc, weights, f_dir, u, axis, cols = q.P2, q.pc, q.weights, q.f_dir, q.u, q.axis, q.cols
    rows = blocks_of(P1c, axis)
    st = _static_bounds(rows, cols, weights)
    h = _torque_bound2(pc, rows, cols, st)
    flat = (st.pen_min + weights.beta * h).ravel()
    k0 = min(len(flat), max(8, int(FIRST_CELLS * len(flat))))
    first = np.argpartition(flat, k0 - 1)[:k0] if k0 < len(flat) else np.arange(len(flat))
    seen = np.zeros(len(flat), dtype=bool)
    n2 = len(P2)
    for sel in (first, None):
        if sel is None:
            seen[first] = True
            sel = np.flatnonzero(~seen & ~(flat > best[0]))
            if len(sel) > FULL_CHUNK * len(flat):
                return _best(best, pair_cost_matrix(P1c, P2, pc, weights, f_dir), None, offset)
        if len(sel) == 0:
            continue
        r, c = _tile_pairs(rows, cols, *np.divmod(sel, h.shape[1]))
        f = r * n2 + c
        best = _best(best, _cost(_Chunk.of(P1c, P2, pc, u), r, c, f, weights), f, offset)
    return best


def pruned_grid(P1: np.ndarray, P2: np.ndarray, p_com, weights: BalanceWeights,
                f_dir=None) -> tuple[int, int, float, int]:
    """The argmin of ``J`` over all pairs of rows of P1 (n1, 3) and P2 (n2, 3), pruned by bounds.

    The same pair, cost and tie-break (the first pair in row-major order) as the full grid
    (:func:`dmgplan.balance.cost.pair_grid`). Returns (i, j, J_min, chunks); ``(0, 0, inf)`` when no
    pair has a finite cost. Grids of fewer than :data:`PRUNE_MIN_PAIRS` pairs are evaluated whole.
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    pc = np.asarray(p_com, dtype=float)
    n2 = len(P2)
    if len(P1) * n2 < PRUNE_MIN_PAIRS:
        return pair_grid(P1, P2, pc, weights, f_dir)[:4]
    u = None if f_dir is None else unit_direction(f_dir)
    axis = np.array([0.0, 0.0, 1.0]) if u is None else u
    q = _GridQuery(P2, pc, weights, f_dir, u, axis, blocks_of(P2, axis))
    best = (math.inf, -1)
    chunks = 0
    for sl in pair_chunks(len(P1), n2):
        chunks += 1
        best = _chunk_best(q, P1[sl], best, sl.start * n2)
    if best[1] < 0:
        return 0, 0, math.inf, chunks
    i, j = divmod(best[1], n2)
    return i, j, best[0], chunks


def _within_kept(kept, W: float, t_max: float, f_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices (ascending) and torque errors of a whole chunk's pairs within the bounds, from the
    grid's own ``r1'``, ``|r_a x f_hat|^2`` and ``|p_r|^2`` (:func:`dmgplan.balance.cost.kept_geometry`):
    the pairs whose squared distance can pass (a relative 1e-6 above ``(t_max / W)^2``) get the
    element-wise steps of :func:`pairs_within`'s evaluated pairs."""
    r1p, perp, nn = (a.ravel() for a in kept)
    thr = (t_max / W) ** 2 * (1 + 1e-6) + 1e-300 if W > 0 and math.isfinite(t_max) else math.inf
    f = np.flatnonzero(~(perp > thr))
    p, r, nk = perp.take(f), r1p.take(f), nn.take(f)
    ok, t = _errors_within(W, p, r, nk, t_max, f_max)
    return f[ok], t[ok]


def _errors_within(W: float, perp: np.ndarray, r1p: np.ndarray, nn: np.ndarray, t_max: float,
                   f_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Which pairs have torque error ``W |r_a x f_hat|`` <= ``t_max`` and force error ``W |2 r1' - 1|``
    <= ``f_max`` (WB eq. 9; a degenerate pair, ``|p_r|^2 = nn = 0``, or a NaN never does): (mask, torque errors)."""
    with np.errstate(invalid="ignore"):
        t = W * np.sqrt(perp)
        fe = W * np.abs(2.0 * r1p - 1.0)
    bad = ~(nn > 0) | np.isnan(t) | np.isnan(fe)
    t = np.where(bad, np.inf, t)
    fe = np.where(bad, np.inf, fe)
    return (t <= t_max) & (fe <= f_max), t


def pairs_within(P1: np.ndarray, P2: np.ndarray, p_com, f_com, t_max: float, f_max: float,
                 weights: BalanceWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs whose torque error is at most ``t_max`` (N m) and force error at most ``f_max`` (N).

    The errors are :func:`dmgplan.balance.tiebreak.pair_error_matrices`' (``|f_com| |r_a x f_hat|``
    and ``|f_com| |r1' - r2'|``, WB eq. 9) at the COM, bit for bit; a tile of pairs whose torque
    bound (:func:`torque_lower_bound`) exceeds ``t_max`` is not evaluated. ``weights`` only keys
    the cached tile bounds.

    Returns
    -------
    rows, cols : ndarray of int, shape (k,)
        The pairs, in row-major order.
    torque : ndarray, shape (k,)
        Their torque errors (N m).
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    pc = np.asarray(p_com, dtype=float)
    n2 = len(P2)
    u = unit_direction(f_com)
    W = float(np.linalg.norm(f_com))
    cols = blocks_of(P2, u)
    out_f, out_t = [], []
    for sl in pair_chunks(len(P1), n2):
        kept = kept_geometry(P1[sl], P2, pc, f_com)
        if kept is not None:  # the grid evaluated this chunk whole: its values, read where they may pass
            f, t = _within_kept(kept, W, t_max, f_max)
            out_f.append(f + sl.start * n2)
            out_t.append(t)
            continue
        rows = blocks_of(P1[sl], u)
        st = _static_bounds(rows, cols, weights)
        h = _torque_bound2(pc, rows, cols, st)
        tiles = np.flatnonzero(~(W * np.sqrt(h).ravel() > t_max))
        if len(tiles) == 0:
            continue
        r, c = _tile_pairs(rows, cols, *np.divmod(tiles, h.shape[1]), exact=True)
        f = r * n2 + c
        ch = _Chunk.of(P1[sl], P2, pc, u)
        nk = ch.distances2(r, c)
        r1p, perp = ch.geometry(nk, r, c, f)
        ok, t = _errors_within(W, perp, r1p, nk, t_max, f_max)
        out_f.append(f[ok] + sl.start * n2)
        out_t.append(t[ok])
    if not out_f:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros(0)
    f = np.concatenate(out_f)
    t = np.concatenate(out_t)
    o = np.argsort(f, kind="stable")
    i, j = np.divmod(f[o], n2)
    return i, j, t[o]
