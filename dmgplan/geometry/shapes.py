"""Procedural tray shapes: flat plates of any star-shaped outline, with an optional round hole.

The meshes are built without any triangulation library: every outline vertex is joined to the
point straight "below" it on the hole (or to a centre point when there is no hole) along the ray
from the hole centre, which gives a fan (no hole) or a strip of quads (with a hole) on the top and
bottom faces, plus quads on the outer rim and on the hole's wall. This needs the outline to be
*star-shaped* with respect to the hole centre (every ray from it leaves the outline exactly once);
:func:`plate` checks that. The result is watertight, outward-oriented and has shared vertices.

Shapes
------
- :func:`plate` -- the general constructor (outline polygon, thickness, optional round hole);
- :func:`disc`, :func:`regular_polygon`, :func:`l_outline` -- outlines and a ready-made disc;
- :func:`l_plate_with_hole` -- the bundled ``l_plate`` tray (trays/make_shapes.py).

All lengths are in the caller's unit (the bundled STL files are written in millimetres).
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.core.imports import import_whole
from dmgplan.errors import InputError

trimesh = import_whole("trimesh")

__all__ = ["circle_outline", "disc", "l_outline", "l_plate_with_hole", "plate", "polygon_area", "regular_polygon"]


def polygon_area(xy) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise), shoelace formula.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Vertices, the last one not repeated.
    """
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    return float(0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def circle_outline(radius: float, segments: int = 96, center=(0.0, 0.0)) -> np.ndarray:
    """Vertices of a regular ``segments``-gon inscribed in a circle, counter-clockwise, shape (N, 2)."""
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"circle radius must be positive, got {radius}")
    if segments < 3:
        raise InputError(f"a circle needs at least 3 segments, got {segments}")
    a = 2 * np.pi * np.arange(segments) / segments
    return np.asarray(center, float) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def regular_polygon(n: int, circumradius: float, rotation: float = 0.0, center=(0.0, 0.0)) -> np.ndarray:
    """Vertices of a regular n-gon (counter-clockwise), first vertex at angle ``rotation`` (rad)."""
    if n < 3:
        raise InputError(f"a polygon needs at least 3 vertices, got {n}")
    if not (math.isfinite(circumradius) and circumradius > 0):
        raise InputError(f"polygon circumradius must be positive, got {circumradius}")
    a = rotation + 2 * np.pi * np.arange(n) / n
    return np.asarray(center, float) + circumradius * np.stack([np.cos(a), np.sin(a)], axis=1)


def l_outline(length_x: float, length_y: float, width: float, corner=(0.0, 0.0)) -> np.ndarray:
    """Outline of an L: two arms of the given ``width`` along +x and +y from the outer ``corner``.

    The arm along x is ``length_x`` long, the arm along y ``length_y``; both include the shared
    square ``width x width`` at the corner. Vertices counter-clockwise, shape (6, 2).
    """
    if not (0 < width < min(length_x, length_y)):
        raise InputError(f"L outline needs 0 < width < arm lengths, got width {width}, arms {length_x}, {length_y}")
    x0, y0 = map(float, corner)
    return np.array(
        [[x0, y0], [x0 + length_x, y0], [x0 + length_x, y0 + width], [x0 + width, y0 + width],
         [x0 + width, y0 + length_y], [x0, y0 + length_y]], dtype=float)


def _inside(poly: np.ndarray, q: np.ndarray) -> bool:
    """Whether point ``q`` lies strictly inside polygon ``poly`` (even-odd rule)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    cond = (a[:, 1] > q[1]) != (b[:, 1] > q[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (q[1] - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.sum(cond & (q[0] < xc)) % 2 == 1)


def _ray_exits(outline: np.ndarray, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Distance along each ray from ``origin`` to the outline; raises if a ray does not exit once."""
    a = outline - origin
    b = np.roll(outline, -1, axis=0) - origin
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (R, 2)
    e = b - a  # (M, 2)
    # origin + t d = a + s e  ->  t d - s e = a
    den = d[:, None, 0] * (-e[None, :, 1]) - d[:, None, 1] * (-e[None, :, 0])  # (R, M)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[None, :, 0] * (-e[None, :, 1]) - a[None, :, 1] * (-e[None, :, 0])) / den
        s = (d[:, None, 0] * a[None, :, 1] - d[:, None, 1] * a[None, :, 0]) / den
    tol = 1e-9
    hit = (np.abs(den) > 1e-15) & (t > tol) & (s >= -tol) & (s <= 1 + tol)
    out = np.empty(len(angles))
    for i in range(len(angles)):
        ts = np.sort(t[i, hit[i]])
        # a ray through a vertex meets its two edges at (numerically) the same distance
        ts = ts[np.r_[True, np.diff(ts) > 1e-9 * (1.0 + ts[1:])]] if len(ts) else ts
        if len(ts) != 1:
            raise InputError(
                f"the outline is not star-shaped around ({origin[0]:g}, {origin[1]:g}): a ray at "
                f"{math.degrees(angles[i]):.1f} deg crosses it {len(ts)} times; move the hole centre (or 'center') "
                "to a point from which the whole outline is visible"
            )
        out[i] = ts[0]
    return out


def plate(outline_xy, thickness: float, hole_center=None, hole_radius: float | None = None,
          segments: int = 96, center=None) -> trimesh.Trimesh:
    """A flat plate of a star-shaped outline, ``z`` from 0 to ``thickness``, with an optional round hole.

    Parameters
    ----------
    outline_xy : array_like, shape (N, 2)
        Outline polygon (either orientation, last vertex not repeated). Must be star-shaped with
        respect to the hole centre (or ``center`` when there is no hole).
    thickness : float
        Plate thickness (same unit as the outline).
    hole_center : array_like, shape (2,), optional
        Centre of a round through-hole; the hole must lie strictly inside the outline.
    hole_radius : float, optional
        Hole radius; given together with ``hole_center``.
    segments : int
        Number of segments of the hole circle; the outline's own vertices are added to them so
        that its corners are exact.
    center : array_like, shape (2,), optional
        Fan centre when there is no hole (default: the outline's area centroid).

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward normals, positive volume ``area * thickness``.

    Raises
    ------
    InputError
        Degenerate outline, non-positive thickness, a hole that leaves the outline, or an outline
        that is not star-shaped around the centre.
    """
    poly = np.asarray(outline_xy, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
        raise InputError("plate outline must be at least 3 finite [x, y] points")
    area = polygon_area(poly)
    if abs(area) < 1e-12:
        raise InputError("plate outline has zero area")
    if area < 0:
        poly = poly[::-1].copy()
        area = -area
    if not (math.isfinite(thickness) and thickness > 0):
        raise InputError(f"plate thickness must be positive, got {thickness}")
    if (hole_center is None) != (hole_radius is None):
        raise InputError("give both hole_center and hole_radius, or neither")
    has_hole = hole_center is not None
    if has_hole:
        c = np.asarray(hole_center, dtype=float).reshape(2)
        r = float(hole_radius)
        if not (math.isfinite(r) and r > 0):
            raise InputError(f"hole radius must be positive, got {hole_radius}")
    else:
        if center is None:
            x, y = poly[:, 0], poly[:, 1]
            cross = x * np.roll(y, -1) - np.roll(x, -1) * y
            center = [np.sum((x + np.roll(x, -1)) * cross) / (6 * area), np.sum((y + np.roll(y, -1)) * cross) / (6 * area)]
        c = np.asarray(center, dtype=float).reshape(2)
        r = 0.0
    if segments < 3:
        raise InputError(f"the hole needs at least 3 segments, got {segments}")
    if not _inside(poly, c):
        what = "hole centre" if has_hole else "centre"
        raise InputError(f"the {what} ({c[0]:g}, {c[1]:g}) lies outside the outline")
    # ray angles: the outline's corners, plus evenly spaced ones for a round hole
    corner_ang = np.mod(np.arctan2(poly[:, 1] - c[1], poly[:, 0] - c[0]), 2 * np.pi)
    ang = corner_ang
    if has_hole:
        ang = np.concatenate([ang, 2 * np.pi * np.arange(segments) / segments])
    ang = np.unique(np.round(ang, 12))
    if len(ang) > 1 and ang[-1] - ang[0] > 2 * np.pi - 1e-12:
        ang = ang[:-1]
    dist = _ray_exits(poly, c, ang)
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    outer = c + dist[:, None] * dirs
    if has_hole and np.any(dist <= r * (1 + 1e-9) + 1e-12):
        raise InputError(f"the hole (radius {r:g} at {c.tolist()}) reaches or crosses the outline; make it smaller or move it")
    m = len(ang)
    z0, z1 = 0.0, float(thickness)
    # vertices: outer bottom, outer top, then (hole bottom, hole top) or (centre bottom, centre top)
    verts = [np.c_[outer, np.full(m, z0)], np.c_[outer, np.full(m, z1)]]
    if has_hole:
        inner = c + r * dirs
        verts += [np.c_[inner, np.full(m, z0)], np.c_[inner, np.full(m, z1)]]
    else:
        verts += [np.array([[c[0], c[1], z0]]), np.array([[c[0], c[1], z1]])]
    v = np.concatenate(verts)
    i = np.arange(m)
    j = (i + 1) % m
    ob, ot = i, m + i
    obj, otj = j, m + j
    faces = [
        np.stack([ob, obj, otj], axis=1), np.stack([ob, otj, ot], axis=1),  # outer rim, facing out
    ]
    if has_hole:
        hb, ht, hbj, htj = 2 * m + i, 3 * m + i, 2 * m + j, 3 * m + j
        faces += [
            np.stack([ot, otj, htj], axis=1), np.stack([ot, htj, ht], axis=1),  # top (+z)
            np.stack([ob, hbj, obj], axis=1), np.stack([ob, hb, hbj], axis=1),  # bottom (-z)
            np.stack([hb, ht, htj], axis=1), np.stack([hb, htj, hbj], axis=1),  # hole wall, facing the axis
        ]
    else:
        cb, ct = np.full(m, 2 * m), np.full(m, 2 * m + 1)
        faces += [np.stack([ot, otj, ct], axis=1), np.stack([ob, cb, obj], axis=1)]
    mesh = trimesh.Trimesh(vertices=v, faces=np.concatenate(faces), process=False)
    mesh.merge_vertices()
    if not mesh.is_watertight or mesh.volume <= 0:  # pragma: no cover - guarded by construction
        raise InputError("could not build a closed plate from this outline")
    return mesh


def disc(radius: float, thickness: float, segments: int = 96, hole_radius: float | None = None,
         hole_center=(0.0, 0.0)) -> trimesh.Trimesh:
    """A round plate centred at the origin, optionally with a round hole (an annulus when centred)."""
    outline = circle_outline(radius, segments)
    if hole_radius is None:
        return plate(outline, thickness, center=(0.0, 0.0))
    return plate(outline, thickness, hole_center=hole_center, hole_radius=hole_radius, segments=segments)


def l_plate_with_hole(length: float = 300.0, width: float = 120.0, thickness: float = 5.0,
                      hole_radius: float = 40.0, segments: int = 64) -> trimesh.Trimesh:
    """The bundled ``l_plate`` tray: an L of two ``length x width`` arms with a round hole at the elbow.

    The elbow square is centred on the origin (the outer corner at ``(-width/2, -width/2)``), the
    arms run along +x and +y, and the hole is centred at the origin. Default: 300 mm arms,
    120 mm wide, 5 mm thick, 80 mm hole (units: whatever the caller uses; the bundled STL is mm).
    """
    h = width / 2.0
    outline = l_outline(length, length, width, corner=(-h, -h))
    return plate(outline, thickness, hole_center=(0.0, 0.0), hole_radius=hole_radius, segments=segments)
