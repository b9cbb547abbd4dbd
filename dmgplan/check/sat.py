"""The checker's own geometric kernel: exact separating-axis tests, inside tests and distances.

Written for :mod:`dmgplan.check` only, in numpy, sharing nothing with the planner's FCL path
(:mod:`dmgplan.dmg.collision`): a bug in one is not hidden by the other.

- :func:`boxes_overlap`: oriented box vs oriented box, the 15 axes of the separating-axis
  theorem (3 face normals of each box and the 9 cross products of their edges);
- :func:`box_triangle_overlap`: oriented box vs triangle, 13 axes (3 box normals, the
  triangle's normal, the 9 cross products of box edges with triangle edges);
- :func:`winding_number`: generalised winding number of a closed triangle mesh at points
  (1 inside, 0 outside), for boxes wholly inside a solid (which touch no triangle);
- :func:`point_triangle_distance`: distance from points to triangles (the contact on the surface).

Margin. Two shapes are *separated* only when some axis shows a gap wider than :data:`MARGIN`
(0.5 micrometre): shapes closer than that, touching or overlapping count as colliding, the safe
side for a robot. The planner grows its gripper boxes by 1 micrometre for FCL, so a pose the
planner found free is at least 1 micrometre clear and never flagged here because of the margin;
a pose that penetrates by more than the margin is flagged by both. The tests compare the two
kernels on random poses outside that band.
"""

from __future__ import annotations

import numpy as np

MARGIN = 5e-7
"""Gap (m) below which two shapes count as touching (a collision)."""


def _dot(a, b):
    return np.einsum("...k,...k->...", a, b)


def boxes_overlap(ca, Ua, ha, cb, Ub, hb, margin: float = MARGIN) -> np.ndarray:
    """Whether pairs of oriented boxes overlap or come within ``margin`` (15-axis SAT).

    Parameters
    ----------
    ca, cb : array_like, shape (P, 3)
        Box centres (m).
    Ua, Ub : array_like, shape (P, 3, 3)
        Box axes: column ``i`` is the unit direction of the box's ``i``-th extent.
    ha, hb : array_like, shape (P, 3)
        Half extents (m).
    margin : float
        Gap (m) that still counts as contact.

    Returns
    -------
    ndarray of bool, shape (P,)
    """
    ca, cb, ha, hb = (np.asarray(a, float).reshape(-1, 3) for a in (ca, cb, ha, hb))
    A = np.swapaxes(np.asarray(Ua, float).reshape(-1, 3, 3), 1, 2)  # rows = axes
    B = np.swapaxes(np.asarray(Ub, float).reshape(-1, 3, 3), 1, 2)
    cross = np.cross(A[:, :, None, :], B[:, None, :, :]).reshape(-1, 9, 3)
    L = np.concatenate([A, B, cross], axis=1)  # (P, 15, 3)
    d = cb - ca
    ra = np.sum(ha[:, None, :] * np.abs(np.einsum("pak,pik->pai", L, A)), axis=2)
    rb = np.sum(hb[:, None, :] * np.abs(np.einsum("pak,pik->pai", L, B)), axis=2)
    gap = np.abs(_dot(L, d[:, None, :])) - ra - rb
    separated = gap > margin * np.linalg.norm(L, axis=2) + 1e-15
    return ~separated.any(axis=1)


def box_triangle_overlap(c, U, h, tri, margin: float = MARGIN) -> np.ndarray:
    """Whether pairs (box, triangle) overlap or come within ``margin`` (13-axis SAT).

    Parameters
    ----------
    c : array_like, shape (P, 3)
        Box centres (m).
    U : array_like, shape (P, 3, 3)
        Box axes (columns).
    h : array_like, shape (P, 3)
        Half extents (m).
    tri : array_like, shape (P, 3, 3)
        Triangle vertices (m), ``tri[p, j]`` the j-th vertex.

    Returns
    -------
    ndarray of bool, shape (P,)
    """
    c, h = (np.asarray(a, float).reshape(-1, 3) for a in (c, h))
    A = np.swapaxes(np.asarray(U, float).reshape(-1, 3, 3), 1, 2)
    V = np.asarray(tri, float).reshape(-1, 3, 3) - c[:, None, :]  # vertices relative to the box centre
    E = V[:, [1, 2, 0]] - V  # the three edges
    n = np.cross(E[:, 0], E[:, 1])[:, None, :]
    cross = np.cross(A[:, :, None, :], E[:, None, :, :]).reshape(-1, 9, 3)
    L = np.concatenate([A, n, cross], axis=1)  # (P, 13, 3)
    proj = np.einsum("pak,pjk->paj", L, V)  # (P, 13, 3) vertex projections
    r = np.sum(h[:, None, :] * np.abs(np.einsum("pak,pik->pai", L, A)), axis=2)
    slack = margin * np.linalg.norm(L, axis=2) + 1e-15
    separated = (proj.min(axis=2) > r + slack) | (proj.max(axis=2) < -r - slack)
    return ~separated.any(axis=1)


def winding_number(points, triangles) -> np.ndarray:
    """Generalised winding number of a triangle mesh at points (solid angles / 4 pi).

    Parameters
    ----------
    points : array_like, shape (M, 3)
    triangles : array_like, shape (F, 3, 3)
        Outward-oriented faces of a closed surface.

    Returns
    -------
    ndarray, shape (M,)
        About 1 inside the solid, 0 outside.
    """
    q = np.asarray(points, float).reshape(-1, 3)
    T = np.asarray(triangles, float).reshape(-1, 3, 3)
    a, b, cc = (T[None, :, j, :] - q[:, None, :] for j in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, cc))
    num = _dot(a, np.cross(b, cc))
    den = la * lb * lc + _dot(a, b) * lc + _dot(a, cc) * lb + _dot(b, cc) * la
    return np.sum(2.0 * np.arctan2(num, den), axis=1) / (4.0 * np.pi)


def _segment_distance(q, a, b):
    ab = b - a
    t = np.clip(_dot(q - a, ab) / np.maximum(_dot(ab, ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(q - (a + t[..., None] * ab), axis=-1)


def point_triangle_distance(points, triangles, chunk: int = 256) -> np.ndarray:
    """Distance (m) from each point to the nearest of the triangles.

    Parameters
    ----------
    points : array_like, shape (M, 3)
    triangles : array_like, shape (F, 3, 3)

    Returns
    -------
    ndarray, shape (M,)
    """
    q_all = np.asarray(points, float).reshape(-1, 3)
    T = np.asarray(triangles, float).reshape(-1, 3, 3)
    v0, v1, v2 = T[:, 0], T[:, 1], T[:, 2]
    n = np.cross(v1 - v0, v2 - v0)
    nn = np.linalg.norm(n, axis=1)
    unit = n / np.where(nn > 0, nn, 1.0)[:, None]
    out = np.empty(len(q_all))
    for s in range(0, len(q_all), chunk):
        q = q_all[s:s + chunk, None, :]
        plane = _dot(q - v0, unit)
        foot = q - plane[..., None] * unit
        inside = nn > 0
        for a, b in ((v0, v1), (v1, v2), (v2, v0)):
            inside = inside & (_dot(np.cross(b - a, foot - a), n) >= 0)
        edge = np.minimum(np.minimum(_segment_distance(q, v0, v1), _segment_distance(q, v1, v2)),
                          _segment_distance(q, v2, v0))
        out[s:s + chunk] = np.where(inside, np.abs(plane), edge).min(axis=1)
    return out
