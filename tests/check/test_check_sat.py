"""The checker's separating-axis kernel agrees with FCL on random poses outside its margin, and
its winding number and distances with hand-derived cases."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dmgplan.check import sat

BAND = 4e-6
"""Cases whose FCL verdict changes when the boxes grow or shrink by this much are inside the
margin band, where the two kernels may differ."""


def _fcl_box(center, size, R):
    return fcl.CollisionObject(fcl.Box(*map(float, size)), fcl.Transform(R, center))


def _fcl_hit(a, b) -> bool:
    return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


def _random_boxes(rng, n):
    c = rng.uniform(-0.03, 0.03, (n, 3))
    s = rng.uniform(0.005, 0.04, (n, 3))
    R = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    return c, s, R


def test_boxes_agree_with_fcl_outside_the_margin():
    rng = np.random.default_rng(3)
    n = 1500
    ca, sa, Ra = _random_boxes(rng, n)
    cb, sb, Rb = _random_boxes(rng, n)
    mine = sat.boxes_overlap(ca, Ra, sa / 2, cb, Rb, sb / 2)
    agree = decided = 0
    for i in range(n):
        grown = _fcl_hit(_fcl_box(ca[i], sa[i] + 2 * BAND, Ra[i]), _fcl_box(cb[i], sb[i] + 2 * BAND, Rb[i]))
        shrunk = _fcl_hit(_fcl_box(ca[i], sa[i] - 2 * BAND, Ra[i]), _fcl_box(cb[i], sb[i] - 2 * BAND, Rb[i]))
        if grown != shrunk:
            continue
        decided += 1
        agree += bool(mine[i]) == grown
    assert decided > 0.95 * n and 0.2 < mine.mean() < 0.8
    assert agree == decided


def test_box_triangle_agrees_with_fcl_outside_the_margin():
    rng = np.random.default_rng(5)
    n = 1500
    c, s, R = _random_boxes(rng, n)
    tri = rng.uniform(-0.04, 0.04, (n, 3, 3))
    mine = sat.box_triangle_overlap(c, R, s / 2, tri)
    agree = decided = 0
    for i in range(n):
        m = fcl.BVHModel()
        m.beginModel(3, 1)
        m.addSubModel(tri[i], np.array([[0, 1, 2]], dtype=np.int32))
        m.endModel()
        t = fcl.CollisionObject(m, fcl.Transform())
        grown = _fcl_hit(_fcl_box(c[i], s[i] + 2 * BAND, R[i]), t)
        shrunk = _fcl_hit(_fcl_box(c[i], s[i] - 2 * BAND, R[i]), t)
        if grown != shrunk:
            continue
        decided += 1
        agree += bool(mine[i]) == grown
    assert decided > 0.95 * n and 0.2 < mine.mean() < 0.8
    assert agree == decided


def test_margin_counts_a_touch_and_a_near_miss_by_hand():
    """Two unit-axis boxes 10 mm wide, centres 10 mm apart: touching is a collision; a 0.4 um gap
    is inside the 0.5 um margin; a 0.6 um gap is free."""
    eye = np.eye(3)[None]
    h = np.full((1, 3), 0.005)
    for gap, hit in ((0.0, True), (0.4e-6, True), (0.6e-6, False), (-1e-3, True)):
        cb = np.array([[0.01 + gap, 0.0, 0.0]])
        assert bool(sat.boxes_overlap(np.zeros((1, 3)), eye, h, cb, eye, h)[0]) is hit
        tri = np.array([[[0.005 + gap, -1, -1], [0.005 + gap, 1, -1], [0.005 + gap, 0, 1]]])
        assert bool(sat.box_triangle_overlap(np.zeros((1, 3)), eye, h, tri)[0]) is hit


def test_winding_number_and_distance_of_a_cube():
    """The unit cube's 12 outward triangles: winding 1 inside, 0 outside; the distance from
    (2, 0.5, 0.5) is 1 and from the centre 0.5."""
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    T = v[np.array(faces)]
    w = sat.winding_number([[0.5, 0.5, 0.5], [2.0, 0.5, 0.5], [0.5, -0.1, 0.5]], T)
    assert np.allclose(np.abs(w), [1.0, 0.0, 0.0], atol=1e-9)
    d = sat.point_triangle_distance([[2.0, 0.5, 0.5], [0.5, 0.5, 0.5], [2.0, 2.0, 0.5]], T)
    assert d == pytest.approx([1.0, 0.5, np.sqrt(2.0)])
