"""Mesh topology that does not depend on how a surface was triangulated: welding and defects.

A mesh from CAD, a scanner or Blender often splits its vertices along seams (an OBJ export keeps
one vertex per UV island) and writes coordinates rounded differently on each side of a seam.
:func:`weld_vertices` joins the vertices closer than a tolerance scaled to the mesh
(:data:`WELD_RELATIVE` of its bounding-box diagonal) before anything else, so that a seam does not
split a face. What is left open after welding is a real defect: :func:`boundary_loops` finds the
holes (closed chains of open edges) and :func:`self_intersections` the pairs of faces of one part
that cross each other. The builder works on what is there and reports them
(:func:`mesh_defects`).
"""

from __future__ import annotations

import numpy as np

from dmgplan.geometry.graphs import connected_components, radius_pairs

WELD_RELATIVE = 1e-6
"""Weld tolerance as a fraction of the mesh's bounding-box diagonal (0.36 um on a 300 x 200 mm plate)."""


def weld_tolerance(vertices) -> float:
    """Weld distance (same unit as the vertices) for a mesh: :data:`WELD_RELATIVE` x its diagonal."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    if len(v) == 0:
        return 0.0
    return WELD_RELATIVE * float(np.linalg.norm(np.ptp(v, axis=0)))


def weld_vertices(vertices, faces, tol: float | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """Join vertices closer than ``tol``; unreferenced vertices are dropped.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like of int, shape (F, 3)
    tol : float, optional
        Weld distance (same unit); default :func:`weld_tolerance`.

    Returns
    -------
    vertices : ndarray, shape (W, 3)
        One vertex per cluster (its lowest-index member).
    faces : ndarray of int, shape (F, 3)
        Faces renumbered (faces that became degenerate are kept: the caller removes them).
    merged : int
        Number of referenced vertices that were joined to another one.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    used = np.unique(f)
    vu = v[used]
    tol = weld_tolerance(vu) if tol is None else float(tol)
    pairs = radius_pairs(vu, tol) if tol > 0 else np.zeros((0, 2), int)
    n = len(vu)
    _, label = connected_components(n, pairs[:, 0], pairs[:, 1])
    # representative of each cluster: its first member; clusters numbered by first appearance
    first = np.full(label.max() + 1 if n else 0, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    order = np.argsort(first)
    new_id = np.empty_like(order)
    new_id[order] = np.arange(len(order))
    remap = np.full(len(v), -1, dtype=np.int64)
    remap[used] = new_id[label]
    return vu[first[order]], remap[f], int(n - len(first))


def open_edges(faces) -> np.ndarray:
    """Edges used by exactly one face (directed as in that face), shape (E, 2)."""
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    key = np.sort(e, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[cnt[inv.reshape(-1)] == 1]


def boundary_loops(faces) -> list[np.ndarray]:
    """Chains of open edges (holes and open rims), each an array of vertex indices.

    A closed chain is one hole; where open edges meet at a vertex of higher valence the chains
    are split there, so every open edge is in exactly one chain.
    """
    e = open_edges(faces)
    if len(e) == 0:
        return []
    nodes, inv = np.unique(e, return_inverse=True)
    inv = inv.reshape(-1, 2)
    k, lab = connected_components(len(nodes), inv[:, 0], inv[:, 1])
    return [nodes[lab == i] for i in range(k)]


def self_intersections(vertices, faces, max_pairs: int = 2_000_000) -> np.ndarray:
    """Pairs of faces of one connected part that cross each other, shape (S, 2).

    Faces sharing a vertex are not tested (a fold there is not reported). A pair crosses when an
    edge of one face passes through the other's interior (coplanar overlaps are not reported).
    Candidate pairs come from overlapping bounding boxes (a sort along x then a box test), so only
    nearby faces are tested; at most ``max_pairs`` candidates are tested.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like of int, shape (F, 3)
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) < 2:
        return np.zeros((0, 2), int)
    tri = v[f]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    a, b = _box_pairs(lo, hi, max_pairs)
    share = (f[a][:, :, None] == f[b][:, None, :]).any(axis=(1, 2))
    a, b = a[~share], b[~share]
    hit = _edges_cross(tri[a], tri[b]) | _edges_cross(tri[b], tri[a])
    return np.stack([a[hit], b[hit]], axis=1)


def _box_pairs(lo: np.ndarray, hi: np.ndarray, max_pairs: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i < j) of overlapping axis-aligned boxes (F, 3): sweep along x, then test y, z."""
    order = np.argsort(lo[:, 0])
    slo, shi = lo[order], hi[order]
    # boxes j > i in sweep order whose x start is before box i's x end
    reach = np.searchsorted(slo[:, 0], shi[:, 0], side="right")
    cnt = np.maximum(reach - np.arange(len(order)) - 1, 0)
    cnt = np.minimum(cnt, max(max_pairs // max(len(order), 1), 1))
    i = np.repeat(np.arange(len(order)), cnt)
    j = i + 1 + (np.arange(len(i)) - np.repeat(np.cumsum(cnt) - cnt, cnt))
    ok = np.all((slo[j, 1:] <= shi[i, 1:]) & (slo[i, 1:] <= shi[j, 1:]), axis=1)
    return order[i[ok]], order[j[ok]]


def _edges_cross(t1: np.ndarray, t2: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """Whether an edge of triangle t1 passes through the interior of triangle t2; (N, 3, 3) each."""
    out = np.zeros(len(t1), dtype=bool)
    v0 = t2[:, 0]
    e1, e2 = t2[:, 1] - v0, t2[:, 2] - v0
    for p, q in ((0, 1), (1, 2), (2, 0)):
        o, d = t1[:, p], t1[:, q] - t1[:, p]
        pv = np.cross(d, e2)
        det = np.einsum("ij,ij->i", pv, e1)
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - v0
        u = np.einsum("ij,ij->i", tv, pv) * inv
        qv = np.cross(tv, e1)
        w = np.einsum("ij,ij->i", d, qv) * inv
        t = np.einsum("ij,ij->i", qv, e2) * inv
        out |= ok & (u > eps) & (w > eps) & (u + w < 1 - eps) & (t > eps) & (t < 1 - eps)
    return out


def mesh_defects(vertices, faces) -> dict:
    """What is wrong with a mesh after welding and repair (for ``info``, not a refusal).

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        m.
    faces : array_like of int, shape (F, 3)

    Returns
    -------
    dict
        ``open_edges`` (edges with one face), ``holes`` (chains of open edges), ``hole_points_m``
        (the vertices of each hole, lists of [x, y, z]), ``self_intersections`` (crossing face pairs
        within one connected part; interpenetrating separate parts are not counted) and
        ``self_intersection_points_m`` (a point of each: the centre of the first face).
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    loops = boundary_loops(f)
    pairs = self_intersections(v, f)
    if len(pairs):
        # faces of one part: connected through shared vertices (faces and vertices as the nodes of
        # one graph, each face joined to its three vertices)
        rows = np.repeat(np.arange(len(f)), 3)
        _, lab = connected_components(len(f) + len(v), rows, len(f) + f.ravel())
        part = lab[: len(f)]
        pairs = pairs[part[pairs[:, 0]] == part[pairs[:, 1]]]
    return {
        "open_edges": int(len(open_edges(f))),
        "holes": len(loops),
        "hole_points_m": [v[lp].tolist() for lp in loops],
        "self_intersections": int(len(pairs)),
        "self_intersection_points_m": v[f[pairs[:, 0]]].mean(axis=1).tolist(),
    }
