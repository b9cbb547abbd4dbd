"""Smooth surface regions of a mesh and contact-point sampling on them.

A smooth region is a connected set of faces whose adjacent normals differ by less than
``smooth_angle``; a finger cannot slide across a sharper edge. Planar regions are sampled on a
square lattice of spacing ``step`` in the region's tangent basis (aligned with the tray's x axis,
see :mod:`dmgplan.geometry.frames`), laid on the region and not on its triangles; curved regions on a
lattice along their curvature (cylinder and sphere pieces, :mod:`dmgplan.dmg.curved`) or else by an
even surface sampling of about that spacing, with the surface's own normals.
Only points that the gripper can reach are kept: a pinch whose opposite face lies within the
gripper's opening, and whose distance to the region's rim is at most the reach of the fingers.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dmgplan.core.imports import import_whole
from dmgplan.dmg.curved import SmoothSurface, revolution_lattice
from dmgplan.geometry.frames import tangent_basis
from dmgplan.geometry.graphs import connected_components
from dmgplan.geometry.kernels import point_segment_distance, ray_first_hit

if TYPE_CHECKING:
    from dmgplan.model.mesh import TrayMesh

PLANAR_TOL = np.radians(0.5)
"""Largest angle (rad) between a face normal and its region's mean normal for a planar region."""


@dataclass
class Region:
    """A smooth region of the mesh.

    Attributes
    ----------
    index : int
    faces : ndarray of int, shape (F,)
        Face indices of the mesh.
    normal : ndarray, shape (3,)
        Area-weighted mean normal.
    planar : bool
        All face normals within :data:`PLANAR_TOL` of the mean (a quad split into two slightly
        non-coplanar triangles, as exported by modelling tools, still counts as planar).
    rim_a, rim_b : ndarray, shape (B, 3)
        End points of the region's boundary edges (its rim), m.
    """

    index: int
    faces: np.ndarray
    normal: np.ndarray
    planar: bool
    rim_a: np.ndarray
    rim_b: np.ndarray


def smooth_regions(mesh: TrayMesh, smooth_angle: float = np.radians(10.0)) -> list[Region]:
    """Split a mesh's faces into smooth regions.

    Parameters
    ----------
    mesh : TrayMesh
    smooth_angle : float
        Largest angle (rad) between adjacent face normals inside one region.
    """
    nf = len(mesh.faces)
    adj = mesh.face_adjacency
    ang = mesh.face_adjacency_angles
    keep = ang < smooth_angle
    a, b = adj[keep, 0], adj[keep, 1]
    _, labels = connected_components(nf, a, b)
    # rim of each region: edges with only one of their faces in the region (shared with another
    # region, or open)
    face_of_edge = np.repeat(np.arange(nf), 3)
    flat = mesh.edges_sorted
    key = flat[:, 0].astype(np.int64) * (len(mesh.vertices) + 1) + flat[:, 1]
    regions = []
    areas = mesh.area_faces
    normals = mesh.face_normals
    # count, per edge and region, how many of its faces are in that region
    lab_e = labels[face_of_edge]
    pair_key = key * (labels.max() + 1) + lab_e
    _, inv, counts = np.unique(pair_key, return_inverse=True, return_counts=True)
    is_rim = counts[inv.reshape(-1)] == 1
    for r in range(labels.max() + 1):
        fr = np.flatnonzero(labels == r)
        w = areas[fr]
        n = (normals[fr] * w[:, None]).sum(axis=0)
        n = n / max(np.linalg.norm(n), 1e-300)
        planar = bool(np.all(normals[fr] @ n > np.cos(PLANAR_TOL)))
        sel = is_rim & (lab_e == r)
        rim = flat[sel]
        regions.append(Region(r, fr, n, planar, mesh.vertices[rim[:, 0]], mesh.vertices[rim[:, 1]]))
    return regions


def lattice_points(mesh: TrayMesh, region: Region, step: float) -> np.ndarray:
    """Lattice of spacing ``step`` (m) over a planar region: the lattice nodes on its faces.

    The lattice is aligned with the region's tangent basis (t1, t2) and centred in the region's
    bounding box, so that for a rectangle it is symmetric and keeps off the rim. It is laid on the
    region, not on its triangles: each node is kept once when it lies on any face of the region,
    edges and vertices included, so the points depend on the region's shape only, not on how it is
    triangulated. Each triangle is rasterised over the nodes of its own bounding box, so the cost
    grows with the region's area, not with the product of nodes and triangles.

    Returns
    -------
    ndarray, shape (P, 3)
    """
    t1, t2 = tangent_basis(region.normal)
    tri = mesh.triangles[region.faces]
    origin = tri[0, 0]
    uv = np.stack([(tri - origin) @ t1, (tri - origin) @ t2], axis=-1)  # (F, 3, 2)
    lo = uv.reshape(-1, 2).min(axis=0)
    hi = uv.reshape(-1, 2).max(axis=0)
    n = np.maximum(np.floor((hi - lo) / step + 1e-9).astype(int), 1)
    # centre the lattice in the bounding box
    span = (n - 1) * step
    start = lo + (hi - lo - span) / 2
    node, f = _raster(uv, start, step, n)
    q = start + step * np.stack([node // n[1], node % n[1]], axis=1)
    plane_off = float(origin @ region.normal)
    pts = origin + q[:, :1] * t1 + q[:, 1:] * t2
    # project exactly on the plane
    pts = pts - ((pts @ region.normal) - plane_off)[:, None] * region.normal
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    if len(pts) and not np.all(fn @ region.normal > np.cos(1e-6)):
        # nearly coplanar faces: lift each point along the normal onto the face it lies in
        t = np.einsum("ij,ij->i", tri[f, 0] - pts, fn[f]) / (fn[f] @ region.normal)
        pts = pts + t[:, None] * region.normal
    return pts


def _raster(uv: np.ndarray, start: np.ndarray, step: float, n: np.ndarray, tol: float = 1e-9):
    """Lattice nodes covered by 2-D triangles, each once, with a triangle that covers it.

    Parameters
    ----------
    uv : ndarray, shape (F, 3, 2)
        Triangles in the lattice's plane coordinates (m).
    start : ndarray, shape (2,)
        Coordinates of node (0, 0); node (i, j) is at ``start + step * (i, j)``.
    step : float
    n : ndarray of int, shape (2,)
        Nodes per axis.
    tol : float
        Barycentric tolerance: nodes on an edge or a vertex are covered.

    Returns
    -------
    node : ndarray of int, shape (P,)
        Sorted node numbers ``i * n[1] + j``.
    face : ndarray of int, shape (P,)
        Index (into ``uv``) of a triangle covering each node.
    """
    lo = np.ceil((uv.min(axis=1) - start) / step - 1e-9).astype(int)
    hi = np.floor((uv.max(axis=1) - start) / step + 1e-9).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, n - 1)
    cnt = np.maximum(hi - lo + 1, 0)
    per = cnt[:, 0] * cnt[:, 1]
    f = np.repeat(np.arange(len(uv)), per)
    if len(f) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    k = np.arange(len(f)) - np.repeat(np.cumsum(per) - per, per)  # rank inside the triangle's box
    i = lo[f, 0] + k // np.maximum(cnt[f, 1], 1)
    j = lo[f, 1] + k % np.maximum(cnt[f, 1], 1)
    q = start + step * np.stack([i, j], axis=1)
    a = uv[f, 0]
    e0, e1 = uv[f, 1] - a, uv[f, 2] - a
    den = e0[:, 0] * e1[:, 1] - e1[:, 0] * e0[:, 1]
    good = np.abs(den) > 1e-30
    den = np.where(good, den, 1.0)
    d = q - a
    bu = (d[:, 0] * e1[:, 1] - e1[:, 0] * d[:, 1]) / den
    bv = (e0[:, 0] * d[:, 1] - d[:, 0] * e0[:, 1]) / den
    ins = good & (bu >= -tol) & (bv >= -tol) & (bu + bv <= 1 + tol)
    node = i[ins] * n[1] + j[ins]
    node, first = np.unique(node, return_index=True)
    return node, f[ins][first]


def even_points(mesh: TrayMesh, region: Region, step: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Evenly spread points (about ``step`` apart) on a curved region, with the faces they are on.

    Returns
    -------
    points : ndarray, shape (P, 3)
    faces : ndarray of int, shape (P,)
        Mesh face of each point.
    """
    trimesh = import_whole("trimesh")

    sub = mesh.mesh.submesh([region.faces], append=True, repair=False)
    count = max(int(np.ceil(sub.area / (step * step) * 1.5)), 1)
    # trimesh warns "only got N/M samples!" whenever the rejection sampling keeps fewer points than
    # asked for, which is the normal case here (count is an over-estimate): keep it off stderr
    tlog = logging.getLogger("trimesh")
    level = tlog.level
    tlog.setLevel(logging.ERROR)
    try:
        pts, fidx = trimesh.sample.sample_surface_even(sub, count, radius=step * 0.9, seed=seed)
    finally:
        tlog.setLevel(level)
    return np.asarray(pts), region.faces[np.asarray(fidx, dtype=int)]


def curved_points(mesh: TrayMesh, region: Region, step: float, fit: dict | None, seed: int = 0):
    """Sample points of a curved region: a lattice along its curvature when it is a piece of a
    cylinder or a sphere (``fit``, :func:`dmgplan.dmg.curved.revolution_lattice`), else :func:`even_points`.

    Returns
    -------
    points : ndarray, shape (P, 3)
    faces : ndarray of int, shape (P,)
        Mesh face of each point.
    """
    f = region.faces
    if fit is None:
        return even_points(mesh, region, step, seed)
    pts, local = revolution_lattice(mesh.triangles[f], fit, step)
    return pts, f[local]


@dataclass
class ContactSamples:
    """Reachable contact points.

    Attributes
    ----------
    points : ndarray, shape (P, 3)
        Contact points (m).
    normals : ndarray, shape (P, 3)
        Outward unit normals.
    widths : ndarray, shape (P,)
        Pinch widths (m) to the opposite face.
    region : ndarray of int, shape (P,)
        Smooth region of each point.
    rim_distance : ndarray, shape (P,)
        Distance (m) to the region's rim.
    """

    points: np.ndarray
    normals: np.ndarray
    widths: np.ndarray
    region: np.ndarray
    rim_distance: np.ndarray


def sample_contacts(mesh: TrayMesh, regions: list[Region], step: float, max_width: float, reach: float,
                    up=(0.0, 0.0, 1.0), symmetric: bool = True, seed: int = 0,
                    surface: SmoothSurface | None = None) -> ContactSamples:
    """Sample reachable contact points on all regions.

    A point is kept when a ray from it along ``-normal`` first meets a face facing the other way
    (the opposite contact) within ``max_width`` (m), and, on a planar region, the point lies within
    ``reach + step`` (m) of the region's rim (farther, the palm would be over the material at every
    angle; a curved region falls away under the palm, so there the collision checks decide).
    On curved regions the normal is the surface's interpolated normal (``surface``, built from the
    mesh when not given), so the opposite contact is the one across the surface.
    With ``symmetric`` (identical fingers) a pinch between regions A and B is kept on one of them
    only: the one whose normal points most along ``up`` (ties: the lower region index).

    Returns
    -------
    ContactSamples
    """
    fn = mesh.face_normals
    face_region = np.empty(len(mesh.faces), dtype=int)
    for r in regions:
        face_region[r.faces] = r.index
    up = np.asarray(up, dtype=float)
    score = np.array([r.normal @ up for r in regions])
    out = {k: [] for k in ("points", "normals", "widths", "region", "rim_distance")}
    surface = surface if surface is not None else SmoothSurface(mesh, regions, up)
    kept = [c for r in regions if (c := _candidates(mesh, r, step, reach, surface, seed)) is not None]
    if not kept:
        return ContactSamples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, int), np.zeros(0))
    # the opposite contacts of every region's points, in one cast
    p_all, n_all = np.concatenate([k[1] for k in kept]), np.concatenate([k[2] for k in kept])
    t_all, f_all = ray_first_hit(p_all - n_all * 1e-9, -n_all, mesh.triangles, max_t=max_width)
    cut = np.cumsum([len(k[1]) for k in kept])[:-1]
    for (r, pts, nrm, rim), t, f in zip(kept, np.split(t_all, cut), np.split(f_all, cut)):
        hit = f >= 0
        opp = np.zeros(len(pts), dtype=bool)
        opp[hit] = np.einsum("ij,ij->i", fn[f[hit]], nrm[hit]) < -0.5
        ok = opp & (t <= max_width)
        if symmetric:
            other = np.where(f >= 0, face_region[np.maximum(f, 0)], r.index)
            s_self, s_other = score[r.index], score[other]
            prefer = (s_self > s_other + 1e-9) | ((np.abs(s_self - s_other) <= 1e-9) & (r.index <= other))
            ok &= prefer
        out["points"].append(pts[ok])
        out["normals"].append(nrm[ok])
        out["widths"].append(t[ok])
        out["region"].append(np.full(int(ok.sum()), r.index))
        out["rim_distance"].append(rim[ok])
    if not out["points"]:
        return ContactSamples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, int), np.zeros(0))
    return ContactSamples(*(np.concatenate(out[k]) for k in ("points", "normals", "widths", "region", "rim_distance")))


def _candidates(mesh: TrayMesh, r: Region, step: float, reach: float, surface: SmoothSurface, seed: int):
    """A region's sampled points within reach of its rim (planar regions; all of a curved one):
    ``(region, points (P, 3), normals (P, 3), rim distances (P,))``, or None when there is none."""
    if r.planar:
        pts = lattice_points(mesh, r, step)
        nrm = np.broadcast_to(r.normal, pts.shape).copy()
    else:
        pts, fidx = curved_points(mesh, r, step, surface.fits.get(r.index), seed)
        nrm = surface.normals_at(pts, fidx)
    if len(pts) == 0:
        return None
    rim = point_segment_distance(pts, r.rim_a, r.rim_b, within=reach + step if r.planar else None)
    ok = rim <= reach + step if r.planar else np.ones(len(pts), dtype=bool)
    return (r, pts[ok], nrm[ok], rim[ok]) if ok.any() else None
