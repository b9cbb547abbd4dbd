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

A *right prism* along z -- every vertex at one of two heights ``z0 < z1``, every triangle either
horizontal (at ``z1`` facing up, at ``z0`` facing down) or vertical, as an extruded outline with
holes and slots is -- is inside at ``p`` exactly when ``z0 < p_z < z1`` and the point's projection
is covered by the top. The projection's outline is the projection of the vertical walls, so a grid
cell that no wall's box meets is covered throughout or not at all: one test at its centre decides
every point in it, and only points in the cells along the walls test triangles.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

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
    unsure = np.flatnonzero(np.abs(det) <= ORIENT_BOUND * (np.abs(left) + np.abs(right)))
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
        self._prism()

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

    # -- right prisms -------------------------------------------------------------------------
    def _prism(self) -> None:
        """Find whether the part is a right prism along z, and then the state of every grid cell."""
        self.levels = None
        z = self.tri[:, :, 2]
        levels = np.unique(z)
        flat = np.all(z == z[:, :1], axis=1)
        if len(levels) != 2 or not np.all(flat[self.sigma != 0]):
            return
        z0, z1 = float(levels[0]), float(levels[1])
        up, down = self.sigma > 0, self.sigma < 0
        if np.any(up & (z[:, 0] != z1)) or np.any(down & (z[:, 0] != z0)):
            return
        # cells that no vertical triangle's (grown) box meets: one state each, from their centre
        state = np.zeros(int(self.n[0] * self.n[1]), dtype=np.int8)
        listed = np.diff(self.cell_start)
        entry_cell = np.repeat(np.arange(len(state)), listed)
        mixed = np.zeros(len(state), dtype=bool)
        mixed[entry_cell[self.sigma[self.cell_tri] == 0]] = True
        listed = listed > 0
        fill = np.flatnonzero(listed & ~mixed)
        if len(fill):
            i, j = fill // self.n[1], fill % self.n[1]
            cx = self.lo[0] + (i + 0.5) * self.h[0]
            cy = self.lo[1] + (j + 0.5) * self.h[1]
            state[fill] = self._count(cx, cy, np.full(len(fill), 0.5 * (z0 + z1)), fill) > 0.5
        state[mixed] = -1
        self.levels, self.state = (z0, z1), state
        # the walls as segments of the x-y plane (a vertical triangle projects onto one)
        w = self.tri[self.sigma == 0][:, :, :2]  # (W, 3, 2)
        d = np.stack([np.sum((w[:, i] - w[:, j]) ** 2, axis=1) for i, j in ((0, 1), (1, 2), (2, 0))], axis=1)
        k = np.argmax(d, axis=1)
        a, b = w[np.arange(len(w)), k], w[np.arange(len(w)), (k + 1) % 3]
        seg = np.unique(np.sort(np.stack([a, b], axis=1).view(np.complex128)[..., 0], axis=1), axis=0)
        self.walls = np.stack([seg.real, seg.imag], axis=-1)  # (S, 2 ends, 2)

    # -- queries ------------------------------------------------------------------------------
    def _count(self, x, y, z, cell) -> np.ndarray:
        """Signed number of triangles crossed by the upward rays from the points (N,) -> float (N,)."""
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
        pid, t = pid[inside], t[inside]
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
        if self.levels is not None:
            z0, z1 = self.levels
            st = self.state[cell]
            out = box & (st == 1) & (z > z0) & (z < z1)
            rest = np.flatnonzero(box & (st < 0) & (z > z0) & (z < z1))
        if len(rest):
            out[rest] = self._count(x[rest], y[rest], z[rest], cell[rest]) > 0.5
        return out

    def boxes_apart(self, c, u, h, margin: float, max_walls: int = 4096) -> np.ndarray:
        """Oriented boxes certainly farther than ``margin`` (m) from a right prism -> bool (M,).

        The box's shadow on the x-y plane (the zonotope of its three half axes) is farther than
        ``margin`` from every wall segment (separating axes: the shadow's edge normals and the
        segment's), and its centre lies outside the part's shadow: then the box misses the part.
        Not a prism (or more than ``max_walls`` wall segments): none.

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
        if self.levels is None or len(self.walls) > max_walls or M == 0:
            return np.zeros(M, dtype=bool)
        g = u[:2, :, :] * h[None, :, :]  # (2, 3, M): g[j, i], component j of half axis i (the shadow's generators)
        ext = np.abs(g).sum(axis=1)  # (2, M): half extents of the shadow's box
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
        idx = np.flatnonzero(apart)
        if len(idx):
            z0, z1 = self.levels
            apart[idx] = ~self.contains(c[0, idx], c[1, idx], np.full(len(idx), 0.5 * (z0 + z1)))
        return apart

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
        if self.levels is not None:
            z0, z1 = self.levels
            deep = box & (z > z0 + margin) & (z < z1 - margin)
            st = self.state[cell]
            out = (st == 1) & deep
            rest = np.flatnonzero((st < 0) & deep)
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
