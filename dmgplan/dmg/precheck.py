"""Certain collision verdicts of gripper poses against a closed tray, vectorised, before FCL.

FCL decides whether the gripper's surface (its boxes, each grown by
:data:`dmgplan.dmg.collision.TOUCH_TOL`) meets the tray's surface, one pose at a time. Most poses
of a DMG build are far from that boundary, and :class:`PoseCheck` decides those for whole arrays
of poses at once, each verdict proved, with a margin (m) far above round-off:

*Certainly free*: every gripper box is separated from a convex outer bound of every tray part by
more than the margin along some axis (the part's distinct face normals and the coordinate axes,
along which the part lies between its vertices' extremes, or the box's axes: the separating-axis
test). The bound holds the part, so no triangle of the part can touch the box. A part whose triangles
are all horizontal or vertical (an extruded outline with holes, a plate with a rim and feet) also
proves a box free when the box's shadow stays farther than the margin from its walls and off its
outline, or the box's height range clears the material over every cell under it
(:meth:`dmgplan.geometry.crossings.CrossingIndex.boxes_apart`).

*Certainly colliding*: for some box B and part A, either B's surface has a point inside A by more
than the margin (a corner of B, or a point of an edge of B, inside one of A's convex pieces) and
another outside A's outer bound by more than the margin, or A's surface has a point inside B (a vertex,
or a point of an edge) and another outside B, both by more than the margin. A connected closed
surface with points on both sides of another closed surface crosses it, so the two surfaces meet
and FCL reports the collision.

Everything else is *unknown* and goes to FCL as before, so the verdicts are FCL's; see
:meth:`dmgplan.dmg.collision.GripperGeometry.poses_collide` (``known``).
"""

from __future__ import annotations

import numpy as np

from dmgplan.dmg.collision import TOUCH_TOL
from dmgplan.geometry.solids import SolidPart
from dmgplan.model.gripper import GripperModel

FREE, HIT, UNKNOWN = 0, 1, -1

MAX_VERTICES = 512
"""Parts with more vertices are not pre-checked (their poses go to FCL): the tests' temporaries
grow with the vertices, and FCL's BVH is the better tool for a large part."""

_CORNERS = np.array([[i, j, k] for i in (-1.0, 1.0) for j in (-1.0, 1.0) for k in (-1.0, 1.0)])
_BOX_EDGES = np.array([[a, b] for a in range(8) for b in range(a + 1, 8)
                       if np.sum(_CORNERS[a] != _CORNERS[b]) == 1])  # (12, 2)


class PoseCheck:
    """Certain verdicts (free, colliding, unknown) of gripper poses against closed tray parts.

    Parameters
    ----------
    gripper : GripperModel
    parts : list of SolidPart
        The tray's closed parts, on the surface FCL tests
        (:meth:`dmgplan.model.mesh.TrayMesh.solids`).
    margin : float, optional
        Distance (m) by which a witness must be inside or outside; default 1e-9 of the scene's
        size (tray and gripper), some 1e6 times the round-off of the coordinates.
    chunk : int
        Poses per vectorised batch (bounds the temporaries).
    """

    def __init__(self, gripper: GripperModel, parts: list[SolidPart], margin: float | None = None,
                 chunk: int = 8192):
        self.gripper = gripper
        self.parts = list(parts)
        coef = {"finger1": 0.0, "finger2": -1.0, "palm": -0.5}
        self._c0 = np.array([b.center for b in gripper.boxes], dtype=float)  # (B, 3)
        self._coef = np.array([coef[b.attach] for b in gripper.boxes])
        self._half = np.array([(b.size + 2 * TOUCH_TOL) / 2 for b in gripper.boxes], dtype=float)
        if margin is None:
            scene = max([p.size for p in self.parts] + [0.0]) + 2 * gripper.radius(gripper.max_opening)
            margin = 1e-9 * scene
        self.margin = float(margin)
        self.chunk = int(chunk)

    def box_centres(self, points, rotations, widths) -> np.ndarray:
        """Centres (N, B, 3) m of the gripper's boxes in the tray frame (as
        :meth:`GripperModel.boxes_at` places them, for widths rounded to 1 um like the FCL meshes)."""
        g = self.gripper
        opening = np.round(np.asarray(widths, float), 6) + 2 * g.clearance
        z = self._c0[None, :, 2] + self._coef[None, :] * opening[:, None] + g.clearance  # (N, B)
        R = rotations
        return (points[:, None, :] + self._c0[None, :, 0, None] * R[:, None, :, 0]
                + self._c0[None, :, 1, None] * R[:, None, :, 1] + z[:, :, None] * R[:, None, :, 2])

    def classify(self, points, rotations, widths) -> np.ndarray:
        """Verdicts of poses: :data:`FREE` (0), :data:`HIT` (1) or :data:`UNKNOWN` (-1).

        Parameters
        ----------
        points : array_like, shape (N, 3)
            Contacts (m): the gripper frame's origin.
        rotations : array_like, shape (N, 3, 3)
            Gripper frames (columns x, y, z in the tray frame).
        widths : array_like, shape (N,)
            Pinch widths (m).

        Returns
        -------
        ndarray of int8, shape (N,)
        """
        p = np.asarray(points, float).reshape(-1, 3)
        R = np.asarray(rotations, float).reshape(-1, 3, 3)
        w = np.asarray(widths, float).reshape(-1)
        out = np.empty(len(p), dtype=np.int8)
        for s in range(0, len(p), self.chunk):
            sl = slice(s, s + self.chunk)
            out[sl] = self._classify(p[sl], R[sl], w[sl])
        return out

    def _classify(self, p, R, w) -> np.ndarray:
        C = self.box_centres(p, R, w)  # (N, B, 3)
        aR = np.abs(R)
        ext = sum(aR[:, None, :, j] * self._half[None, :, None, j] for j in range(3))  # (N, B, 3) AABB half extents
        m = self.margin
        lo = np.array([q.hull_lo for q in self.parts]) - m  # (A, 3)
        hi = np.array([q.hull_hi for q in self.parts]) + m
        near = np.ones(C.shape[:2] + (len(self.parts),), dtype=bool)  # (N, B, A): boxes overlap
        own = np.ones((len(p), len(self.parts)), dtype=bool)  # (N, A): the contact is in the part's box
        for j in range(3):
            near &= (C[:, :, j, None] - ext[:, :, j, None] <= hi[:, j]) & (C[:, :, j, None] + ext[:, :, j, None] >= lo[:, j])
            own &= (p[:, j, None] >= lo[:, j]) & (p[:, j, None] <= hi[:, j])
        # first the part that holds the contact (most collisions are with it), then the others
        hit = np.zeros(len(p), dtype=bool)
        unknown = np.zeros(len(p), dtype=bool)
        for first in (True, False):
            for a, part in enumerate(self.parts):
                for b in range(len(self._half)):  # box by box: a pose found colliding is done
                    n = np.flatnonzero(near[:, b, a] & ~hit & (own[:, a] == first))
                    if len(n) == 0:
                        continue
                    if len(part.vertices) > MAX_VERTICES:  # a large part: left to FCL
                        unknown[n] = True
                        continue
                    v = pair_verdicts(part, _Boxes(C[n, b], R[n], np.broadcast_to(self._half[b], (len(n), 3))), m)
                    hit[n[v == HIT]] = True
                    unknown[n[v == UNKNOWN]] = True
        return np.where(hit, HIT, np.where(unknown, UNKNOWN, FREE)).astype(np.int8)


class _Boxes:
    """M oriented boxes, coordinates first (so that reductions over corners or planes run over
    the leading axis, elementwise on rows of M): centres ``c`` (3, M), axes ``u[j, i]`` = component
    j of axis i (3, 3, M), half extents ``h`` (3, M)."""

    def __init__(self, C, R, h):
        self.c = np.ascontiguousarray(C.T)
        self.u = np.ascontiguousarray(R.transpose(1, 2, 0))
        self.h = np.ascontiguousarray(h.T)
        self.cu = np.einsum("jm,jim->im", self.c, self.u)  # centre along each axis (3, M)

    def __len__(self) -> int:
        return self.c.shape[1]

    def take(self, idx) -> _Boxes:
        b = object.__new__(_Boxes)
        b.c, b.u, b.h, b.cu = self.c[:, idx], self.u[:, :, idx], self.h[:, idx], self.cu[:, idx]
        return b

    def local(self, V) -> np.ndarray:
        """Points V (K, 3) in each box's frame: (3, K, M)."""
        u = self.u
        return np.stack([V[:, 0, None] * u[0, i] + V[:, 1, None] * u[1, i] + V[:, 2, None] * u[2, i] - self.cu[i]
                         for i in range(3)])

    def along(self, n) -> tuple[np.ndarray, np.ndarray]:
        """Centres' projections (K, M) on unit vectors n (K, 3) and the boxes' half widths (K, M)."""
        c, u, h = self.c, self.u, self.h
        proj = n[:, 0, None] * c[0] + n[:, 1, None] * c[1] + n[:, 2, None] * c[2]
        r = sum(h[i] * np.abs(n[:, 0, None] * u[0, i] + n[:, 1, None] * u[1, i] + n[:, 2, None] * u[2, i])
                for i in range(3))
        return proj, r

    def corners(self) -> np.ndarray:
        """Corners (3, 8, M)."""
        s = _CORNERS
        return np.stack([self.c[j] + sum(s[:, i, None] * (self.h[i] * self.u[j, i]) for i in range(3)) for j in range(3)])


def pair_verdicts(part: SolidPart, boxes: _Boxes, margin: float) -> np.ndarray:
    """Verdicts of oriented boxes against one part -> int8 (M,): :data:`FREE`, :data:`HIT`, :data:`UNKNOWN`.

    A part that is a union of axis-aligned boxes decides most boxes by those
    (:meth:`dmgplan.geometry.cuboids.CuboidUnion.verdicts`); the rest, and every other part, by
    its surface's witnesses and outer bounds.
    """
    if part.cuboids is None:
        return _surface_verdicts(part, boxes, margin)
    apart, cross = part.cuboids.verdicts(boxes.c, boxes.u, boxes.h, margin)
    out = np.where(apart, FREE, np.where(cross, HIT, UNKNOWN)).astype(np.int8)
    rest = np.flatnonzero(out == UNKNOWN)
    if len(rest):
        out[rest] = _surface_verdicts(part, boxes.take(rest), margin)
    return out


def _surface_verdicts(part: SolidPart, boxes: _Boxes, margin: float) -> np.ndarray:
    """:func:`pair_verdicts` by the part's surface: witnesses, columns and walls, outer bound, crossings."""
    out = np.full(len(boxes), UNKNOWN, dtype=np.int8)
    todo = np.arange(len(boxes))
    if part.crossings is not None:  # a terraced part's witnesses, columns and walls first
        hit = _surface_witnesses(part.crossings, boxes, margin)
        out[hit] = HIT
        todo = np.flatnonzero(~hit)
        apart = part.crossings.boxes_apart(boxes.c[:, todo], boxes.u[:, :, todo], boxes.h[:, todo], margin)
        out[todo[apart]] = FREE
        todo = todo[~apart]
        if len(todo) == 0:
            return out
        boxes = boxes.take(todo)
    q = boxes.local(part.vertices)  # (3, V, M): the part's vertices in the boxes' frames
    free = separated_simple(part, boxes, q, margin)
    out[todo[free]] = FREE
    rest = np.flatnonzero(~free)
    if len(rest) == 0:
        return out
    out[todo[rest[crossing(part, boxes.take(rest), q[:, :, rest], margin)]]] = HIT
    return out


_SURFACE = np.array([[i, j, k] for i in (-1.0, 0.0, 1.0) for j in (-1.0, 0.0, 1.0) for k in (-1.0, 0.0, 1.0)
                     if (i, j, k) != (0.0, 0.0, 0.0)])  # (26, 3): corners, edge middles, face centres


def _surface_witnesses(index, boxes: _Boxes, margin: float) -> np.ndarray:
    """Boxes with one of 26 points of their surface (corners, edge middles, face centres) inside
    the part and another outside, both by more than ``margin`` (the part's crossing index decides
    them) -> bool (M,): the box's surface crosses the part's, so the two collide."""
    c, u, h = boxes.c, boxes.u, boxes.h
    pts = [c[j][None, :] + sum(_SURFACE[:, i, None] * (h[i] * u[j, i])[None, :] for i in range(3)) for j in range(3)]
    x, y, z = (p.ravel() for p in pts)  # (26 M,) each, point-major
    shape = (len(_SURFACE), len(boxes))
    inside = index.inside_by(x, y, z, margin).reshape(shape).any(axis=0)
    out = np.zeros(len(boxes), dtype=bool)
    sel = np.flatnonzero(inside)
    if len(sel):
        outside = index.outside_by(pts[0][:, sel].ravel(), pts[1][:, sel].ravel(), pts[2][:, sel].ravel(), margin)
        out[sel] = outside.reshape(len(_SURFACE), len(sel)).any(axis=0)
    return out


def separated_simple(part: SolidPart, boxes: _Boxes, q, margin: float) -> np.ndarray:
    """Boxes separated from the part's outer bound by more than ``margin`` along one of its slab
    directions or a box axis (separating axes) -> bool (M,).

    ``q`` (3, V, M): the part's vertices in the boxes' frames.
    """
    proj, r = boxes.along(part.hull_n)  # (G, M)
    gap = np.maximum(proj - r - part.hull_max[:, None], part.hull_min[:, None] - proj - r).max(axis=0)
    h = boxes.h
    gap = np.maximum(gap, np.maximum(q.min(axis=1) - h, -h - q.max(axis=1)).max(axis=0))
    return gap > margin


def crossing(part: SolidPart, boxes: _Boxes, q, margin: float) -> np.ndarray:
    """Boxes whose surface certainly crosses the part's surface -> bool (M,).

    Either the box's surface has a point inside the part and one outside, or the part's surface
    has a point inside the box and one outside, each by more than ``margin``. ``q`` (3, V, M): the
    part's vertices in the boxes' frames.
    """
    h = boxes.h[:, None, :]
    a = np.abs(q)
    tri_out = np.any((a[0] > h[0] + margin) | (a[1] > h[1] + margin) | (a[2] > h[2] + margin), axis=0)
    tri_in = np.any((a[0] < h[0] - margin) & (a[1] < h[1] - margin) & (a[2] < h[2] - margin), axis=0)
    hit = tri_out & tri_in
    rest = np.flatnonzero(~hit)
    if len(rest) == 0:
        return hit
    x = boxes.take(rest).corners()  # (3, 8, r)
    box_hit = np.any(part.outside_xyz(x[0], x[1], x[2], margin), axis=0)
    more = np.flatnonzero(box_hit)
    box_hit[more] = np.any(part.inside_xyz(x[0][:, more], x[1][:, more], x[2][:, more], margin), axis=0)
    hit[rest] = box_hit
    rest = np.flatnonzero(~hit & tri_out)
    if len(rest):
        hit[rest] = _edges_in_box(q[:, :, rest], part.edges, boxes.h[:, rest], margin)
    return hit


def _edges_in_box(q, edges, h, margin: float) -> np.ndarray:
    """Whether some edge (E, 2) of the vertices q (3, V, M) (box frames) passes through the box
    shrunk by ``margin`` (half extents h (3, M)) -> bool (M,).

    Only the (edge, box) pairs whose two ends are not both beyond one face of the shrunk box are
    clipped against it (the others cannot meet it: their clipped interval is empty).
    """
    lim = h[:, None, :] - margin  # (3, 1, M)
    code = np.zeros(q.shape[1:], dtype=np.uint8)  # (V, M): which faces' outer sides hold the vertex
    for i in range(3):
        code |= (q[i] > lim[i]).view(np.uint8) << np.uint8(2 * i)
        code |= (q[i] < -lim[i]).view(np.uint8) << np.uint8(2 * i + 1)
    e, m = np.nonzero((code[edges[:, 0]] & code[edges[:, 1]]) == 0)
    lo = np.zeros(len(e))
    hi = np.ones(len(e))
    for i in range(3):
        a, b = q[i, edges[e, 0], m], q[i, edges[e, 1], m]
        d = b - a
        li = lim[i, 0, m]
        inside = np.abs(a) < li
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-li - a) / d
            t2 = (li - a) / d
        flat = d == 0
        lo = np.maximum(lo, np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)))
        hi = np.minimum(hi, np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)))
    out = np.zeros(q.shape[2], dtype=bool)
    out[m[lo < hi]] = True
    return out
