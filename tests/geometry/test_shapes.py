"""Procedural tray shapes (dmgplan.geometry.shapes) and the bundled l_plate mesh (trays/make_shapes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from dmgplan.errors import InputError
from dmgplan.geometry.shapes import (
    circle_outline,
    disc,
    l_outline,
    l_plate_with_hole,
    plate,
    polygon_area,
    regular_polygon,
)
from dmgplan.model.reader import bundled_dir


def _check_solid(m: trimesh.Trimesh, volume: float, euler: int, rel: float = 1e-9) -> None:
    """Closed, consistently wound outward, no degenerate face, expected volume and topology."""
    assert m.is_watertight
    assert m.is_winding_consistent
    assert m.volume > 0
    assert m.volume == pytest.approx(volume, rel=rel)
    assert m.euler_number == euler  # 2 for a plate, 0 for a plate with one hole
    assert np.all(m.area_faces > 1e-12)
    assert len(m.split(only_watertight=False)) == 1


def _hole_area(m: trimesh.Trimesh, center, radius) -> float:
    """Area of the hole polygon as actually built: the vertices on the hole circle at z = 0."""
    v = m.vertices
    on = (np.abs(np.linalg.norm(v[:, :2] - np.asarray(center), axis=1) - radius) < 1e-9) & (np.abs(v[:, 2]) < 1e-12)
    h = v[on, :2]
    order = np.argsort(np.arctan2(h[:, 1] - center[1], h[:, 0] - center[0]))
    return abs(polygon_area(h[order]))


def test_polygon_area_signs():
    sq = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    assert polygon_area(sq) == pytest.approx(2.0)
    assert polygon_area(sq[::-1]) == pytest.approx(-2.0)
    assert polygon_area(l_outline(300, 200, 100)) == pytest.approx(300 * 100 + 100 * 100)


def test_disc_without_hole():
    m = disc(100.0, 5.0, segments=64)
    _check_solid(m, abs(polygon_area(circle_outline(100.0, 64))) * 5.0, euler=2)
    assert np.allclose(m.bounds, [[-100, -100, 0], [100, 100, 5]], atol=1e-9)
    # polygon area of a 64-gon is within 0.2 % of the circle's
    assert m.volume == pytest.approx(math.pi * 100**2 * 5, rel=2e-3)


def test_annulus_and_off_centre_hole():
    m = disc(100.0, 5.0, segments=64, hole_radius=30.0)
    outer = abs(polygon_area(circle_outline(100.0, 64)))
    _check_solid(m, (outer - _hole_area(m, (0, 0), 30.0)) * 5.0, euler=0)
    m2 = disc(100.0, 4.0, segments=64, hole_radius=30.0, hole_center=(25.0, -10.0))
    _check_solid(m2, (outer - _hole_area(m2, (25, -10), 30.0)) * 4.0, euler=0, rel=1e-6)


def test_regular_polygon_plate_and_orientation():
    hexagon = regular_polygon(6, 100.0, rotation=0.3)
    m = plate(hexagon, 4.0)
    _check_solid(m, abs(polygon_area(hexagon)) * 4.0, euler=2)
    # the same outline given clockwise gives the same solid
    m_cw = plate(hexagon[::-1], 4.0)
    assert m_cw.volume == pytest.approx(m.volume)
    # outward normals: the top faces point up, the bottom faces down
    n = m.face_normals
    c = m.triangles_center
    assert np.all(n[c[:, 2] > 4.0 - 1e-9, 2] > 0.999)
    assert np.all(n[c[:, 2] < 1e-9, 2] < -0.999)


def test_l_plate_with_hole_geometry():
    m = l_plate_with_hole()
    outline = l_outline(300, 300, 120, corner=(-60, -60))
    area = polygon_area(outline) - _hole_area(m, (0, 0), 40.0)
    _check_solid(m, area * 5.0, euler=0)
    assert np.allclose(m.bounds, [[-60, -60, 0], [240, 240, 5]], atol=1e-9)
    # the reflex corner of the L is a vertex of the mesh, exactly
    assert np.any(np.all(np.abs(m.vertices - [60.0, 60.0, 5.0]) < 1e-9, axis=1))
    # no material inside the hole: the hole wall faces point towards the hole's axis
    c = m.triangles_center
    r = np.linalg.norm(c[:, :2], axis=1)
    wall = (np.abs(r - 40.0) < 1.0) & (np.abs(m.face_normals[:, 2]) < 1e-9)
    assert wall.sum() > 0
    radial = c[wall, :2] / r[wall, None]
    assert np.all(np.einsum("ij,ij->i", m.face_normals[wall, :2], radial) < -0.99)


@settings(max_examples=25, deadline=None)
@given(
    radii=st.lists(st.floats(60.0, 150.0), min_size=5, max_size=12),
    hole=st.floats(5.0, 40.0),
    thickness=st.floats(1.0, 20.0),
)
def test_random_star_shaped_plates_are_closed(radii, hole, thickness):
    n = len(radii)
    ang = 2 * np.pi * np.arange(n) / n
    outline = np.stack([np.cos(ang), np.sin(ang)], axis=1) * np.asarray(radii)[:, None]
    # the hole must stay inside the polygon: its inradius is at least min(r) cos(pi / n)
    hole = min(hole, 0.9 * min(radii) * math.cos(math.pi / n))
    m = plate(outline, thickness, hole_center=(0.0, 0.0), hole_radius=hole, segments=32)
    _check_solid(m, (polygon_area(outline) - _hole_area(m, (0, 0), hole)) * thickness, euler=0, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(outline_xy=l_outline(300, 300, 120), thickness=5.0, hole_center=(200, 60), hole_radius=10), "not star-shaped"),
        (dict(outline_xy=l_outline(300, 300, 120), thickness=5.0, hole_center=(200, 200), hole_radius=10), "outside the outline"),
        (dict(outline_xy=circle_outline(50, 32), thickness=5.0, hole_center=(0, 0), hole_radius=60), "reaches or crosses"),
        (dict(outline_xy=circle_outline(50, 32), thickness=0.0), "thickness must be positive"),
        (dict(outline_xy=[[0, 0], [1, 0], [2, 0]], thickness=1.0), "zero area"),
        (dict(outline_xy=[[0, 0], [1, 0]], thickness=1.0), "at least 3"),
        (dict(outline_xy=circle_outline(50, 32), thickness=1.0, hole_center=(0, 0)), "both hole_center and hole_radius"),
        (dict(outline_xy=circle_outline(50, 32), thickness=1.0, hole_center=(0, 0), hole_radius=-1), "radius must be positive"),
    ],
)
def test_plate_rejects_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        plate(**kwargs)


def test_bundled_l_plate_is_what_make_shapes_writes(tmp_path):
    from dmgplan_trays import make_shapes

    make_shapes.main(["--out", str(tmp_path)])
    written = (tmp_path / "l_plate.stl").read_bytes()
    assert written == (bundled_dir() / "meshes" / "l_plate.stl").read_bytes(), "re-run python trays/make_shapes.py"
    m = trimesh.load(tmp_path / "l_plate.stl")
    assert m.is_watertight and m.volume == pytest.approx(l_plate_with_hole().volume, rel=1e-6)
