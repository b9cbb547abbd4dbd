"""Closed polyhedral parts as unions of convex pieces: exact inside tests and margin tests.

A tray part is a closed, outward-oriented triangle surface. Its inside test is the generalised
winding number (> 0.5), decided without summing solid angles. A part that is *star-shaped* about a
centre ``o`` (every face plane has ``o`` strictly on its inner side) is instead the union of the
tetrahedra ``conv(o, triangle)``, one per triangle: the cones from ``o`` through the triangles
tile space, and a point lies inside the part exactly when it lies on the inner side of the face
of the cone that contains it. This is exact (not a tolerance): a box whose quads were split into
two slightly non-coplanar triangles -- the walls of PyBullet's tray -- is star-shaped about its
centroid, though not convex. Each cone side (the plane through ``o`` and a mesh edge) is computed
once per edge and shared, with opposite signs, by the two tetrahedra of that edge, so every point
falls in at least one cone whatever the round-off.

:class:`SolidPart` holds, for one part, on plain numpy arrays:

- the surface the collision checks see (triangles, vertices, edges);
- its exact pieces: the part's own face planes when it is convex, the tetrahedra when it is
  star-shaped (else none: the inside test counts the triangles a vertical ray crosses, exactly and
  over a grid, :mod:`dmgplan.geometry.crossings`, which also decides the margin tests);
- a convex outer bound ("hull"): the slabs between the part's extremes along each distinct face
  normal and the axes (the part's own polytope when it is convex), for separation tests.

Besides the inside test, :meth:`SolidPart.inside_by` and :meth:`SolidPart.outside_by` decide
points that are inside or outside by at least a margin (a distance, m), which the collision
pre-check (:mod:`dmgplan.dmg.precheck`) uses as witnesses.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from dmgplan.geometry.crossings import CrossingIndex
from dmgplan.geometry.cuboids import CuboidUnion
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.geometry.vectors import sorted_unique

MAX_HULL_DIRECTIONS = 4096
"""Parts with more distinct face normals bound themselves by slabs along 13 fixed directions
instead (the projections would be vertices x normals)."""

_CUBE = np.array([[i, j, k] for i in (0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], float)
_CUBE_DIRECTIONS = _CUBE[[tuple(r) > (0, 0, 0) for r in _CUBE.tolist()]]
_CUBE_DIRECTIONS = _CUBE_DIRECTIONS / np.linalg.norm(_CUBE_DIRECTIONS, axis=1, keepdims=True)  # (13, 3): axes, face and body diagonals

STAR_MAX_TRIANGLES = 4096
"""Parts with more triangles are not split into tetrahedra (each test would evaluate every face
plane): their inside test is the vertical-ray count (:mod:`dmgplan.geometry.crossings`)."""


@dataclass(frozen=True)
class SolidPart:
    """One closed part of a tray: its surface, exact convex pieces and a convex outer bound.

    Attributes
    ----------
    lo, hi : ndarray, shape (3,)
        Box (m) outside which :meth:`contains` says "outside" at once (the part's bounds).
    triangles : ndarray, shape (T, 3, 3)
        The surface (outward triangles, m).
    vertices : ndarray, shape (V, 3)
        Distinct vertices of the surface.
    edges : ndarray of int, shape (E, 2)
        Distinct undirected edges (indices into ``vertices``).
    kind : {"convex", "star", "crossing"}
        How the inside test works: one convex piece, tetrahedra about a centre, or else the
        signed count of triangles crossed by a vertical ray (:class:`CrossingIndex`).
    plane_n, plane_d : ndarray, shapes (L, 3), (L,)
        Unit normals and offsets of the pieces' planes (``n . x - d`` is the signed distance).
    piece_idx, piece_sgn : ndarray, shapes (Q, S)
        Plane ``piece_idx[q, s]`` bounds piece ``q`` with sign ``piece_sgn[q, s]`` (+-1): the piece
        is ``{x : sgn * (n . x - d) <= 0}``. For a star part column 0 is the face plane (strict in
        the inside test) and columns 1-3 the cone sides; a convex part is one piece of all planes.
    hull_n : ndarray, shape (G, 3)
        Unit directions of the outer bound's slabs (distinct face normals and the axes).
    hull_max, hull_min : ndarray, shape (G,)
        Largest and smallest ``n . v`` over the surface's vertices (the part lies between).
    hull_vertices : ndarray, shape (M, 3)
        The vertices whose extremes bound the part (its own).
    crossings : CrossingIndex or None
        The vertical-ray inside test of a part that is neither convex nor star-shaped.
    cuboids : CuboidUnion or None
        Such a part as an exact union of axis-aligned boxes, when it is terraced with axis-aligned
        walls (:mod:`dmgplan.geometry.cuboids`).
    """

    lo: np.ndarray
    hi: np.ndarray
    triangles: np.ndarray
    vertices: np.ndarray
    edges: np.ndarray
    kind: str
    plane_n: np.ndarray
    plane_d: np.ndarray
    piece_idx: np.ndarray
    piece_sgn: np.ndarray
    hull_n: np.ndarray
    hull_max: np.ndarray
    hull_min: np.ndarray
    hull_vertices: np.ndarray
    crossings: CrossingIndex | None = None
    cuboids: CuboidUnion | None = None

    @cached_property
    def hull_lo(self) -> np.ndarray:
        """Lower corner (3,) of the surface's bounding box (m)."""
        return self.vertices.min(axis=0)

    @cached_property
    def hull_hi(self) -> np.ndarray:
        """Upper corner (3,) of the surface's bounding box (m)."""
        return self.vertices.max(axis=0)

    @property
    def size(self) -> float:
        """Largest extent of the surface (m)."""
        return float(np.max(self.hull_max - self.hull_min))

    @classmethod
    def build(cls, triangles, planes=None, bounds=None) -> SolidPart:
        """A part from its closed outward surface.

        Parameters
        ----------
        triangles : array_like, shape (T, 3, 3)
            Closed, outward-oriented surface (m); shared corners must be equal floats.
        planes : (ndarray (H, 3), ndarray (H,)), optional
            Unit normals and offsets when the part is known to be convex (its inside test then
            is exactly "strictly inside every plane"); the triangles are then its polytope.
        bounds : array_like, shape (2, 3), optional
            Box for :meth:`contains`'s first cut (default: the triangles' bounds).
        """
        tri = np.ascontiguousarray(triangles, dtype=float).reshape(-1, 3, 3)
        verts, faces = _index_vertices(tri)
        edges = sorted_unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
        hull = _hull(verts, tri)
        if planes is not None:
            n, d = (np.asarray(a, dtype=float) for a in planes)
            kind, pieces = "convex", (n, d, np.arange(len(n))[None, :], np.ones((1, len(n))))
        else:
            pieces = _star_pieces(tri, verts, faces, edges) if len(tri) <= STAR_MAX_TRIANGLES else None
            kind = "star" if pieces is not None else "crossing"
            if pieces is None:
                pieces = (np.zeros((0, 3)), np.zeros(0), np.zeros((0, 4), int), np.zeros((0, 4)))
        lo, hi = (tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)) if bounds is None else \
            (np.asarray(bounds[0], dtype=float), np.asarray(bounds[1], dtype=float))
        crossings = CrossingIndex(tri) if kind == "crossing" else None
        cuboids = None if crossings is None else CuboidUnion.of(crossings, _volume(tri))
        return cls(lo, hi, tri, verts, edges, kind, *pieces, *hull, crossings, cuboids)

    def _in_box(self, pts: np.ndarray) -> np.ndarray:
        """Indices of the points (N, 3) in the box ``lo..hi``."""
        lo, hi = self.lo, self.hi
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
        return np.flatnonzero((x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (z >= lo[2]) & (z <= hi[2]))

    def contains(self, points) -> np.ndarray:
        """Exact inside test of points (N, 3) m -> (N,) bool.

        Convex: strictly inside every plane. Star: strictly inside the face of a tetrahedron whose
        cone holds the point (cone sides inclusive). Otherwise: the winding number (> 0.5), as
        the signed count of triangles a vertical ray crosses.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.zeros(len(pts), dtype=bool)
        sel = self._in_box(pts)
        if len(sel) == 0:
            return out
        q = pts[sel]
        if self.kind == "convex":
            out[sel] = np.all(q @ self.plane_n.T - self.plane_d < 0.0, axis=1)
        elif self.kind == "star":
            out[sel] = self._star_contains(q[:, 0], q[:, 1], q[:, 2])
        else:
            out[sel] = self.crossings.contains(q[:, 0], q[:, 1], q[:, 2])
        return out

    def _star_contains(self, x, y, z) -> np.ndarray:
        """:meth:`contains` of a star part for points by coordinates (S,) -> bool (S,)."""
        return _chunked(self._star_block, len(self.plane_n) + len(self.hull_n), x, y, z)

    def _star_block(self, x, y, z) -> np.ndarray:
        out = np.zeros(len(x), dtype=bool)
        # clearly outside the outer bound: outside (it holds the part)
        near = np.flatnonzero(~self.outside_xyz(x, y, z, 1e-9 * self.size))
        if len(near) == 0:
            return out
        x, y, z = x[near], y[near], z[near]
        nf = len(self.piece_idx)
        face = _offsets(self.plane_n[:nf], self.plane_d[:nf], x, y, z)  # (T, S)
        # strictly inside every face plane: inside whichever cone holds the point
        inside = np.all(face < 0.0, axis=0)
        rest = np.flatnonzero(~inside)
        if len(rest):
            side = _offsets(self.plane_n[nf:], self.plane_d[nf:], x[rest], y[rest], z[rest])  # (E, r)
            cone = np.all(side[self.piece_idx[:, 1:] - nf] * self.piece_sgn[:, 1:, None] <= 0.0, axis=1)  # (T, r)
            inside[rest] = np.any(cone & (face[:, rest] < 0.0), axis=0)
        out[near] = inside
        return out

    def inside_by(self, points, margin: float) -> np.ndarray:
        """Points (..., 3) at least ``margin`` (m) inside the part: inside one piece by that much.

        A part without pieces decides by its crossing index (:meth:`CrossingIndex.inside_by`).
        Returns bool, shape (...).
        """
        pts = np.asarray(points, dtype=float)
        return self.inside_xyz(pts[..., 0], pts[..., 1], pts[..., 2], margin)

    def outside_by(self, points, margin: float) -> np.ndarray:
        """Points (..., 3) at least ``margin`` (m) outside the part's outer bound -> bool (...)."""
        pts = np.asarray(points, dtype=float)
        return self.outside_xyz(pts[..., 0], pts[..., 1], pts[..., 2], margin)

    def inside_xyz(self, x, y, z, margin: float) -> np.ndarray:
        """:meth:`inside_by` for coordinates given apart, each of shape (...) -> bool (...)."""
        shape = np.shape(x)
        out = np.zeros(int(np.prod(shape)), dtype=bool)
        x, y, z = (np.ravel(a) for a in (x, y, z))
        lo, hi = self.hull_lo + margin, self.hull_hi - margin
        sel = np.flatnonzero((x > lo[0]) & (x < hi[0]) & (y > lo[1]) & (y < hi[1]) & (z > lo[2]) & (z < hi[2]))
        if len(sel) and self.kind == "crossing":
            out[sel] = self.crossings.inside_by(x[sel], y[sel], z[sel], margin)
        elif len(sel):
            out[sel] = self._inside_pieces(x[sel], y[sel], z[sel], margin)
        return out.reshape(shape)

    def _inside_pieces(self, x, y, z, margin: float) -> np.ndarray:
        """Points (S,) by coordinates inside one piece by ``margin`` -> bool (S,)."""
        return _chunked(lambda a, b, c: self._inside_block(a, b, c, margin), len(self.plane_n), x, y, z)

    def _inside_block(self, x, y, z, margin: float) -> np.ndarray:
        n, d = self.plane_n, self.plane_d
        if self.kind == "convex":
            return _max_offset(n, d, x, y, z) < -margin
        nf = len(self.piece_idx)
        deep = _offsets(n[:nf], d[:nf], x, y, z) < -margin  # (T, S)
        out = np.all(deep, axis=0)  # inside every face plane: inside the kernel, which the part holds
        rest = np.flatnonzero(~out & np.any(deep, axis=0))
        if len(rest):
            side = _offsets(n[nf:], d[nf:], x[rest], y[rest], z[rest])  # (E, r)
            cone = np.all(side[self.piece_idx[:, 1:] - nf] * self.piece_sgn[:, 1:, None] < -margin, axis=1)  # (T, r)
            out[rest] = np.any(cone & deep[:, rest], axis=0)
        return out

    def outside_xyz(self, x, y, z, margin: float) -> np.ndarray:
        """:meth:`outside_by` for coordinates given apart, each of shape (...) -> bool (...)."""
        shape = np.shape(x)

        def block(x, y, z):
            proj = _offsets(self.hull_n, 0.0, x, y, z)
            out = np.any(proj > self.hull_max[:, None] + margin, axis=0)
            return out | np.any(proj < self.hull_min[:, None] - margin, axis=0)

        return _chunked(block, len(self.hull_n), *(np.ravel(a) for a in (x, y, z))).reshape(shape)


def _chunked(fn, planes: int, x, y, z, budget: int = 4_000_000) -> np.ndarray:
    """``fn(x, y, z) -> bool (S,)`` over slices of the points, so that (planes x slice) temporaries
    stay under ``budget`` elements (a finely tessellated part has thousands of planes)."""
    step = max(1024, budget // max(planes, 1))
    if len(x) <= step:
        return fn(x, y, z)
    return np.concatenate([fn(x[s : s + step], y[s : s + step], z[s : s + step]) for s in range(0, len(x), step)])


def _volume(tri: np.ndarray) -> float:
    """Volume (m^3) enclosed by a closed outward surface (T, 3, 3) (divergence theorem)."""
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)


def _offsets(n, d, x, y, z) -> np.ndarray:
    """Plane offsets ``n_k . p - d_k`` of points given by coordinates (S,) -> (K, S)."""
    d = np.broadcast_to(np.asarray(d, dtype=float), (len(n),))
    return n[:, 0, None] * x + n[:, 1, None] * y + n[:, 2, None] * z - d[:, None]


def _max_offset(n, d, x, y, z) -> np.ndarray:
    """Largest plane offset over the planes, (S,)."""
    return np.max(_offsets(n, d, x, y, z), axis=0)


def dot3(x, y) -> np.ndarray:
    """``x . y_k`` for points x (..., 3) and vectors y (K, 3) -> (..., K), written out.

    The same numbers as ``x @ y.T`` up to round-off, without a BLAS call: for an inner dimension of
    3 a threaded matrix product only adds overhead, and on a loaded machine its threads wait.
    """
    x = np.asarray(x, dtype=float)
    return x[..., 0, None] * y[:, 0] + x[..., 1, None] * y[:, 1] + x[..., 2, None] * y[:, 2]


def _index_vertices(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct vertices (V, 3) and faces (T, 3) of a triangle soup whose shared corners are equal."""
    verts, inv = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    return verts, inv.reshape(-1, 3)


def _hull(verts: np.ndarray, tri: np.ndarray):
    """A convex outer bound of the part: the slabs between its vertices' extremes along each
    distinct face normal and the three axes (the hull when the part is convex; without qhull).

    Returns unit directions (G, 3), the vertices' largest and smallest projections on them (G,),
    (G,), and the vertices (V, 3).
    """
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.concatenate([np.eye(3), n[ln[:, 0] > 0] / ln[ln[:, 0] > 0]])
    # a slab bounds both sides: one sign per direction, then one of each direction
    first = np.argmax(np.abs(n) > 1e-12, axis=1)
    n = n * np.where(n[np.arange(len(n)), first] < 0, -1.0, 1.0)[:, None]
    _, keep = np.unique(np.round(n, 12), axis=0, return_index=True)
    n = n[np.sort(keep)]
    if len(n) > MAX_HULL_DIRECTIONS:  # a finely curved or noisy part: the 13 directions of a cube
        n = _CUBE_DIRECTIONS
    proj = verts @ n.T
    return n, proj.max(axis=0), proj.min(axis=0), verts


def _star_pieces(tri: np.ndarray, verts: np.ndarray, faces: np.ndarray, edges: np.ndarray):
    """Tetrahedra about the vertices' centroid, or None when the part is not star-shaped about it.

    Returns the plane table (normals (L, 3), offsets (L,)), with the T face planes first and then
    one plane per edge through the centre, and per tetrahedron the plane indices (T, 4) and signs
    (T, 4) (face, then the sides of its three edges).
    """
    size = float(np.max(np.ptp(verts, axis=0)))
    o = verts.mean(axis=0)
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fl = np.linalg.norm(fn, axis=1, keepdims=True)
    if np.any(fl[:, 0] <= 1e-24 * size * size):
        return None
    fn = fn / fl
    fd = np.einsum("ij,ij->i", fn, tri[:, 0])
    # strictly inside every face plane (with a clear margin): star-shaped about o
    if np.any(fn @ o - fd > -1e-6 * size):
        return None
    # ... and the surface winds once about o (a closed surface, not a doubly wound one)
    if abs(float(winding_numbers(o[None, :], tri)[0]) - 1.0) > 1e-6:
        return None
    a, b = verts[edges[:, 0]], verts[edges[:, 1]]
    en = np.cross(a - o, b - o)
    el = np.linalg.norm(en, axis=1, keepdims=True)
    if np.any(el[:, 0] <= 1e-12 * size * size):
        return None
    en = en / el
    ed = en @ o
    # each face's three edges: index of the undirected edge and the side of its third vertex
    key = edges[:, 0] * len(verts) + edges[:, 1]
    order = np.argsort(key)
    idx = np.zeros((len(faces), 4), dtype=int)
    sgn = np.ones((len(faces), 4))
    idx[:, 0] = np.arange(len(faces))
    for s in range(3):
        i, j, k = faces[:, s], faces[:, (s + 1) % 3], faces[:, (s + 2) % 3]
        e = order[np.searchsorted(key[order], np.minimum(i, j) * len(verts) + np.maximum(i, j))]
        side = np.einsum("ij,ij->i", en[e], verts[k]) - ed[e]
        if np.any(np.abs(side) <= 1e-9 * size):
            return None
        idx[:, s + 1] = len(faces) + e
        sgn[:, s + 1] = -np.sign(side)
    return np.concatenate([fn, en]), np.concatenate([fd, ed]), idx, sgn
