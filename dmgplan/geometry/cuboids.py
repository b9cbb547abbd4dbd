"""Terraced parts with axis-aligned walls as unions of boxes, and certain verdicts of oriented boxes.

A closed part whose triangles are all horizontal or vertical, with every vertical triangle in a
plane ``x = const`` or ``y = const`` (a plate with slots, a raised rim and feet, drawn on a grid), is
exactly a union of axis-aligned boxes: over each cell of the grid of its vertices' distinct ``x``
and ``y`` no wall passes, so the material is the same set of height intervals over the whole cell;
that column is read at the cell's centre with the exact vertical-ray test of
:class:`~dmgplan.geometry.crossings.CrossingIndex` (the winding number between consecutive levels).
Cells with equal columns are merged along ``y``, then along ``x``. :meth:`CuboidUnion.of` checks
the result against the part's volume and refuses (None) anything else.

:meth:`CuboidUnion.verdicts` decides oriented boxes (gripper boxes) against the union, each
verdict proved with a margin (m):

- *apart*: for every piece whose bounding box comes within the margin of the box's, one of the
  other axes of the box-box separating-axis test (the box's three axes and their nine cross
  products with the coordinate axes) separates the two by more than the margin. No point of the box is then within
  the margin of the material.
- *crossing*: the box holds, at least the margin inside it, a point inside a piece by more than
  the margin (common to the box and the piece shrunk by twice the margin, found by alternating
  projections between the two from the box's centre) and a point outside every piece by more than
  the margin (a corner or a face centre of the box shrunk by the margin). The box is convex, so
  the segment between the two stays the margin inside it and meets the part's surface there: the
  part's surface enters the box by at least the margin.

Everything else is left undecided.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dmgplan.geometry.crossings import CrossingIndex
from dmgplan.geometry.vectors import sorted_unique

MAX_CELLS = 40_000
"""Largest grid of distinct x and y (cells) decomposed; a finer part is left to other tests."""

MAX_PIECES = 4096
"""Largest number of boxes kept (the verdicts compare every gripper box with every piece's box)."""

_PROJECTIONS = 4
"""Rounds of alternating projection (box, piece) in the search for a common point."""

_AIM = 1000.0
"""The projections aim this many margins inside both boxes (overlaps thinner than that are left to
other tests)."""

_MIN_AXIS = 1e-4
"""Cross-product axes shorter than this (nearly parallel edges) are not used: on them round-off
would approach the margin; the face axes decide those configurations."""

_WITNESSES = np.array([[i, j, k] for i in (-1.0, 0.0, 1.0) for j in (-1.0, 0.0, 1.0) for k in (-1.0, 0.0, 1.0)
                       if abs(i) + abs(j) + abs(k) in (1.0, 3.0)])  # (14, 3): corners and face centres


@dataclass(frozen=True)
class CuboidUnion:
    """A part as the union of axis-aligned boxes ``lo[p] <= x <= hi[p]``.

    Attributes
    ----------
    lo, hi : ndarray, shape (P, 3)
        Corners of the pieces (m).
    """

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, index: CrossingIndex, volume: float) -> CuboidUnion | None:
        """The exact decomposition of a terraced part with axis-aligned walls, or None.

        Parameters
        ----------
        index : CrossingIndex
            The part's vertical-ray index (its triangles, facing signs and terrace flag).
        volume : float
            The part's enclosed volume (m^3, from its triangles); the pieces must add up to it
            (relative 1e-9), else None.
        """
        if not index.flat:
            return None
        tri, sigma = index.tri, index.sigma
        walls = tri[sigma == 0]
        if len(walls) and not np.all((np.ptp(walls[:, :, 0], axis=1) == 0) | (np.ptp(walls[:, :, 1], axis=1) == 0)):
            return None
        xs, ys = sorted_unique(tri[:, :, 0]), sorted_unique(tri[:, :, 1])
        if len(xs) < 2 or len(ys) < 2 or (len(xs) - 1) * (len(ys) - 1) > MAX_CELLS:
            return None
        columns = _columns(index, xs, ys)
        if columns is None:
            return None
        lo, hi = _merge(xs, ys, columns)
        if len(lo) == 0 or len(lo) > MAX_PIECES:
            return None
        total = float(np.prod(hi - lo, axis=1).sum())
        if abs(total - volume) > 1e-9 * max(abs(volume), 1e-300):
            return None
        return cls(lo, hi)

    def __len__(self) -> int:
        return len(self.lo)

    def verdicts(self, c, u, h, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """Oriented boxes certainly apart from the union, and boxes certainly touching its surface.

        Parameters
        ----------
        c : ndarray, shape (3, M)
            Centres (m).
        u : ndarray, shape (3, 3, M)
            ``u[j, i]``: component j of the unit axis i.
        h : ndarray, shape (3, M)
            Half extents (m).
        margin : float
            Distance (m) each certificate keeps from the boundary.

        Returns
        -------
        apart, crossing : ndarray of bool, shape (M,) each
        """
        M = c.shape[1]
        apart, crossing = np.ones(M, dtype=bool), np.zeros(M, dtype=bool)
        if M == 0:
            return apart, crossing
        e = sum(np.abs(u[:, i]) * h[i] for i in range(3))  # (3, M): half extents of the bounding boxes
        step = max(1, 4_000_000 // max(len(self.lo), 1))
        for s in range(0, M, step):
            sl = slice(s, s + step)
            a, x = self._verdicts(c[:, sl], u[:, :, sl], h[:, sl], e[:, sl], margin)
            apart[sl], crossing[sl] = a, x
        return apart, crossing

    def _verdicts(self, c, u, h, e, margin: float) -> tuple[np.ndarray, np.ndarray]:
        M = c.shape[1]
        near = np.ones((M, len(self.lo)), dtype=bool)
        for j in range(3):
            near &= (c[j, :, None] - e[j, :, None] <= self.hi[None, :, j] + margin)
            near &= (c[j, :, None] + e[j, :, None] >= self.lo[None, :, j] - margin)
        m, p = np.nonzero(near)  # pairs not separated along a coordinate axis
        sep = _separated(c[:, m], u[:, :, m], h[:, m], self.lo[p], self.hi[p], margin)
        m, p = m[~sep], p[~sep]  # a separated pair has no witness either: the box is beyond the margin
        apart = np.bincount(m, minlength=M) == 0
        lo, hi = self.lo[p], self.hi[p]
        # witnesses: corners and face centres of each box shrunk by the margin
        hb = np.maximum(h - margin, 0.0)
        pts = c[None, :, m] + np.einsum("wi,jik->wjk", _WITNESSES, u[:, :, m] * hb[None, :, m])  # (W, 3, K)
        held = np.ones(pts.shape[::2], dtype=bool)  # (W, K): within the margin of the piece
        deep = np.ones(pts.shape[::2], dtype=bool)  # (W, K): inside the piece by twice the margin
        for j in range(3):
            x = pts[:, j]
            held &= (x >= lo[:, j] - margin) & (x <= hi[:, j] + margin)
            deep &= (x > lo[:, j] + 2 * margin) & (x < hi[:, j] - 2 * margin)
        inside = deep.any(axis=0)
        todo = np.flatnonzero(~inside)
        if len(todo):
            k = m[todo]
            inside[todo] = _common_point(c[:, k], u[:, :, k], h[:, k], lo[todo] + 2 * margin, hi[todo] - 2 * margin,
                                         margin)
        covered = np.zeros((len(_WITNESSES), M), dtype=bool)
        w, k = np.nonzero(held)
        covered[w, m[k]] = True
        crossing = (np.bincount(m[inside], minlength=M) > 0) & (~covered).any(axis=0)
        return apart, crossing


def _columns(index: CrossingIndex, xs: np.ndarray, ys: np.ndarray):
    """The material over each grid cell: a list per cell (row-major, x slowest) of (z0, z1) tuples,
    or None when a column is not a set of intervals (winding numbers other than 0 and 1)."""
    cx, cy = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    X, Y = np.meshgrid(cx, cy, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    inside = index._in_box(x, y)
    cols: list[tuple] = [() for _ in range(len(x))]
    sel = np.flatnonzero(inside)
    if len(sel) == 0:
        return cols
    pid, t = index._covering(x[sel], y[sel], index._cells(x[sel], y[sel]))
    z = index.tri[t, 0, 2]
    order = np.lexsort((-z, pid))
    pid, t, z = pid[order], t[order], z[order]
    bounds = np.searchsorted(pid, np.arange(len(sel) + 1))
    sig = index.sigma[t].astype(int)
    for q in range(len(sel)):
        a, b = bounds[q], bounds[q + 1]
        if a == b:
            continue
        col = _intervals(z[a:b], sig[a:b])
        if col is None:
            return None
        cols[int(sel[q])] = col
    return cols


def _intervals(z: np.ndarray, sig: np.ndarray):
    """Material intervals of one column from its crossings sorted top down: heights (n,), facing
    signs (n,) (+1 a top, -1 a bottom) -> tuple of (z0, z1), or None for a winding number not 0/1."""
    levels, start = np.unique(-z, return_index=True)  # descending heights, first index of each
    levels = -levels
    wind = np.cumsum(np.add.reduceat(sig, start))  # winding number just below each level
    if np.any((wind != 0) & (wind != 1)):
        return None
    out = []
    for k in np.flatnonzero(wind == 1):
        if k + 1 >= len(levels):
            return None  # material below the lowest triangle: not closed
        out.append((float(levels[k + 1]), float(levels[k])))
    return tuple(out)


def _merge(xs, ys, cols) -> tuple[np.ndarray, np.ndarray]:
    """Boxes of equal columns: runs of cells along y, then runs of equal runs along x."""
    ni, nj = len(xs) - 1, len(ys) - 1
    open_runs: dict[tuple, list] = {}  # (j0, j1, z0, z1) -> [i0, i1]
    done: list[tuple] = []
    for i in range(ni):
        runs = set()
        j = 0
        while j < nj:
            col = cols[i * nj + j]
            k = j
            while k + 1 < nj and cols[i * nj + k + 1] == col:
                k += 1
            runs.update((j, k + 1, z0, z1) for z0, z1 in col)
            j = k + 1
        for key in list(open_runs):
            if key not in runs:
                done.append((key, open_runs.pop(key)))
        for key in runs:
            if key in open_runs:
                open_runs[key][1] = i + 1
            else:
                open_runs[key] = [i, i + 1]
    done += list(open_runs.items())
    done.sort(key=lambda r: (r[1][0], r[0]))
    lo = np.array([[xs[i0], ys[j0], z0] for (j0, _j1, z0, _z1), (i0, _i1) in done], dtype=float).reshape(-1, 3)
    hi = np.array([[xs[i1], ys[j1], z1] for (_j0, j1, _z0, z1), (_i0, i1) in done], dtype=float).reshape(-1, 3)
    return lo, hi


def _separated(c, u, h, lo, hi, margin: float) -> np.ndarray:
    """Pairs (box K, piece K) separated by more than ``margin`` along one of the box's axes or
    their cross products with the coordinate axes -> bool (K,) (the coordinate axes themselves are
    the caller's bounding-box test). The cross products are tried on the pairs the box's axes
    leave."""
    pc, ph = (lo + hi).T / 2, (hi - lo).T / 2  # (3, K)
    t = pc - c  # (3, K)
    au = np.abs(u)
    sep = np.zeros(c.shape[1], dtype=bool)
    for i in range(3):  # the box's axes
        sep |= np.abs(t[0] * u[0, i] + t[1] * u[1, i] + t[2] * u[2, i]) - h[i] - \
            (au[0, i] * ph[0] + au[1, i] * ph[1] + au[2, i] * ph[2]) > margin
    rest = np.flatnonzero(~sep)
    if len(rest) == 0:
        return sep
    t, u, au, h, ph = t[:, rest], u[:, :, rest], au[:, :, rest], h[:, rest], ph[:, rest]
    cross = np.zeros(len(rest), dtype=bool)
    for j in range(3):  # e_j x u_i
        j1, j2 = (j + 1) % 3, (j + 2) % 3
        for i in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            # a = e_j x u_i has components a[j1] = -u[j2, i], a[j2] = u[j1, i], a[j] = 0
            norm = np.sqrt(u[j1, i] ** 2 + u[j2, i] ** 2)
            proj = np.abs(-t[j1] * u[j2, i] + t[j2] * u[j1, i])
            r_piece = ph[j1] * au[j2, i] + ph[j2] * au[j1, i]
            r_box = h[i1] * au[j, i2] + h[i2] * au[j, i1]  # |a . u_l| = |u[j, m]| for {i, l, m} = {0, 1, 2}
            cross |= (norm > _MIN_AXIS) & (proj - r_piece - r_box > margin * norm)
    sep[rest] = cross
    return sep


def _common_point(c, u, h, lo, hi, margin: float) -> np.ndarray:
    """Pairs (oriented box K, axis-aligned box ``lo..hi`` K) with a point found in both, ``margin``
    inside the oriented box and strictly inside ``lo..hi`` -> bool (K,).

    Alternating projections from the oriented box's centre onto the two boxes, each shrunk by
    :data:`_AIM` margins more than the test asks (the iterates head for the inside of the common
    part, not its boundary).
    """
    K = c.shape[1]
    found = np.zeros(K, dtype=bool)
    aim = _AIM * margin
    alo, ahi = lo.T + aim, hi.T - aim
    ok = np.all(alo < ahi, axis=0)
    alo, ahi = np.minimum(alo, ahi), np.maximum(alo, ahi)
    hin, haim = np.maximum(h - margin, 0.0), np.maximum(h - aim, 0.0)
    x = c.copy()
    for _ in range(_PROJECTIONS):
        y = np.clip(x, alo, ahi)  # nearest point of the (shrunk) axis-aligned box
        q = np.einsum("jk,jik->ik", y - c, u)  # y in the oriented box's frame
        found |= ok & np.all(np.abs(q) <= hin, axis=0)  # y lies inside lo..hi by construction
        x = c + np.einsum("jik,ik->jk", u, np.clip(q, -haim, haim))  # nearest point of the (shrunk) oriented box
        found |= ok & np.all((x > lo.T) & (x < hi.T), axis=0)  # x lies inside the oriented box by construction
    return found
