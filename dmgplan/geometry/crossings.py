"""Exact inside tests of closed triangle surfaces by vertical rays, at a cost per point that does
not grow with the number of triangles.

The winding number of a closed, outward-oriented surface at a point ``p`` not on it is the signed
number of its triangles that the ray from ``p`` straight up (+z) crosses: +1 for a triangle whose
outward normal points up, -1 for one whose normal points down (vertical triangles are never
crossed by a vertical ray). So ``p`` is inside (winding number > 0.5, the union of overlapping
parts) when that count is at least 1. Whether the ray crosses a triangle is two questions:

- does ``(p_x, p_y)`` lie in the triangle's projection on the x-y plane? Decided by the signs of
  three 2-D orientation determinants, each *exactly*: a floating-point value is trusted when it
  exceeds Shewchuk's error bound for ``orient2d`` (its ``ccwerrboundA``), and the few others are
  recomputed in rational arithmetic. A point exactly on a projected edge is treated as if moved by
  ``(eps, eps^2)`` (a symbolic perturbation, the same for every triangle), so that of two triangles
  sharing an edge exactly the right number count it: the count is the winding number at that moved
  point, and every point is decided.
- is ``p`` below the triangle? The sign of ``n . (p - a)`` with the triangle's outward normal ``n``
  (for a horizontal triangle the sign of ``p_z - a_z``, exact).

Only the triangles whose x-y bounding box holds ``p`` can be crossed; a uniform grid over the
x-y plane lists, per cell, the triangles whose (slightly grown) boxes meet it, so a query tests a
handful of triangles (:class:`CrossingIndex`).

A *terraced* part -- every triangle horizontal or vertical, as an extruded outline with holes and
slots is, or a plate with a raised rim and feet -- has over a grid cell that no vertical
triangle's box meets the same horizontal triangles above and below every point of the cell: one
test at the cell's centre gives the column of material there (``zlo < z < zhi``, or none), which
decides every point in the cell by two comparisons; only points in the cells along the walls test
triangles. The same columns and the walls' segments prove gripper boxes clear of the part
(:meth:`CrossingIndex.boxes_apart`).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from dmgplan.geometry.vectors import sorted_unique

_EPS = 2.0 ** -53
ORIENT_BOUND = (3.0 + 16.0 * _EPS) * _EPS
"""Relative error bound of the floating-point ``orient2d`` determinant (Shewchuk's ``ccwerrboundA``):
a value larger than this times the sum of the magnitudes of its two products has the exact sign."""

PAD = 1e-7
"""Growth of the triangles' boxes (and of the grid cells), as a fraction of the part's size: far
above the round-off of locating a point in a cell, and the largest margin :meth:`CrossingIndex.inside_by`
decides with."""


def orient_signs(ux, uy, vx, vy, px, py) -> np.ndarray:
    """Exact signs (-1, 0, 1) of ``(v - u) x (p - u)`` for arrays of 2-D points, shape (N,) each -> int (N,)."""
    left = (vx - ux) * (py - uy)
    right = (vy - uy) * (px - ux)
    det = left - right
    out = np.sign(det).astype(np.int8)
    size = np.abs(left) + np.abs(right)  # zero only when both products are exactly zero
    unsure = np.flatnonzero((np.abs(det) <= ORIENT_BOUND * size) & (size > 0))
    for i in unsure.tolist():
        e = ((Fraction(float(vx[i])) - Fraction(float(ux[i]))) * (Fraction(float(py[i])) - Fraction(float(uy[i])))
             - (Fraction(float(vy[i])) - Fraction(float(uy[i]))) * (Fraction(float(px[i])) - Fraction(float(ux[i]))))
        out[i] = (e > 0) - (e < 0)
    return out


class CrossingIndex:
    """Exact inside test of one closed, outward-oriented part by vertical rays over a grid.

    Parameters
    ----------
    triangles : array_like, shape (T, 3, 3)
        The part's surface (m); shared corners must be equal floats.
    cells : int
        About how many grid cells to lay over the part's x-y box (default: sixteen per triangle,
        at most 65,536).
    """

    def __init__(self, triangles, cells: int | None = None):
        tri = np.ascontiguousarray(triangles, dtype=float).reshape(-1, 3, 3)
        self.tri = tri
        pts = tri.reshape(-1, 3)
        self.lo, self.hi = pts.min(axis=0), pts.max(axis=0)
        self.size = float(np.max(self.hi - self.lo))
        self.pad = PAD * self.size
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        self.sigma = orient_signs(a[:, 0], a[:, 1], b[:, 0], b[:, 1], c[:, 0], c[:, 1])  # (T,) facing up / down / vertical
        # corners in counter-clockwise order of the projection (vertical triangles as they are)
        ccw = tri.copy()
        down = self.sigma < 0
        ccw[down, 1], ccw[down, 2] = tri[down, 2], tri[down, 1]
        self.ccw = ccw
        self.normal = np.cross(b - a, c - a)  # (T, 3) outward, not normalised
        self.box_lo, self.box_hi = tri.min(axis=1), tri.max(axis=1)  # (T, 3)
        self._grid(len(tri) * 16 if cells is None else cells)
        self._terraces()

    # -- the grid ---------------------------------------------------------------------------
    def _grid(self, cells: int) -> None:
        ext = np.maximum(self.hi[:2] - self.lo[:2], 1e-12 * max(self.size, 1e-300))
        cells = int(min(max(cells, 1), 65536))
        h = float(np.sqrt(ext[0] * ext[1] / cells))
        self.n = np.clip(np.ceil(ext / max(h, 1e-300)).astype(np.int64), 1, 1024)
        self.h = ext / self.n
        lo = np.floor((self.box_lo[:, :2] - self.pad - self.lo[:2]) / self.h).astype(np.int64)
        hi = np.floor((self.box_hi[:, :2] + self.pad - self.lo[:2]) / self.h).astype(np.int64)
        lo = np.clip(lo, 0, self.n - 1)
        hi = np.clip(hi, 0, self.n - 1)
        cnt = hi - lo + 1
        per = cnt[:, 0] * cnt[:, 1]
        t = np.repeat(np.arange(len(self.tri)), per)
        k = np.arange(len(t)) - np.repeat(np.cumsum(per) - per, per)
        cell = (lo[t, 0] + k // cnt[t, 1]) * self.n[1] + lo[t, 1] + k % cnt[t, 1]
        order = np.argsort(cell, kind="stable")
        self.cell_tri = t[order].astype(np.int64)
        self.cell_start = np.searchsorted(cell[order], np.arange(int(self.n[0] * self.n[1]) + 1))

    def _cells(self, x, y) -> np.ndarray:
        """Grid cell of each point (clipped to the grid), shape (N,)."""
        i = np.clip(np.floor((x - self.lo[0]) / self.h[0]).astype(np.int64), 0, self.n[0] - 1)
        j = np.clip(np.floor((y - self.lo[1]) / self.h[1]).astype(np.int64), 0, self.n[1] - 1)
        return i * self.n[1] + j

    def _in_box(self, x, y) -> np.ndarray:
        """Points whose projection lies in the part's x-y box (the grid), shape (N,) bool."""
        return (x >= self.lo[0]) & (x <= self.hi[0]) & (y >= self.lo[1]) & (y <= self.hi[1])

    def _pairs(self, cell: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, triangle) pairs: every triangle listed in each point's cell -> two int arrays (M,)."""
        s, e = self.cell_start[cell], self.cell_start[cell + 1]
        cnt = e - s
        pid = np.repeat(np.arange(len(cell)), cnt)
        k = np.arange(len(pid)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        return pid, self.cell_tri[s[pid] + k]

    # -- terraced parts ------------------------------------------------------------------------
    def _terraces(self) -> None:
        """Find whether every triangle of the part is horizontal or vertical, and then the column
        of material over every grid cell that no vertical triangle's (grown) box meets.

        Such a cell's column crosses the same horizontal triangles wherever the point is in it:
        one bottom (facing down, at ``zlo``) and one top (facing up, at ``zhi``) make it
        ``state`` 1 (material exactly for ``zlo < z < zhi``), none ``state`` 0 (no material);
        anything else, and the cells along the walls, are ``state`` -1 (points there count).
        """
        self.flat = False
        z = self.tri[:, :, 2]
        if not np.all((z == z[:, :1]).all(axis=1)[self.sigma != 0]):
            return
        ncell = int(self.n[0] * self.n[1])
        state = np.full(ncell, -1, dtype=np.int8)
        zlo, zhi = np.zeros(ncell), np.zeros(ncell)
        listed = np.diff(self.cell_start)
        entry_cell = np.repeat(np.arange(ncell), listed)
        mixed = np.zeros(ncell, dtype=bool)
        mixed[entry_cell[self.sigma[self.cell_tri] == 0]] = True
        state[listed == 0] = 0
        fill = np.flatnonzero((listed > 0) & ~mixed)
        if len(fill):
            i, j = fill // self.n[1], fill % self.n[1]
            pid, t = self._covering(self.lo[0] + (i + 0.5) * self.h[0], self.lo[1] + (j + 0.5) * self.h[1], fill)
            cnt = np.bincount(pid, minlength=len(fill))
            up = np.bincount(pid, weights=self.sigma[t] > 0, minlength=len(fill))
            top = np.full(len(fill), -np.inf)
            bot = np.full(len(fill), np.inf)
            np.maximum.at(top, pid[self.sigma[t] > 0], z[t[self.sigma[t] > 0], 0])
            np.minimum.at(bot, pid[self.sigma[t] < 0], z[t[self.sigma[t] < 0], 0])
            one = (cnt == 2) & (up == 1) & (bot < top)
            state[fill[cnt == 0]] = 0
            state[fill[one]] = 1
            zlo[fill[one]], zhi[fill[one]] = bot[one], top[one]
        self.flat, self.state, self.zlo, self.zhi = True, state, zlo, zhi
        # every cell: the lowest and highest point of the triangles listed in it (nothing above or
        # below them in the cell's column)
        self.zbot = np.full(ncell, np.inf)
        self.ztop = np.full(ncell, -np.inf)
        np.minimum.at(self.zbot, entry_cell, self.box_lo[self.cell_tri, 2])
        np.maximum.at(self.ztop, entry_cell, self.box_hi[self.cell_tri, 2])
        # the walls as segments of the x-y plane (a vertical triangle projects onto one)
        w = self.tri[self.sigma == 0][:, :, :2]  # (W, 3, 2)
        d = np.stack([np.sum((w[:, i] - w[:, j]) ** 2, axis=1) for i, j in ((0, 1), (1, 2), (2, 0))], axis=1)
        k = np.argmax(d, axis=1)
        a, b = w[np.arange(len(w)), k], w[np.arange(len(w)), (k + 1) % 3]
        seg = sorted_unique(np.sort(np.stack([a, b], axis=1).view(np.complex128)[..., 0], axis=1), axis=0)
        self.walls = np.stack([seg.real, seg.imag], axis=-1).reshape(-1, 2, 2)  # (S, 2 ends, 2)

    # -- queries ------------------------------------------------------------------------------
    def _covering(self, x, y, cell) -> tuple[np.ndarray, np.ndarray]:
        """(point, triangle) pairs of the non-vertical triangles whose projection covers each point
        (N,) (ties broken by the symbolic shift) -> two int arrays."""
        pid, t = self._pairs(cell)
        keep = self.sigma[t] != 0
        pid, t = pid[keep], t[keep]
        px, py = x[pid], y[pid]
        inside = np.ones(len(t), dtype=bool)
        c = self.ccw
        for s in range(3):
            u, v = c[t, s], c[t, (s + 1) % 3]
            sign = orient_signs(u[:, 0], u[:, 1], v[:, 0], v[:, 1], px, py)
            dy, dx = v[:, 1] - u[:, 1], v[:, 0] - u[:, 0]
            tie = np.where(dy != 0, -np.sign(dy), np.sign(dx))
            inside &= (sign > 0) | ((sign == 0) & (tie > 0))
        return pid[inside], t[inside]

    def _count(self, x, y, z, cell) -> np.ndarray:
        """Signed number of triangles crossed by the upward rays from the points (N,) -> float (N,)."""
        pid, t = self._covering(x, y, cell)
        a, n = self.tri[t, 0], self.normal[t]
        off = n[:, 0] * (x[pid] - a[:, 0]) + n[:, 1] * (y[pid] - a[:, 1]) + n[:, 2] * (z[pid] - a[:, 2])
        w = np.where(self.sigma[t] * off < 0, self.sigma[t], 0).astype(float)
        return np.bincount(pid, weights=w, minlength=len(x))

    def contains(self, x, y, z) -> np.ndarray:
        """Exact inside test (winding number > 0.5) of points by coordinates, shape (N,) each -> bool (N,).

        Points on the surface itself (or within round-off of a sloping triangle) may go either way.
        """
        x, y, z = (np.asarray(a, dtype=float).reshape(-1) for a in (x, y, z))
        box = self._in_box(x, y)
        cell = self._cells(x, y)
        out = np.zeros(len(x), dtype=bool)
        rest = np.flatnonzero(box)
        if self.flat:
            st = self.state[cell]
            out = box & (st == 1) & (z > self.zlo[cell]) & (z < self.zhi[cell])
            rest = np.flatnonzero(box & (st < 0))
        if len(rest):
            out[rest] = self._count(x[rest], y[rest], z[rest], cell[rest]) > 0.5
        return out

    def boxes_apart(self, c, u, h, margin: float, max_walls: int = 4096, max_cells: int = 4096) -> np.ndarray:
        """Oriented boxes certainly farther than ``margin`` (m) from a terraced part -> bool (M,).

        Two certificates, for parts whose triangles are all horizontal or vertical (none
        otherwise):

        - the box's shadow on the x-y plane (the zonotope of its three half axes) is farther than
          ``margin`` from every wall segment (separating axes: the shadow's edge normals and the
          segment's), and no triangle lies over or under its centre: the box misses the part;
        - every grid cell that the shadow's box (grown by ``margin``) meets is empty, or holds the
          material ``zlo < z < zhi`` only and the box's height range stays ``margin`` clear of it,
          or the box's height range lies ``margin`` above or below every triangle listed in it.

        Parameters
        ----------
        c : ndarray, shape (3, M)
            Centres (m).
        u : ndarray, shape (3, 3, M)
            ``u[j, i]``: component j of box axis i.
        h : ndarray, shape (3, M)
            Half extents (m).
        """
        M = c.shape[1]
        if not self.flat or M == 0:
            return np.zeros(M, dtype=bool)
        g = u[:, :, :] * h[None, :, :]  # (3, 3, M): g[j, i], component j of half axis i
        ext = np.abs(g).sum(axis=1)  # (3, M): half extents of the box's bounding box
        apart = np.zeros(M, dtype=bool)
        if len(self.walls) <= max_walls:
            apart = self._shadow_clear(c, g[:2], ext[:2], margin)
        rest = np.flatnonzero(~apart)
        if len(rest):
            apart[rest] = self._columns_clear(c[:, rest], ext[:, rest], margin, max_cells)
        return apart

    def _columns_clear(self, c, ext, margin: float, max_cells: int) -> np.ndarray:
        """Boxes (bounding boxes c +- ext, (3, M)) whose cells' columns hold no material near them."""
        M = c.shape[1]
        i0 = np.clip(np.floor((c[0] - ext[0] - margin - self.lo[0]) / self.h[0]).astype(np.int64), 0, self.n[0] - 1)
        i1 = np.clip(np.floor((c[0] + ext[0] + margin - self.lo[0]) / self.h[0]).astype(np.int64), 0, self.n[0] - 1)
        j0 = np.clip(np.floor((c[1] - ext[1] - margin - self.lo[1]) / self.h[1]).astype(np.int64), 0, self.n[1] - 1)
        j1 = np.clip(np.floor((c[1] + ext[1] + margin - self.lo[1]) / self.h[1]).astype(np.int64), 0, self.n[1] - 1)
        ni, nj = i1 - i0 + 1, j1 - j0 + 1
        cnt = np.where(ni * nj <= max_cells, ni * nj, 0)
        box = np.repeat(np.arange(M), cnt)
        k = np.arange(len(box)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        cell = (i0[box] + k // nj[box]) * self.n[1] + j0[box] + k % nj[box]
        st = self.state[cell]
        zb0, zb1 = c[2, box] - ext[2, box], c[2, box] + ext[2, box]
        clear = (st == 0) | ((st == 1) & ((zb0 > self.zhi[cell] + margin) | (zb1 < self.zlo[cell] - margin)))
        clear |= (zb0 > self.ztop[cell] + margin) | (zb1 < self.zbot[cell] - margin)  # above or below all of it
        blocked = np.bincount(box[~clear], minlength=M) > 0
        return (cnt > 0) & ~blocked

    def _shadow_clear(self, c, g, ext, margin: float) -> np.ndarray:
        """Boxes (centres (3, M), shadow generators (2, 3, M), shadow half extents (2, M)) whose
        shadow keeps clear of every wall segment and lies off the part's shadow."""
        M = c.shape[1]
        a, b = self.walls[:, 0, :], self.walls[:, 1, :]  # (S, 2)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        # pairs whose boxes are not apart along x or y (the others are separated: a valid axis)
        near = np.ones((len(a), M), dtype=bool)
        for j in range(2):
            near &= (lo[:, j, None] <= c[j] + ext[j] + margin) & (hi[:, j, None] >= c[j] - ext[j] - margin)
        w, m = np.nonzero(near)
        sep = np.zeros(len(w), dtype=bool)
        a, b, cx, cy = a[w], b[w], c[0, m], c[1, m]
        gm = g[:, :, m]  # (2, 3, P)
        axes = [(-gm[1, i], gm[0, i]) for i in range(3)] + [(a[:, 1] - b[:, 1], b[:, 0] - a[:, 0])]
        for nx, ny in axes:
            r = sum(np.abs(nx * gm[0, i] + ny * gm[1, i]) for i in range(3))  # shadow's half width along n
            pc = nx * cx + ny * cy
            pa, pb = nx * a[:, 0] + ny * a[:, 1], nx * b[:, 0] + ny * b[:, 1]
            grow = margin * np.hypot(nx, ny)
            sep |= (np.minimum(pa, pb) > pc + r + grow) | (np.maximum(pa, pb) < pc - r - grow)
        apart = np.ones(M, dtype=bool)
        apart[m[~sep]] = False
        idx = np.flatnonzero(apart & self._in_box(c[0], c[1]))
        if len(idx):
            pid, _ = self._covering(c[0, idx], c[1, idx], self._cells(c[0, idx], c[1, idx]))
            apart[idx[np.bincount(pid, minlength=len(idx)) > 0]] = False
        return apart

    def outside_by(self, x, y, z, margin: float) -> np.ndarray:
        """Points (N,) by coordinates certainly farther than ``margin`` (m) from the material -> bool (N,).

        Decided off the walls only: outside the part's box by the margin, or in a cell of one
        column (or none) and ``margin`` clear of it (none when ``margin`` exceeds half the cells'
        growth, or the part is not terraced).
        """
        x, y, z = (np.asarray(a, dtype=float).reshape(-1) for a in (x, y, z))
        out = (x < self.lo[0] - margin) | (x > self.hi[0] + margin) | (y < self.lo[1] - margin) | \
            (y > self.hi[1] + margin) | (z < self.lo[2] - margin) | (z > self.hi[2] + margin)
        if not self.flat or not (0.0 <= margin <= 0.5 * self.pad):
            return out
        box = self._in_box(x, y)
        cell = self._cells(x, y)
        st = self.state[cell]
        clear = (st == 0) | ((st == 1) & ((z > self.zhi[cell] + margin) | (z < self.zlo[cell] - margin)))
        return out | (box & clear)

    def inside_by(self, x, y, z, margin: float) -> np.ndarray:
        """Points (N,) by coordinates inside and farther than ``margin`` (m) from every triangle -> bool (N,).

        Sound, not complete: a point is certified when the exact test says inside and no triangle
        listed in its cell has a box grown by ``margin`` that holds it (none certified when
        ``margin`` exceeds half the cells' growth).
        """
        x, y, z = (np.asarray(a, dtype=float).reshape(-1) for a in (x, y, z))
        out = np.zeros(len(x), dtype=bool)
        if not (0.0 <= margin <= 0.5 * self.pad):
            return out
        box = self._in_box(x, y)
        cell = self._cells(x, y)
        rest = np.flatnonzero(box)
        if self.flat:
            st = self.state[cell]
            out = box & (st == 1) & (z > self.zlo[cell] + margin) & (z < self.zhi[cell] - margin)
            rest = np.flatnonzero(box & (st < 0))
        if len(rest) == 0:
            return out
        ins = self.contains(x[rest], y[rest], z[rest])
        rest = rest[ins]
        pid, t = self._pairs(cell[rest])
        p = np.stack([x[rest], y[rest], z[rest]], axis=1)[pid]
        near = np.all((p >= self.box_lo[t] - margin) & (p <= self.box_hi[t] + margin), axis=1)
        close = np.zeros(len(rest), dtype=bool)
        close[pid[near]] = True
        out[rest] = ~close
        return out
