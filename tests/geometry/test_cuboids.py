"""Terraced parts as unions of boxes (dmgplan.geometry.cuboids) against independent computations.

Oracles: the grid definition of the solid (which cells hold material at which heights), the
generalised winding number summed over every triangle, the volume from the triangles, and
python-fcl's own box-against-mesh collision test for the verdicts.
"""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from dmgplan.errors import InputError
from dmgplan.geometry.columns import column_solid, handle_tray
from dmgplan.geometry.crossings import CrossingIndex
from dmgplan.geometry.cuboids import CuboidUnion
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.geometry.shapes import l_plate_with_hole


def _volume(tri):
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)


def _union(tri):
    return CuboidUnion.of(CrossingIndex(tri), _volume(tri))


def _in_union(u: CuboidUnion, pts):
    return np.any(np.all((pts[:, None, :] > u.lo[None]) & (pts[:, None, :] < u.hi[None]), axis=2), axis=1)


def _random_solid(rng):
    """A random terraced solid on a 4 x 3 grid (or None when column_solid refuses the draw)."""
    xs = np.cumsum(rng.uniform(5, 20, 5)) - 40
    ys = np.cumsum(rng.uniform(5, 20, 4)) - 30
    bottom = rng.choice([-6.0, -2.0, 0.0], size=(4, 3))
    top = rng.choice([3.0, 5.0, 9.0], size=(4, 3))
    top[rng.random((4, 3)) < 0.2] = -10.0  # some empty cells
    try:
        return xs, ys, bottom, top, np.asarray(column_solid(xs, ys, bottom, top).triangles)
    except InputError:
        return None


def test_random_terraced_solids_are_their_grid_cells():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(400):
        drawn = None if checked >= 25 else _random_solid(rng)
        if drawn is None:
            continue
        xs, ys, bottom, top, tri = drawn
        u = _union(tri)
        assert u is not None
        # the pieces do not overlap: their volumes add up to the grid's
        cell_vol = np.outer(np.diff(xs), np.diff(ys)) * np.maximum(top - bottom, 0.0)
        assert np.prod(u.hi - u.lo, axis=1).sum() == pytest.approx(cell_vol.sum(), rel=1e-12)
        pts = np.column_stack([rng.uniform(xs[0] - 3, xs[-1] + 3, 4000), rng.uniform(ys[0] - 3, ys[-1] + 3, 4000),
                               rng.uniform(-9, 12, 4000)])
        i = np.searchsorted(xs, pts[:, 0]) - 1
        j = np.searchsorted(ys, pts[:, 1]) - 1
        ok = (i >= 0) & (i < 4) & (j >= 0) & (j < 3)
        want = np.zeros(len(pts), dtype=bool)
        ii, jj = i[ok], j[ok]
        want[ok] = (pts[ok, 2] > bottom[ii, jj]) & (pts[ok, 2] < top[ii, jj])
        assert np.array_equal(_in_union(u, pts), want)
        assert np.array_equal(winding_numbers(pts[:500], tri) > 0.5, want[:500])
        checked += 1
    assert checked >= 20


def test_the_handle_tray_is_a_few_boxes_and_round_walls_are_refused():
    tri = np.asarray(handle_tray().triangles) * 0.001
    u = _union(tri)
    assert u is not None and 10 <= len(u) <= 60
    rng = np.random.default_rng(5)
    pts = rng.uniform([-0.19, -0.13, -0.01], [0.19, 0.13, 0.02], size=(3000, 3))
    assert np.array_equal(_in_union(u, pts), winding_numbers(pts, tri) > 0.5)
    # a round hole has walls in no coordinate plane: no decomposition
    plate = np.asarray(l_plate_with_hole(length=300.0, width=120.0, thickness=5.0, hole_radius=40.0).triangles)
    assert _union(plate * 0.001) is None
    # a sloping face: not terraced
    wedge = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 1.0]]])
    assert CuboidUnion.of(CrossingIndex(np.concatenate([wedge, wedge[:, ::-1]])), 0.0) is None


def _random_boxes(rng, n):
    """Gripper-sized oriented boxes around the handle tray's ends, rims, slots and feet."""
    c = rng.uniform([-0.19, -0.13, -0.02], [0.19, 0.13, 0.03], size=(n, 3))
    c[: n // 2, 0] = rng.choice([-1, 1], n // 2) * rng.uniform(0.12, 0.19, n // 2)  # the handles
    h = rng.uniform([0.002, 0.002, 0.001], [0.03, 0.02, 0.01], size=(n, 3))
    q = rng.normal(size=(n, 4))
    q[: n // 4, 1:3] = 0.0  # a quarter turned about z only (walls parallel to box faces)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], axis=1)
    return c, R, h


def test_verdicts_agree_with_fcl():
    tri = np.asarray(handle_tray().triangles) * 0.001
    u = _union(tri)
    model = fcl.BVHModel()
    model.beginModel(3 * len(tri), len(tri))
    model.addSubModel(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3).astype(np.int32))
    model.endModel()
    tray = fcl.CollisionObject(model, fcl.Transform())
    rng = np.random.default_rng(11)
    c, R, h = _random_boxes(rng, 3000)
    apart, crossing = u.verdicts(c.T, R.transpose(1, 2, 0), h.T, 1e-9)
    assert not np.any(apart & crossing)
    assert apart.sum() > 300 and crossing.sum() > 300
    for k in np.flatnonzero(apart | crossing):
        box = fcl.CollisionObject(fcl.Box(*(2 * h[k])), fcl.Transform(R[k], c[k]))
        hit = fcl.collide(box, tray, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
        assert hit == bool(crossing[k]), (k, c[k], h[k])
