"""Closed parts as unions of convex pieces (dmgplan.geometry.solids): exact inside tests and margins.

Every check is against an independent computation written here: winding numbers of the triangles
(the generalised winding number, van Oosterom and Strackee) and distances to the surface computed
point by point.
"""

from __future__ import annotations

import numpy as np
import pytest
from support import MESHES

from dmgplan.geometry.kernels import winding_numbers
from dmgplan.geometry.solids import SolidPart
from dmgplan.model.mesh import load_mesh

WALLED = MESHES / "pybullet_tray" / "tray_textured4.obj"

# a hexahedron's 12 outward triangles: corners indexed by (x, y, z) bits
_HEX_FACES = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                       [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])


def _hexahedron(size=(0.3, 0.01, 0.1), twist=0.0, seed=0, jitter=0.0) -> np.ndarray:
    """Triangles (12, 3, 3) of a box whose corners are moved: ``twist`` (m) lifts the two corners of
    the top face off its triangles' shared diagonal (1-7), so the top folds into a valley (a reflex
    edge: not convex) for twist > 0 and a ridge for twist < 0; ``jitter`` moves every corner."""
    s = np.asarray(size, float)
    c = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], float)  # x, y, z bits
    v = (c - 0.5) * s
    v[3, 2] += twist  # corner (0, 1, 1)
    v[5, 2] += twist  # corner (1, 0, 1)
    v += np.random.default_rng(seed).normal(scale=jitter, size=v.shape)
    tri = v[_HEX_FACES]
    # orient outward: positive signed volume of each (centroid, triangle) tetrahedron
    o = v.mean(axis=0)
    vol = np.einsum("ij,ij->i", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), tri[:, 0] - o)
    tri[vol < 0] = tri[vol < 0][:, [0, 2, 1]]
    return tri


def _seg_distance(p, a, b):
    """Distance from points (N, 3) to the segment a-b (3,), (3,)."""
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _surface_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Exact distance (m) from points (N, 3) to triangles (F, 3, 3): to the plane where the foot falls
    inside the triangle, else to the nearest edge."""
    best = np.full(len(p), np.inf)
    for a, b, c in tri:
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        foot = p - ((p - a) @ n)[:, None] * n
        # barycentric coordinates of the foot
        v0, v1, v2 = b - a, c - a, foot - a
        d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
        d20, d21 = v2 @ v0, v2 @ v1
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        inside = (v >= 0) & (w >= 0) & (v + w <= 1)
        d = np.where(inside, np.abs((p - a) @ n),
                     np.minimum(np.minimum(_seg_distance(p, a, b), _seg_distance(p, b, c)), _seg_distance(p, c, a)))
        best = np.minimum(best, d)
    return best


@pytest.fixture(scope="module")
def walled_parts():
    m = load_mesh(WALLED, units="m", scale=0.5)
    return m, m.solids()


def test_twisted_box_is_star_not_convex_and_exact():
    tri = _hexahedron(twist=0.002)
    part = SolidPart.build(tri)
    assert part.kind == "star" and len(part.piece_idx) == 12
    rng = np.random.default_rng(1)
    p = rng.uniform(part.hull_lo - 0.003, part.hull_hi + 0.003, size=(200000, 3))
    w = winding_numbers(p, tri)
    got = part.contains(p)
    assert np.array_equal(got, w > 0.5)
    assert 0.2 < got.mean() < 0.8
    # not convex: a vertex lies outside a face's plane, and some points of the hull are outside
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    off = np.einsum("vj,fj->vf", tri.reshape(-1, 3), n) - np.einsum("fj,fj->f", n, tri[:, 0])
    assert off.max() > 0
    inside_hull = ~part.outside_by(p, 0.0)
    assert np.any(inside_hull & ~got)


def test_twisted_box_reflex_fold_and_jitter():
    # a negative twist folds the top inwards (a reflex edge): still star-shaped about the centroid
    for twist, jitter, seed in ((-0.002, 0.0, 0), (0.001, 0.0005, 3), (-0.001, 0.0005, 4)):
        tri = _hexahedron(size=(0.2, 0.012, 0.08), twist=twist, jitter=jitter, seed=seed)
        part = SolidPart.build(tri)
        assert part.kind == "star"
        rng = np.random.default_rng(seed + 10)
        p = rng.uniform(part.hull_lo - 0.002, part.hull_hi + 0.002, size=(100000, 3))
        assert np.array_equal(part.contains(p), winding_numbers(p, tri) > 0.5)


def test_points_next_to_the_surface(walled_parts):
    """Points 1e-9 m off random points of the walls' surfaces: the same side as the winding number."""
    _, parts = walled_parts
    rng = np.random.default_rng(5)
    for part in parts:
        tri = part.triangles
        f = rng.integers(0, len(tri), 20000)
        b = rng.dirichlet([1, 1, 1], 20000)
        p = np.einsum("ni,nij->nj", b, tri[f]) + rng.normal(size=(20000, 3)) * 1e-9
        w = winding_numbers(p, tri)
        clear = np.abs(w - 0.5) > 0.05  # the winding number itself is only sure off the surface
        assert clear.mean() > 0.9
        assert np.array_equal(part.contains(p)[clear], (w > 0.5)[clear])


def test_walled_tray_parts(walled_parts):
    mesh, parts = walled_parts
    kinds = sorted(p.kind for p in parts)
    # the base and one wall are convex within the mesh's tolerance; four walls are twisted
    assert kinds == ["convex", "convex", "star", "star", "star", "star"]
    rng = np.random.default_rng(2)
    lo, hi = mesh.bounds
    p = rng.uniform(lo - 0.01, hi + 0.01, size=(60000, 3))
    for part in parts:
        if part.kind == "star":
            assert np.array_equal(part.contains(p), winding_numbers(p, part.triangles) > 0.5)


def test_not_star_shaped_counts_ray_crossings():
    # an L-shaped prism: the centroid of its vertices lies in the notch, outside the part
    outline = np.array([[0, 0], [0.2, 0], [0.2, 0.02], [0.02, 0.02], [0.02, 0.2], [0, 0.2]])
    tri = _prism(outline, 0.02)
    part = SolidPart.build(tri)
    assert part.kind == "crossing"
    rng = np.random.default_rng(4)
    p = rng.uniform([-0.01, -0.01, -0.01], [0.21, 0.21, 0.03], size=(20000, 3))
    assert np.array_equal(part.contains(p), winding_numbers(p, tri) > 0.5)
    sure = part.inside_by(p, 1e-9)  # certain only inside, and farther than the margin from the surface
    assert sure.sum() > 1000
    assert np.all(winding_numbers(p[sure], tri) > 0.5)
    assert np.all(_surface_distance(p[sure], tri) >= 1e-9)


def _prism(outline: np.ndarray, height: float) -> np.ndarray:
    """Closed outward triangles of a prism over a simple polygon outline (counter-clockwise), fanned
    from the outline's vertex 0 (the L outline above is fan-triangulable from it)."""
    n = len(outline)
    bot = np.c_[outline, np.zeros(n)]
    top = np.c_[outline, np.full(n, height)]
    tris = []
    for i in range(1, n - 1):
        tris.append([top[0], top[i], top[i + 1]])
        tris.append([bot[0], bot[i + 1], bot[i]])
    for i in range(n):
        j = (i + 1) % n
        tris.append([bot[i], bot[j], top[j]])
        tris.append([bot[i], top[j], top[i]])
    return np.array(tris)


def test_margins_are_distances(walled_parts):
    """inside_by / outside_by (margin m) only for points at least m from the surface, on that side."""
    _, parts = walled_parts
    part = next(p for p in parts if p.kind == "star")
    rng = np.random.default_rng(6)
    c = (part.hull_lo + part.hull_hi) / 2
    half = (part.hull_hi - part.hull_lo) / 2
    p = c + rng.uniform(-1.3, 1.3, size=(4000, 3)) * half
    m = 0.002
    ins = part.inside_by(p, m)
    out = part.outside_by(p, m)
    assert ins.sum() > 50 and out.sum() > 1000 and not np.any(ins & out)
    w = winding_numbers(p, part.triangles)
    assert np.all(w[ins] > 0.5) and np.all(w[out] < 0.5)
    sel = np.flatnonzero(ins | out)
    assert np.all(_surface_distance(p[sel], part.triangles) >= m * (1 - 1e-9))


def test_convex_part_keeps_its_planes():
    tri = _hexahedron(size=(0.1, 0.05, 0.02))
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    d = np.einsum("ij,ij->i", n, tri[:, 0])
    part = SolidPart.build(tri, planes=(n, d))
    assert part.kind == "convex"
    p = np.random.default_rng(7).uniform(-0.06, 0.06, size=(50000, 3))
    assert np.array_equal(part.contains(p), np.all(p @ n.T - d < 0.0, axis=1))
    inside = np.all(np.abs(p) < np.array([0.05, 0.025, 0.01]) - 1e-3, axis=1)
    assert inside.sum() > 1000 and np.array_equal(part.inside_by(p, 1e-3), inside)


def test_a_finely_tessellated_star_part_in_chunks():
    """An icosphere (1280 triangles) is star-shaped about its centre; many points go through the
    test in slices (planes x points stays bounded), with the winding numbers' answer."""
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    tri = np.asarray(s.triangles)
    part = SolidPart.build(tri)
    assert part.kind == "star" and len(part.piece_idx) == 1280
    p = np.random.default_rng(9).uniform(-0.06, 0.06, size=(12000, 3))
    assert np.array_equal(part.contains(p), winding_numbers(p, tri) > 0.5)
    r = np.linalg.norm(p, axis=1)
    assert np.array_equal(part.inside_by(p, 1e-3)[r < 0.045], np.ones(np.sum(r < 0.045), bool))
    assert not np.any(part.inside_by(p, 1e-3)[r > 0.05])
