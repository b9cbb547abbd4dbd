"""Curved smooth regions: the surface's own normals, lattices along the curvature, projection.

A faceted mesh of a curved surface (a cylinder's side, a sphere) has one plane per triangle, but the
surface it stands for has a normal that turns continuously. :class:`SmoothSurface` gives a region
that is a piece of a cylinder or a sphere the fitted surface's radial normal (through the axis or
the centre), and any other curved region its vertex normals (angle-weighted over the region's own
faces only, so a sharp rim does not bend them) interpolated barycentrically inside each face. The
opposite contact found along ``-normal`` is then the one across the surface, not across one
triangle's plane.

Regions that are pieces of a cylinder or of a sphere (:func:`revolution_fit`) are sampled on a
lattice along their curvature (:func:`revolution_lattice`): rings about the axis every ``step`` of
arc and height (cylinder) or of meridian arc (sphere), points every ``step`` of arc along each ring,
placed on the mesh by casting from the axis or the centre. The lattice depends on the fitted
surface, not on the triangles. Other curved regions fall back to an even random sampling.
"""

from __future__ import annotations

import numpy as np

from dmgplan.geometry.frames import tangent_basis
from dmgplan.geometry.kernels import ray_first_hit

FIT_TOL = 0.02
"""Largest RMS distance of the normal lines from the fitted axis or centre, as a fraction of the
radius, for a region to count as a piece of a cylinder or a sphere."""


class SmoothSurface:
    """Surface normals and projection onto the curved regions of a mesh.

    Parameters
    ----------
    mesh : dmgplan.model.mesh.TrayMesh
    regions : list of dmgplan.dmg.surface.Region
    up : array_like, shape (3,)
        The tray's up (the axis of a sphere's rings).

    Attributes
    ----------
    fits : dict {region index: dict}
        The cylinder or sphere fitted to each curved region that is one (:func:`revolution_fit`).
    """

    def __init__(self, mesh, regions, up=(0.0, 0.0, 1.0)):
        self.mesh = mesh
        self.regions = regions
        self.tri = np.asarray(mesh.triangles)
        self.face_region = np.empty(len(mesh.faces), dtype=int)
        for r in regions:
            self.face_region[r.faces] = r.index
        self.fits = {}
        for r in regions:
            if not r.planar:
                f = r.faces
                fit = revolution_fit(mesh.triangles_center[f], mesh.face_normals[f], mesh.area_faces[f], up)
                if fit is not None:
                    self.fits[r.index] = fit
        # corner normals per face: the vertex normal over the faces of its own region, weighted by
        # the faces' angles at the vertex (a quad split in two weighs as much as an unsplit one)
        faces = np.asarray(mesh.faces)
        fn = np.repeat(np.asarray(mesh.face_normals), 3, axis=0) * np.asarray(mesh.face_angles).reshape(-1, 1)
        key = faces.astype(np.int64) * (len(regions) + 1) + self.face_region[:, None]
        uk, inv = np.unique(key.ravel(), return_inverse=True)
        acc = np.zeros((len(uk), 3))
        np.add.at(acc, inv.reshape(-1), fn)
        acc /= np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-300)
        self.corner_normals = acc[inv.reshape(-1)].reshape(-1, 3, 3)

    def normals_at(self, points, faces) -> np.ndarray:
        """Unit surface normals at points (N, 3) lying on faces (N,) -> (N, 3).

        On a fitted cylinder or sphere: the radial direction from the axis or the centre; on other
        faces the corner normals interpolated barycentrically.
        """
        p = np.asarray(points, float).reshape(-1, 3)
        f = np.asarray(faces, int).reshape(-1)
        w = barycentric(p, self.tri[f])
        n = np.einsum("ni,nij->nj", w, self.corner_normals[f])
        reg = self.face_region[f]
        for r, fit in self.fits.items():
            sel = reg == r
            if sel.any():
                rel = p[sel] - fit["center"]
                if fit["kind"] == "cylinder":
                    rel = rel - np.outer(rel @ fit["axis"], fit["axis"])
                n[sel] = rel
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    def project(self, points, normals, region: int, reach: float):
        """Points moved onto a region's surface along their normals, with the normals there.

        Each point is cast from ``reach`` (m) outside, along ``-normal``, onto the region's faces.

        Returns
        -------
        points : ndarray, shape (N, 3)
        normals : ndarray, shape (N, 3)
        ok : ndarray of bool, shape (N,)
            False where the cast missed the region (the point is not over it).
        """
        p = np.asarray(points, float).reshape(-1, 3)
        n = np.asarray(normals, float).reshape(-1, 3)
        faces = self.regions[region].faces
        t, f = ray_first_hit(p + n * reach, -n, self.tri[faces], max_t=2 * reach)
        ok = f >= 0
        out_p, out_n = p.copy(), n.copy()
        out_p[ok] = p[ok] + n[ok] * (reach - t[ok, None])
        out_n[ok] = self.normals_at(out_p[ok], faces[f[ok]])
        return out_p, out_n, ok


def barycentric(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Barycentric weights (N, 3) of points (N, 3) in their triangles (N, 3, 3) (projected on the plane)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    den = np.where(np.abs(d00 * d11 - d01 * d01) > 1e-300, d00 * d11 - d01 * d01, 1.0)
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    return np.clip(np.stack([1 - v - w, v, w], axis=1), 0.0, 1.0)


def revolution_fit(points, normals, weights, up) -> dict | None:
    """Fit a cylinder or a sphere to a region from its face centres and normals.

    Parameters
    ----------
    points, normals : ndarray, shape (F, 3)
        Face centroids (m) and unit face normals.
    weights : ndarray, shape (F,)
        Face areas.
    up : array_like, shape (3,)
        Axis used for a sphere's rings (the tray's up).

    Returns
    -------
    dict or None
        ``kind`` ("cylinder" or "sphere"), ``center`` (3,), ``axis`` (3,) unit, ``radius`` (m);
        None when neither fits within :data:`FIT_TOL`.
    """
    w = np.asarray(weights, float) / max(float(np.sum(weights)), 1e-300)
    n = np.asarray(normals, float)
    p = np.asarray(points, float)
    m = np.einsum("f,fi,fj->ij", w, n, n)
    evals, evecs = np.linalg.eigh(m)
    up = np.asarray(up, float)
    if evals[0] < 1e-4 and evals[1] > 1e-2:
        axis = evecs[:, 0]
        kind = "cylinder"
    elif evals[0] > 1e-2:
        axis = up / np.linalg.norm(up)
        kind = "sphere"
    else:
        return None
    if axis @ up < 0 or (abs(axis @ up) < 1e-9 and axis[np.argmax(np.abs(axis))] < 0):
        axis = -axis
    # the point closest (least squares) to every normal line; along a cylinder's axis: its centre
    proj = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
    if kind == "cylinder":
        pa = np.eye(3) - np.outer(axis, axis)
        proj = np.einsum("ij,fjk,kl->fil", pa, proj, pa)
    a_mat = np.einsum("f,fij->ij", w, proj)
    b_vec = np.einsum("f,fij,fj->i", w, proj, p)
    if kind == "cylinder":
        a_mat = a_mat + np.outer(axis, axis)  # fix the free coordinate along the axis
        b_vec = b_vec + axis * (axis @ (w @ p))
    center = np.linalg.solve(a_mat, b_vec)
    rel = p - center
    if kind == "cylinder":
        rel = rel - np.outer(rel @ axis, axis)
    radius = float(w @ np.linalg.norm(rel, axis=1))
    off = rel - np.einsum("fi,f->fi", n, np.einsum("fi,fi->f", rel, n))  # normal line's distance
    rms = float(np.sqrt(w @ np.sum(off * off, axis=1)))
    if radius <= 0 or rms > FIT_TOL * radius:
        return None
    return {"kind": kind, "center": center, "axis": axis, "radius": radius}


def revolution_lattice(tri: np.ndarray, fit: dict, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice along the curvature of a cylinder or sphere piece, placed on its triangles.

    Rings about the axis: a cylinder's every ``step`` of height over the region's extent (centred,
    as the planar lattice), a sphere's every ``step`` of meridian arc from pole to pole (centred);
    on each ring ``round(circumference / step)`` points, half a spacing from the reference tangent
    of the axis. A point is cast from the axis (cylinder) or the centre (sphere) towards its
    direction and kept where it meets the region's triangles.

    Parameters
    ----------
    tri : ndarray, shape (F, 3, 3)
        The region's triangles (m).
    fit : dict
        From :func:`revolution_fit`.
    step : float

    Returns
    -------
    points : ndarray, shape (P, 3)
    faces : ndarray of int, shape (P,)
        Index into ``tri`` of the triangle each point is on.
    """
    c, a, rho = fit["center"], fit["axis"], fit["radius"]
    e1, e2 = tangent_basis(a)
    v = tri.reshape(-1, 3) - c
    if fit["kind"] == "cylinder":
        h = v @ a
        lo, hi = float(h.min()), float(h.max())
        n_h = max(int(np.floor((hi - lo) / step + 1e-9)), 1)
        heights = lo + (hi - lo - (n_h - 1) * step) / 2 + step * np.arange(n_h)
        rings = [(c + z * a, rho) for z in heights]
        origins, dirs = [], []
        for base, r in rings:
            k = max(int(round(2 * np.pi * r / step)), 3)
            phi = 2 * np.pi * (np.arange(k) + 0.5) / k
            d = np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2)
            origins.append(np.broadcast_to(base, d.shape))
            dirs.append(d)
    else:
        n_psi = max(int(np.floor(np.pi * rho / step + 1e-9)), 1)
        psi = (np.pi * rho - (n_psi - 1) * step) / 2 / rho + step / rho * np.arange(n_psi)
        origins, dirs = [], []
        for s in psi:
            k = max(int(round(2 * np.pi * rho * np.sin(s) / step)), 1)
            phi = 2 * np.pi * (np.arange(k) + 0.5) / k
            d = np.sin(s) * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2)) + np.cos(s) * a
            origins.append(np.broadcast_to(c, d.shape))
            dirs.append(d)
    o = np.concatenate(origins)
    d = np.concatenate(dirs)
    t, f = ray_first_hit(o, d, tri, max_t=2.0 * rho)
    ok = f >= 0
    return o[ok] + d[ok] * t[ok, None], f[ok]
