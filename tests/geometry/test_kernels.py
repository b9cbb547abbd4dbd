"""Vectorised geometric kernels (dmgplan.geometry.kernels) against analytic answers and trimesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from dmgplan.geometry.kernels import (
    point_segment_distance,
    points_in_triangles_2d,
    ray_first_hit,
    winding_numbers,
)

SEED = 7


def _box(center, extents):
    return trimesh.creation.box(extents=extents, transform=trimesh.transformations.translation_matrix(center))


def _in_box(p, center, extents):
    return np.all(np.abs(p - np.asarray(center)) < np.asarray(extents) / 2, axis=1)


def _away_from_faces(p, boxes, margin):
    """Points farther than ``margin`` from every face plane band of every box (no on-surface ties)."""
    ok = np.ones(len(p), dtype=bool)
    for c, e in boxes:
        d = np.abs(np.abs(p - np.asarray(c)) - np.asarray(e) / 2)
        ok &= np.all(d > margin, axis=1)
    return ok


# ---------------------------------------------------------------------- winding numbers
def test_winding_numbers_of_a_box():
    c, e = (0.1, -0.2, 0.3), (0.3, 0.2, 0.05)
    box = _box(c, e)
    rng = np.random.default_rng(SEED)
    p = np.asarray(c) + rng.uniform(-1, 1, size=(4000, 3)) * np.asarray(e)
    p = p[_away_from_faces(p, [(c, e)], 1e-6)]
    w = winding_numbers(p, box.triangles)
    inside = _in_box(p, c, e)
    assert inside.any() and (~inside).any()
    # 1 inside, 0 outside (closed, outward oriented)
    assert np.allclose(w[inside], 1.0, atol=1e-9)
    assert np.allclose(w[~inside], 0.0, atol=1e-9)
    # trimesh's own inside test needs rtree/embree (not dependencies): check its analytic volume
    # instead -- the fraction of uniform samples with w > 0.5 matches volume / sampled volume
    assert abs((w > 0.5).mean() - box.volume / np.prod(2 * np.asarray(e))) < 0.03
    # reversed orientation gives -1 inside
    assert np.allclose(winding_numbers(p[inside], box.triangles[:, ::-1]), -1.0, atol=1e-9)


def test_winding_numbers_of_two_interpenetrating_boxes():
    """Two closed boxes that overlap: w counts the boxes containing the point (0, 1 or 2)."""
    a = ((0.0, 0.0, 0.0), (0.2, 0.1, 0.1))
    b = ((0.08, 0.03, 0.02), (0.1, 0.1, 0.1))
    soup = np.concatenate([_box(*a).triangles, _box(*b).triangles])
    rng = np.random.default_rng(SEED + 1)
    p = rng.uniform([-0.15, -0.1, -0.1], [0.2, 0.12, 0.1], size=(6000, 3))
    p = p[_away_from_faces(p, [a, b], 1e-6)]
    count = _in_box(p, *a).astype(int) + _in_box(p, *b).astype(int)
    assert set(count.tolist()) == {0, 1, 2}
    w = winding_numbers(p, soup)
    assert np.allclose(w, count, atol=1e-9)
    # the union's inside is w > 0.5; trimesh's contains on the concatenated (non-manifold) soup
    # is not trustworthy there, so compare with the analytic union
    assert np.array_equal(w > 0.5, count > 0)


def test_winding_numbers_chunking_is_invisible():
    box = _box((0, 0, 0), (1, 1, 1))
    p = np.random.default_rng(SEED + 2).uniform(-1, 1, size=(500, 3))
    assert np.allclose(winding_numbers(p, box.triangles, chunk=1), winding_numbers(p, box.triangles), atol=1e-12)


# ---------------------------------------------------------------------- ray casts
def test_ray_first_hit_analytic():
    """Rays against an axis-aligned box: first hit t by slab arithmetic."""
    c, e = np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.2, 0.005])
    box = _box(c, e)
    o = np.array([
        [0.0, 0.0, 1.0],     # straight down onto the top face at z = 0.0025
        [0.05, 0.02, 0.001],  # inside, going down: exits through the bottom at -0.0025
        [-1.0, 0.05, 0.0],   # from -x along +x: hits x = -0.15
        [0.0, 0.0, 1.0],     # up, away: no hit
        [1.0, 1.0, 1.0],     # misses the box
        [0.0, 0.3, 0.0],     # along -y, with a non-unit direction
    ])
    d = np.array([[0, 0, -1], [0, 0, -1], [1, 0, 0], [0, 0, 1], [0, 0, -1], [0, -2.0, 0]], float)
    t, f = ray_first_hit(o, d, box.triangles)
    expected = np.array([1.0 - 0.0025, 0.001 + 0.0025, 1.0 - 0.15, np.inf, np.inf, (0.3 - 0.1) / 2.0])
    assert np.allclose(t[np.isfinite(expected)], expected[np.isfinite(expected)], atol=1e-12)
    assert np.all(np.isinf(t[~np.isfinite(expected)]))
    assert np.array_equal(f < 0, ~np.isfinite(expected))
    # the face index names a triangle on the plane hit
    hit_pts = o[:3] + t[:3, None] * d[:3]
    for pt, fi in zip(hit_pts, f[:3]):
        n = box.face_normals[fi]
        assert abs(n @ (pt - box.triangles[fi, 0])) < 1e-12


def test_ray_first_hit_random_vs_slabs():
    c, e = np.array([0.01, -0.02, 0.03]), np.array([0.2, 0.1, 0.05])
    box = _box(c, e)
    rng = np.random.default_rng(SEED + 3)
    o = rng.uniform(-0.5, 0.5, size=(400, 3))
    # half the rays aim at a random point of the box, half go anywhere
    aim = c + rng.uniform(-0.5, 0.5, size=(400, 3)) * e
    d = np.where(np.arange(400)[:, None] < 200, aim - o, rng.normal(size=(400, 3)))
    lo, hi = c - e / 2, c + e / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    tmin = np.max(np.minimum(t1, t2), axis=1)
    tmax = np.min(np.maximum(t1, t2), axis=1)
    start_in = np.all((o > lo) & (o < hi), axis=1)
    expected = np.where(start_in, tmax, np.where((tmax >= tmin) & (tmin > 0), tmin, np.inf))
    t, _ = ray_first_hit(o, d, box.triangles)
    fin = np.isfinite(expected)
    assert fin.sum() > 20 and (~fin).sum() > 20
    assert np.allclose(t[fin], expected[fin], rtol=0, atol=1e-9)
    assert np.all(np.isinf(t[~fin]))


# ---------------------------------------------------------------------- distances
def test_point_segment_distance_by_hand():
    a = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    b = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # the second one is degenerate: a point
    p = np.array([
        [0.5, 0.3, 0.0],    # over the first segment: 0.3
        [-0.3, -0.4, 0.0],  # beyond its start: |(-0.3, -0.4)| = 0.5
        [2.0, 0.0, 0.0],    # beyond its end: 1
        [0.0, 1.2, 0.0],    # near the point segment: 0.2
        [0.5, 0.0, 0.7],    # above the segment: 0.7
    ])
    assert np.allclose(point_segment_distance(p, a, b), [0.3, 0.5, 1.0, 0.2, 0.7], atol=1e-12)
    assert np.all(np.isinf(point_segment_distance(p, np.zeros((0, 3)), np.zeros((0, 3)))))


def test_point_segment_distance_vs_rectangle_rim():
    """Distance to the rim of the paper plate (4 segments) = min of the 4 slab distances, inside."""
    x0, x1, y0, y1 = -0.136, 0.164, -0.1, 0.1
    corners = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], float)
    a, b = corners, np.roll(corners, -1, axis=0)
    rng = np.random.default_rng(SEED + 4)
    p = np.column_stack([rng.uniform(x0, x1, 1000), rng.uniform(y0, y1, 1000), np.zeros(1000)])
    expected = np.minimum.reduce([p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]])
    assert np.allclose(point_segment_distance(p, a, b, chunk=3), expected, atol=1e-12)


def test_point_segment_distance_within_a_threshold():
    """With ``within``, distances up to it are those of the slab formula; the others exceed it."""
    x0, x1, y0, y1 = -0.136, 0.164, -0.1, 0.1
    rng = np.random.default_rng(SEED + 5)
    # the rim cut into 400 short segments (the perturbed rim of a scanned plate)
    t = np.linspace(0.0, 1.0, 101)[:-1]
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], float)
    pts = np.concatenate([c0 + t[:, None] * (c1 - c0) for c0, c1 in zip(corners[:-1], corners[1:])])
    a = np.column_stack([pts, np.zeros(len(pts))])
    b = np.roll(a, -1, axis=0)
    p = np.column_stack([rng.uniform(x0, x1, 3000), rng.uniform(y0, y1, 3000), np.zeros(3000)])
    expected = np.minimum.reduce([p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]])
    got = point_segment_distance(p, a, b, within=0.04)
    near = expected <= 0.04
    assert 500 < near.sum() < 2900
    assert np.allclose(got[near], expected[near], atol=1e-12)
    assert np.all(got[~near] > 0.04)
    assert np.array_equal(got[near], point_segment_distance(p, a, b)[near])  # the same numbers


# ---------------------------------------------------------------------- 2-D point in triangles
def test_points_in_triangles_2d():
    tris = np.array([[[0, 0], [1, 0], [0, 1]], [[2, 2], [3, 2], [2, 3]]], float)
    p = np.array([[0.2, 0.2], [0.6, 0.6], [2.1, 2.1], [1.5, 1.5], [-0.1, 0.5], [0.5, 0.5], [0.0, 0.0]])
    assert points_in_triangles_2d(p, tris).tolist() == [True, False, True, False, False, True, True]
    # a negative margin keeps points strictly inside (edges and vertices excluded)
    strict = points_in_triangles_2d(p, tris, margin=-1e-9)
    assert strict.tolist() == [True, False, True, False, False, False, False]
    # orientation of the triangles does not matter
    assert np.array_equal(points_in_triangles_2d(p, tris[:, ::-1]), points_in_triangles_2d(p, tris))
    # degenerate (zero-area) triangles hold nothing
    assert not points_in_triangles_2d([[0.5, 0.0]], [[[0, 0], [1, 0], [2, 0]]]).any()


def test_points_in_triangles_2d_random_vs_polygon_area():
    """Random points in a fan-triangulated convex polygon vs the half-plane test of its edges."""
    ang = np.sort(np.random.default_rng(SEED + 5).uniform(0, 2 * np.pi, 9))
    poly = np.column_stack([np.cos(ang), np.sin(ang)])
    tris = np.stack([np.broadcast_to(poly[0], (7, 2)), poly[1:-1], poly[2:]], axis=1)
    p = np.random.default_rng(SEED + 6).uniform(-1, 1, size=(3000, 2))
    e = np.roll(poly, -1, axis=0) - poly
    cross = e[:, 0] * (p[:, None, 1] - poly[:, 1]) - e[:, 1] * (p[:, None, 0] - poly[:, 0])
    inside = np.all(cross > 1e-9, axis=1)
    outside = np.any(cross < -1e-9, axis=1)
    got = points_in_triangles_2d(p, tris)
    assert inside.sum() > 100
    assert np.all(got[inside]) and not np.any(got[outside])


@pytest.mark.parametrize("n", [0, 1])
def test_empty_inputs(n):
    tri = _box((0, 0, 0), (1, 1, 1)).triangles
    pts = np.zeros((n, 3))
    assert winding_numbers(pts, tri).shape == (n,)
    t, f = ray_first_hit(pts, np.ones((n, 3)), tri)
    assert t.shape == (n,) and f.shape == (n,)
