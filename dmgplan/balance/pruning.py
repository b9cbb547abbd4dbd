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

from dmgplan.balance.cost import _static_terms, pair_chunks
from dmgplan.balance.weights import BalanceWeights
from dmgplan.mechanics.wrench import unit_direction

BLOCK_SIZE = 8
"""Gripper-2 points per block (a cell is one gripper-1 point and one block)."""

FIRST_CELLS = 0.02
"""Fraction of the cells (smallest bound first, at least 16) evaluated before the others are bounded."""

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


def _split(P: np.ndarray, idx: np.ndarray, size: int, out: list) -> None:
    """Median splits of ``idx`` along the widest axis until each part has at most ``size`` points."""
    if len(idx) <= size:
        out.append(idx)
        return
    pts = P[idx]
    axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
    srt = idx[np.argsort(pts[:, axis], kind="stable")]
    half = len(srt) // 2
    _split(P, srt[:half], size, out)
    _split(P, srt[half:], size, out)


def plane_basis(u: np.ndarray) -> np.ndarray:
    """Two orthonormal axes (2, 3) normal to the unit vector ``u``."""
    a = np.eye(3)[int(np.argmin(np.abs(u)))]
    e1 = np.cross(u, a)
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(u, e1)])


_BLOCKS: dict[tuple, Blocks] = {}


def blocks_of(P2: np.ndarray, u: np.ndarray, size: int = BLOCK_SIZE) -> Blocks:
    """:class:`Blocks` of the points P2 (n2, 3) for the force direction ``u`` (kept for the last 4)."""
    key = (P2.shape, P2.tobytes(), u.tobytes(), size)
    hit = _BLOCKS.get(key)
    if hit is not None:
        return hit
    basis = plane_basis(u)
    parts: list[np.ndarray] = []
    _split(P2, np.arange(len(P2)), size, parts)
    order = np.concatenate(parts)
    starts = np.concatenate([[0], np.cumsum([len(p) for p in parts])])
    q = P2 @ basis.T
    c2 = np.array([q[p].mean(axis=0) for p in parts])
    r2 = np.array([np.max(np.linalg.norm(q[p] - c, axis=1)) for p, c in zip(parts, c2)])
    c3 = np.array([P2[p].mean(axis=0) for p in parts])
    r3 = np.array([np.max(np.linalg.norm(P2[p] - c, axis=1)) for p, c in zip(parts, c3)])
    pad = 1e-12 + 1e-9 * float(np.max(np.linalg.norm(P2, axis=1), initial=0.0))
    padded = np.empty((len(parts), size), dtype=np.intp)
    real = np.zeros((len(parts), size), dtype=bool)
    for k, p in enumerate(parts):
        padded[k] = p[0]
        padded[k, :len(p)] = p
        real[k, :len(p)] = True
    b = Blocks(order, starts, basis, c2, r2 * (1 + 1e-9) + pad, c3, r3 * (1 + 1e-9) + pad,
               float(np.max(np.linalg.norm(P2, axis=1), initial=0.0)), padded, real)
    if len(_BLOCKS) >= 4:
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
    line at distance ``h`` lies within ``asin(h / r) <= pi h / (2 r)`` of the line's direction
    (mod pi), so when the two blocks' discs are seen in directions at least ``Delta`` apart (mod pi)
    ``h >= 2 Delta / (pi (1 / r1 + 1 / r2))`` with ``r1, r2`` the discs' nearest distances.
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
    h *= 2.0 / np.pi * (1 - 1e-9)
    h -= 1e-12
    return np.maximum(np.nan_to_num(h, nan=0.0), 0.0, out=h)


@dataclass(frozen=True)
class _Static:
    """COM-independent bounds of the tiles (row block x column block) of one row chunk."""

    pen_min: np.ndarray   # least static penalty of each tile, (nb1, nb2)
    err: np.ndarray       # round-off margin (m^2) of the computed squared torque distance, (nb1, nb2)


_TILES: dict[int, tuple[np.ndarray, _Static]] = {}


def _static_bounds(nn: np.ndarray, pen: np.ndarray, rows: Blocks, cols: Blocks, R: float) -> _Static:
    """:class:`_Static` of a chunk's static terms (kept with them)."""
    hit = _TILES.get(id(pen))
    if hit is not None and hit[0] is pen:
        return hit[1]
    m = np.minimum.reduceat(pen[rows.order][:, cols.order], cols.starts[:-1], axis=1)
    m = np.minimum.reduceat(m, rows.starts[:-1], axis=0)
    d = np.linalg.norm(rows.centre3[:, None, :] - cols.centre3[None, :, :], axis=2)
    d -= rows.radius3[:, None] + cols.radius3[None, :] + 1e-7 * R
    with np.errstate(divide="ignore"):
        err = ROUND_OFF * R * R * (1.0 + R / np.maximum(d, 0.0)) ** 2
    out = _Static(m, err)
    if not pen.flags.writeable:
        if len(_TILES) >= 8:
            _TILES.pop(next(iter(_TILES)))
        _TILES[id(pen)] = (pen, out)
    return out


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

    @classmethod
    def of(cls, P1: np.ndarray, P2: np.ndarray, p_com: np.ndarray, u: np.ndarray | None) -> _Chunk:
        d1 = p_com - P1
        mm = d1 @ P2.T
        e = np.einsum("ij,ij->i", d1, P1)
        dd = np.einsum("ij,ij->i", d1, d1)
        if u is None:
            return cls(mm, e, dd, None, None, None)
        return cls(mm, e, dd, P1 @ u, P2 @ u, d1 @ u)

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


def _cost(ch: _Chunk, nn: np.ndarray, pen: np.ndarray, r, c, f, weights: BalanceWeights) -> np.ndarray:
    """``J`` of the pairs ``(r[k], c[k])`` (flat indices ``f``) of a chunk, in pair_cost_matrix's order of operations."""
    nk = nn.take(f)
    r1p, t2 = ch.geometry(nk, r, c, f)
    pk = pen.take(f)
    J = None
    with np.errstate(invalid="ignore"):
        if weights.alpha:
            t = np.multiply(2.0, r1p)
            t -= 1.0
            np.multiply(t, t, out=t)
            np.multiply(weights.alpha, t, out=t)
            J = np.add(pk, t, out=t)
        if J is None:
            J = pk.copy()
        if weights.beta:
            np.multiply(weights.beta, t2, out=t2)
            J += t2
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


def pruned_grid(P1: np.ndarray, P2: np.ndarray, p_com, weights: BalanceWeights,
                f_dir=None) -> tuple[int, int, float, int]:
    """The argmin of ``J`` over all pairs of rows of P1 (n1, 3) and P2 (n2, 3), pruned by bounds.

    The same pair, cost and tie-break (the first pair in row-major order) as the full grid
    (:func:`dmgplan.balance.cost.pair_grid`). Returns (i, j, J_min, chunks); ``(0, 0, inf)`` when no
    pair has a finite cost.
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    pc = np.asarray(p_com, dtype=float)
    n2 = len(P2)
    u = None if f_dir is None else unit_direction(f_dir)
    axis = np.array([0.0, 0.0, 1.0]) if u is None else u
    cols = blocks_of(P2, axis)
    R = max(cols.scale, float(np.max(np.abs(P1), initial=0.0)) * 2) + float(np.linalg.norm(pc))
    best_J, best_k = math.inf, -1
    chunks = 0
    for sl in pair_chunks(len(P1), n2):
        chunks += 1
        rows = blocks_of(P1[sl], axis)
        nn, pen = _static_terms(P1[sl], P2, weights)
        st = _static_bounds(nn, pen, rows, cols, R)
        h = torque_lower_bound(pc, rows, cols)
        h *= h
        h -= st.err
        np.maximum(h, 0.0, out=h)
        lb = st.pen_min + weights.beta * h
        ch = _Chunk.of(P1[sl], P2, pc, u)
        flat = lb.ravel()
        k0 = min(len(flat), max(16, int(FIRST_CELLS * len(flat))))
        first = np.argpartition(flat, k0 - 1)[:k0] if k0 < len(flat) else np.arange(len(flat))
        seen = np.zeros(len(flat), dtype=bool)
        for sel in (first, None):
            if sel is None:
                seen[first] = True
                sel = np.flatnonzero(~seen & ~(flat > best_J))
            if len(sel) == 0:
                continue
            r, c = _tile_pairs(rows, cols, *np.divmod(sel, lb.shape[1]))
            f = r * n2 + c
            J = _cost(ch, nn, pen, r, c, f, weights)
            m = float(J.min())
            if m < best_J or (m == best_J and m < math.inf):
                k = int(np.min(f[J == m])) + sl.start * n2
                if m < best_J or k < best_k:
                    best_J, best_k = m, k
    if best_k < 0:
        return 0, 0, math.inf, chunks
    i, j = divmod(best_k, n2)
    return i, j, best_J, chunks


def pairs_within(P1: np.ndarray, P2: np.ndarray, p_com, f_com, t_max: float, f_max: float,
                 weights: BalanceWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs whose torque error is at most ``t_max`` (N m) and force error at most ``f_max`` (N).

    The errors are :func:`dmgplan.balance.tiebreak.pair_error_matrices`' (``|f_com| |r_a x f_hat|``
    and ``|f_com| |r1' - r2'|``, WB eq. 9) at the COM, bit for bit; a tile of pairs whose torque
    bound (:func:`torque_lower_bound`) exceeds ``t_max`` is not evaluated. ``weights`` only names
    the cached static terms of the grid (:func:`dmgplan.balance.cost._static_terms`).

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
    R = max(cols.scale, float(np.max(np.abs(P1), initial=0.0)) * 2) + float(np.linalg.norm(pc))
    out_f, out_t = [], []
    for sl in pair_chunks(len(P1), n2):
        rows = blocks_of(P1[sl], u)
        nn, pen = _static_terms(P1[sl], P2, weights)
        st = _static_bounds(nn, pen, rows, cols, R)
        h = torque_lower_bound(pc, rows, cols)
        h *= h
        h -= st.err
        np.maximum(h, 0.0, out=h)
        tiles = np.flatnonzero(~(W * np.sqrt(h).ravel() > t_max))
        if len(tiles) == 0:
            continue
        r, c = _tile_pairs(rows, cols, *np.divmod(tiles, h.shape[1]), exact=True)
        f = r * n2 + c
        nk = nn.take(f)
        r1p, perp = _Chunk.of(P1[sl], P2, pc, u).geometry(nk, r, c, f)
        with np.errstate(invalid="ignore"):
            t = W * np.sqrt(perp)
            fe = W * np.abs(2.0 * r1p - 1.0)
        bad = ~(nk > 0) | np.isnan(t) | np.isnan(fe)
        t = np.where(bad, np.inf, t)
        fe = np.where(bad, np.inf, fe)
        ok = (t <= t_max) & (fe <= f_max)
        out_f.append(f[ok] + sl.start * n2)
        out_t.append(t[ok])
    if not out_f:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros(0)
    f = np.concatenate(out_f)
    t = np.concatenate(out_t)
    o = np.argsort(f, kind="stable")
    i, j = np.divmod(f[o], n2)
    return i, j, t[o]
