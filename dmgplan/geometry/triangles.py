"""Per-triangle quantities of a mesh in plain numpy: normals, areas, centres, corner angles, adjacency.

:class:`dmgplan.model.mesh.TrayMesh` serves these from its arrays so that the DMG build runs
without importing trimesh (over half a second of a command's time). They follow trimesh's own
formulas operation for operation (the cross product of the edges ``v1 - v0`` and ``v2 - v1``,
normalisation by multiplying with the reciprocal norm, the clipped arc-cosines of its corner
angles), so that a mesh gives the same numbers either way; the tests compare the two.
"""

from __future__ import annotations

import numpy as np

ZERO = 1e-13
"""Cross products (m^2) at or below this norm have no direction: the face's normal is zero."""

MERGE = 1e-8
"""A triangle with a corner angle (rad) below this is degenerate: all its angles are zero."""


def _row_dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products, (N, D), (N, D) -> (N,)."""
    return np.dot(a * b, [1.0] * a.shape[1])


def _unitize(v: np.ndarray, zero_invalid: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Unit rows of ``v`` (N, 3) -> (N, 3) and which rows had a direction (N,); rows without one
    are zeroed, or with ``zero_invalid=False`` left as they are."""
    norm = np.sqrt(_row_dot(v, v))
    valid = norm > ZERO
    norm[valid] **= -1
    unit = v * np.where(valid, norm, 1.0).reshape((-1, 1))
    if zero_invalid:
        unit[~valid] = 0.0
    return unit, valid


def crosses(tri) -> np.ndarray:
    """Cross products ``(v1 - v0) x (v2 - v1)`` of triangles (F, 3, 3) m -> (F, 3) m^2."""
    tri = np.asarray(tri, dtype=float)
    e = tri[:, 1:, :] - tri[:, :2, :]
    return np.cross(e[:, 0], e[:, 1])


def face_normals(tri) -> np.ndarray:
    """Unit normals (F, 3) of triangles (F, 3, 3), by the right-hand rule; zero for degenerate faces."""
    return _unitize(crosses(tri))[0]


def face_areas(tri) -> np.ndarray:
    """Areas (F,) m^2 of triangles (F, 3, 3) m."""
    c = crosses(tri)
    return np.sqrt((c**2).sum(axis=1)) / 2.0


def corner_angles(tri) -> np.ndarray:
    """Interior angles (F, 3) rad of triangles (F, 3, 3) at their three corners; all zero for a
    triangle with an angle under :data:`MERGE`."""
    tri = np.asarray(tri, dtype=float)
    u = _unitize(tri[:, 1] - tri[:, 0], False)[0]
    v = _unitize(tri[:, 2] - tri[:, 0], False)[0]
    w = _unitize(tri[:, 2] - tri[:, 1], False)[0]
    out = np.zeros((len(tri), 3))
    out[:, 0] = np.arccos(np.clip(_row_dot(u, v), -1, 1))
    out[:, 1] = np.arccos(np.clip(_row_dot(-u, w), -1, 1))
    out[:, 2] = np.pi - out[:, 0] - out[:, 1]
    out[(out < MERGE).any(axis=1), :] = 0.0
    return out


def edges_sorted(faces) -> np.ndarray:
    """The three edges of every face, ``(f0, f1), (f1, f2), (f2, f0)`` face by face, each with its
    smaller vertex first, shape (3 F, 2)."""
    f = np.asarray(faces, dtype=np.int64)
    return np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)


def face_adjacency(faces) -> np.ndarray:
    """Pairs of faces sharing an edge that exactly two faces use, shape (A, 2), smaller face first.

    An edge of three or more faces (non-manifold) joins none of them, as in trimesh.
    """
    e = edges_sorted(faces)
    if len(e) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    face_of = np.repeat(np.arange(len(e) // 3), 3)
    _, inv, cnt = np.unique(e, axis=0, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    twice = np.flatnonzero(cnt[inv] == 2)
    twice = twice[np.argsort(inv[twice], kind="stable")]
    pairs = face_of[twice].reshape(-1, 2)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.sort(pairs, axis=1)


def adjacency_angles(normals, adjacency) -> np.ndarray:
    """Unsigned angles (A,) rad between the unit normals (F, 3) of adjacent faces (A, 2)."""
    n = np.asarray(normals, dtype=float)
    adj = np.asarray(adjacency, dtype=np.int64).reshape(-1, 2)
    if len(adj) == 0:
        return np.zeros(0)
    return np.abs(np.arccos(np.clip(_row_dot(n[adj[:, 0]], n[adj[:, 1]]), -1.0, 1.0)))
