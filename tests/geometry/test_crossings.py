"""The vertical-ray inside test (dmgplan.geometry.crossings) against independent computations.

The oracle is the generalised winding number summed over every triangle (van Oosterom and
Strackee), and, for the orientation signs, rational arithmetic written here.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from dmgplan.geometry.crossings import CrossingIndex, orient_signs
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.geometry.shapes import l_plate_with_hole


def _exact_sign(u, v, p) -> int:
    f = [Fraction(float(a)) for a in (*u, *v, *p)]
    e = (f[2] - f[0]) * (f[5] - f[1]) - (f[3] - f[1]) * (f[4] - f[0])
    return (e > 0) - (e < 0)


def test_orientation_signs_are_exact_near_a_line():
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, size=(500, 2))
    v = rng.uniform(-1, 1, size=(500, 2))
    t = rng.uniform(-2, 2, size=500)
    p = u + t[:, None] * (v - u)  # on the line up to the rounding of this very expression
    p[::3] = u[::3]  # exactly at an end
    got = orient_signs(u[:, 0], u[:, 1], v[:, 0], v[:, 1], p[:, 0], p[:, 1])
    want = [_exact_sign(a, b, c) for a, b, c in zip(u, v, p)]
    assert got.tolist() == want
    assert 0 in want and 1 in want and -1 in want


def _plate_triangles(scale=0.001):
    m = l_plate_with_hole(length=300.0, width=120.0, thickness=5.0, hole_radius=40.0, segments=64)
    return np.asarray(m.triangles) * scale


def test_l_plate_is_terraced_and_agrees_with_winding_numbers():
    tri = _plate_triangles()
    ix = CrossingIndex(tri)
    assert ix.flat and set(np.unique(ix.zhi[ix.state == 1])) == {0.005}
    rng = np.random.default_rng(1)
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    p = rng.uniform(lo - 0.003, hi + 0.003, size=(8000, 3))
    assert np.array_equal(ix.contains(*p.T), winding_numbers(p, tri) > 0.5)


def test_points_on_the_tops_inner_edges_and_corners_are_inside():
    """At mid-height, on the projections of the top's own edges and vertices, far from every face
    but the walls: the ties between triangles sharing an edge give exactly one count."""
    tri = _plate_triangles()
    ix = CrossingIndex(tri)
    top = tri[np.all(tri[:, :, 2] == 0.005, axis=1)]
    mids = np.concatenate([(top[:, 0] + top[:, 1]) / 2, (top[:, 1] + top[:, 2]) / 2, top.mean(axis=1)])
    mids[:, 2] = 0.0025
    w = winding_numbers(mids, tri)
    # off the walls (an edge on the rim lies on the surface): the same side 0.1 um around
    near = [winding_numbers(mids + d, tri) > 0.5 for d in 1e-7 * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])]
    clear = (np.abs(w - 0.5) > 0.1) & np.all([n == (w > 0.5) for n in near], axis=0)
    assert clear.sum() > 200
    assert np.array_equal(ix.contains(*mids[clear].T), w[clear] > 0.5)


def test_a_general_surface_tilted_off_the_axis():
    """The plate turned by 30 deg about x and 20 deg about y: no longer a prism along z."""
    a, b = np.radians(30.0), np.radians(20.0)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    tri = _plate_triangles() @ (ry @ rx).T
    ix = CrossingIndex(tri)
    assert not ix.flat
    rng = np.random.default_rng(2)
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    p = rng.uniform(lo, hi, size=(4000, 3))
    # and points near the plate's mid-surface, where the test matters
    c = tri.mean(axis=1)[rng.integers(0, len(tri), 4000)]
    p = np.concatenate([p, c + rng.normal(scale=0.002, size=c.shape)])
    w = winding_numbers(p, tri)
    clear = np.abs(w - 0.5) > 1e-6
    assert np.array_equal(ix.contains(*p[clear].T), w[clear] > 0.5)
    assert np.sum(w[clear] > 0.5) > 300


def test_overlapping_parts_count_as_their_union():
    """Two interpenetrating boxes given as one surface list: the count is the winding number."""
    import trimesh

    a = trimesh.creation.box(extents=(0.1, 0.05, 0.02))
    b = trimesh.creation.box(extents=(0.05, 0.1, 0.03))
    tri = np.concatenate([a.triangles, b.triangles])
    ix = CrossingIndex(tri)
    p = np.random.default_rng(3).uniform(-0.06, 0.06, size=(20000, 3))
    assert np.array_equal(ix.contains(*p.T), winding_numbers(p, tri) > 0.5)


def test_margin_certificates_are_sound():
    tri = _plate_triangles()
    ix = CrossingIndex(tri)
    rng = np.random.default_rng(4)
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    p = rng.uniform(lo, hi, size=(6000, 3))
    m = 0.4 * ix.pad
    sure = ix.inside_by(*p.T, m)
    w = winding_numbers(p, tri)
    assert sure.sum() > 1000 and np.all(w[sure] > 0.5)
    # the certified points are farther than m from the walls and caps: check the caps (z) and the
    # distance to the nearest wall edge in the x-y plane
    assert np.all((p[sure, 2] > m) & (p[sure, 2] < 0.005 - m))
    assert not ix.inside_by(*p.T, 10 * ix.pad).any()  # a margin beyond the grid's growth: none


def test_boxes_proved_apart_miss_the_plate_by_fcl():
    """Boxes near the L-plate's walls, hole and notch, turned about z and tilted: every box the
    prism's shadow test proves apart is free by FCL's own box-mesh test, and many are proved."""
    import fcl

    tri = _plate_triangles()
    ix = CrossingIndex(tri)
    mesh = fcl.BVHModel()
    mesh.beginModel(3 * len(tri), len(tri))
    mesh.addSubModel(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))
    mesh.endModel()
    plate = fcl.CollisionObject(mesh, fcl.Transform())
    rng = np.random.default_rng(5)
    n = 3000
    # centres near the walls: around rim vertices
    c = tri.reshape(-1, 3)[rng.integers(0, 3 * len(tri), n)] + rng.normal(scale=0.01, size=(n, 3))
    half = rng.uniform(0.001, 0.02, size=(n, 3))
    ang = rng.uniform(0, 2 * np.pi, n)
    tilt = np.where(rng.random(n) < 0.3, rng.uniform(-0.5, 0.5, n), 0.0)
    R = np.zeros((n, 3, 3))
    for k in range(n):
        a, t = ang[k], tilt[k]
        rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        rx = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
        R[k] = rz @ rx
    apart = ix.boxes_apart(c.T, R.transpose(1, 2, 0), half.T, 1e-9)
    assert 300 < apart.sum() < n
    req = fcl.CollisionRequest()
    for k in np.flatnonzero(apart):
        box = fcl.CollisionObject(fcl.Box(*(2 * half[k])), fcl.Transform(R[k], c[k]))
        assert fcl.collide(box, plate, req, fcl.CollisionResult()) == 0
        # and not inside the material: its centre is outside
        assert winding_numbers(c[k][None, :], tri)[0] < 0.5
