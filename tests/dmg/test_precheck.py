"""The collision pre-check (dmgplan.dmg.precheck) against brute-force FCL on random poses.

A verdict of the pre-check must be FCL's: "free" only where FCL finds no contact, "collides" only
where it finds one. The brute force here is python-fcl on every pose with a full transform of the
gripper's box mesh, independent of the pre-check's geometry (hulls, pieces, witnesses).
"""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
import trimesh
from support import TRAYS

from dmgplan.dmg.build import feasibility, probe_collisions
from dmgplan.dmg.collision import TOUCH_TOL, GripperGeometry, bvh_model, tray_object
from dmgplan.dmg.precheck import FREE, HIT, UNKNOWN, PoseCheck
from dmgplan.dmg.surface import ContactSampling, sample_contacts, smooth_regions
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.geometry.solids import SolidPart
from dmgplan.model.tray import Tray


def _brute_force(gripper, points, normals, widths, thetas, target) -> np.ndarray:
    """FCL on every pose: the gripper's boxes (grown by TOUCH_TOL) as one mesh made by trimesh, placed
    by a full transform."""
    out = np.zeros(len(points), dtype=bool)
    R = gripper_rotation(normals, thetas)
    meshes = {}
    for i in range(len(points)):
        w = round(float(widths[i]), 6)
        if w not in meshes:
            m = trimesh.util.concatenate([trimesh.creation.box(extents=s + 2 * TOUCH_TOL, transform=_shift(c))
                                          for _, c, s in gripper.boxes_at(w)])
            meshes[w] = bvh_model(m.vertices, m.faces)
        o = fcl.CollisionObject(meshes[w], fcl.Transform(R[i], points[i]))
        out[i] = fcl.collide(o, target, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
    return out


def _shift(c) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = c
    return T


def _poses(points, normals, widths, n, seed, solid, gripper):
    """Random poses about given contacts: lifted 0-1 mm off the surface, the normal tilted by about
    1 degree, random angles, widths plus 0-2 mm in 0.1 mm steps; poses whose palm probes are in the
    material are dropped (the pre-check runs after them in the builder)."""
    rng = np.random.default_rng(seed)
    i = rng.integers(0, len(points), 3 * n)
    nrm = normals[i] + rng.normal(scale=0.02, size=(len(i), 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    p = points[i] + rng.uniform(0, 0.001, len(i))[:, None] * normals[i]
    w = widths[i] + rng.integers(0, 21, len(i)) * 1e-4
    th = rng.uniform(0, 2 * np.pi, len(i))
    keep = ~probe_collisions(solid, gripper, p, gripper_rotation(nrm, th), w)
    return p[keep][:n], nrm[keep][:n], w[keep][:n], th[keep][:n]


def _check(gripper, parts, target, poses):
    p, nrm, w, th = poses
    v = PoseCheck(gripper, parts).classify(p, gripper_rotation(nrm, th), w)
    fcl_hit = _brute_force(gripper, p, nrm, w, th, target)
    assert not np.any(fcl_hit[v == FREE]), "a pose called free collides"
    assert np.all(fcl_hit[v == HIT]), "a pose called colliding is free"
    # both verdicts occur, on both kinds of pose, and most poses are decided
    assert np.sum(v == FREE) > len(p) / 20 and np.sum(v == HIT) > len(p) / 20
    assert np.mean(v == UNKNOWN) < 0.25
    return v, fcl_hit


def _contacts(tray, step=0.01):
    mesh, g = tray.mesh, tray.config.gripper
    regions = smooth_regions(mesh.mesh, math.radians(10))
    return sample_contacts(mesh.mesh, regions, ContactSampling(step, g.max_opening - 2 * g.clearance, g.reach(), up=tray.up))


@pytest.fixture(scope="module")
def walled():
    return Tray.load("pybullet_tray")


def test_walled_tray_random_poses(walled):
    mesh, g = walled.mesh, walled.config.gripper
    s = _contacts(walled)
    _check(g, mesh.solids(), tray_object(mesh), _poses(s.points, s.normals, s.widths, 3000, 1, mesh.contains, g))


def test_paper_tray_random_poses(tray):
    mesh, g = tray.mesh, tray.config.gripper
    s = _contacts(tray)
    _check(g, mesh.solids(), tray_object(mesh), _poses(s.points, s.normals, s.widths, 2000, 3, mesh.contains, g))


def test_handle_tray_random_poses():
    """Slots, a rim and feet: the part is a union of boxes, whose verdicts decide most poses."""
    handle = Tray.load(str(TRAYS / "handle_tray.yaml"))
    mesh, g = handle.mesh, handle.config.gripper
    assert mesh.solids()[0].cuboids is not None
    s = _contacts(handle, step=0.005)
    v, _ = _check(g, mesh.solids(), tray_object(mesh), _poses(s.points, s.normals, s.widths, 3000, 5, mesh.contains, g))
    assert np.mean(v == UNKNOWN) < 0.05


def test_a_twisted_wall_alone(tray):
    """One wall whose quads fold (not convex), built here: its own surface as the FCL target, pinched
    across its 10 mm near its top edge."""
    rng = np.random.default_rng(4)
    c = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], float)
    v = (c - 0.5) * [0.3, 0.01, 0.1] + rng.normal(scale=0.0008, size=(8, 3))
    faces = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                      [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])
    tri = v[faces]
    o = v.mean(axis=0)
    vol = np.einsum("ij,ij->i", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), tri[:, 0] - o)
    tri[vol < 0] = tri[vol < 0][:, [0, 2, 1]]
    part = SolidPart.build(tri)
    assert part.kind == "star"
    target = fcl.CollisionObject(bvh_model(tri.reshape(-1, 3), np.arange(36).reshape(-1, 3)), fcl.Transform())
    # contacts on the -y face, 0-35 mm below the top, pinching across the wall (up to the +y face)
    n = 4000
    p = np.c_[rng.uniform(-0.14, 0.14, n), np.full(n, -0.008), rng.uniform(0.015, 0.05, n)]
    nrm = np.tile([0.0, -1.0, 0.0], (n, 1))
    _check(tray.config.gripper, [part], target, _poses(p, nrm, np.full(n, 0.014), 2000, 5, part.contains,
                                                       tray.config.gripper))


def test_known_verdicts_give_fcl_verdicts(walled):
    """poses_collide with the pre-check's verdicts equals poses_collide without them, fan path included."""
    mesh, g = walled.mesh, walled.config.gripper
    s = _contacts(walled)
    sel = np.arange(0, len(s.points), 7)
    K = 36
    geom = GripperGeometry(g, K)
    i = np.repeat(sel, K)
    k = np.tile(np.arange(K), len(sel))
    target = tray_object(mesh)
    known = PoseCheck(g, mesh.solids()).classify(s.points[i], gripper_rotation(s.normals[i], geom.thetas[k]), s.widths[i])
    with_known = geom.poses_collide(s.points[i], s.normals[i], s.widths[i], k, target, known=known)
    plain = GripperGeometry(g, K).poses_collide(s.points[i], s.normals[i], s.widths[i], k, target)
    assert np.array_equal(with_known, plain)
    assert np.sum(known == FREE) > 100 and np.sum(known == HIT) > 100


def test_feasibility_with_and_without_precheck(walled):
    mesh, g = walled.mesh, walled.config.gripper
    s = _contacts(walled)
    sel = np.arange(0, len(s.points), 5)
    p, n, w = s.points[sel], s.normals[sel], s.widths[sel]
    target = tray_object(mesh)
    a, sa = feasibility(GripperGeometry(g, 24), target, p, n, w, mesh.contains)
    b, sb = feasibility(GripperGeometry(g, 24), target, p, n, w, mesh.contains, precheck=PoseCheck(g, mesh.solids()))
    assert np.array_equal(a, b)
    assert sa["fcl_checks"] == sb["fcl_checks"] + sb["precheck_free"] + sb["precheck_hit"]
    assert sb["fcl_checks"] < sa["fcl_checks"] / 4


def test_probe_hits_are_inside_the_material(walled):
    """The probes' inside test (star pieces) against winding numbers at the probe points."""
    from dmgplan.dmg.build import palm_probes
    from dmgplan.geometry.kernels import winding_numbers

    mesh, g = walled.mesh, walled.config.gripper
    s = _contacts(walled)
    rng = np.random.default_rng(7)
    i = rng.integers(0, len(s.points), 2000)
    p, nrm, w, th = s.points[i], s.normals[i], s.widths[i], rng.uniform(0, 2 * np.pi, len(i))
    R = gripper_rotation(nrm, th)
    hit = probe_collisions(mesh.contains, g, p, R, w)
    world = p[None] + np.einsum("nij,knj->kni", R, palm_probes(g, w))
    wn = np.stack([winding_numbers(x, mesh.triangles) for x in world])  # parts overlap: w counts them
    assert np.array_equal(hit, np.any(wn > 0.5, axis=0))
    assert 50 < hit.sum() < 1950


def test_row_groups_are_numpy_unique_rows():
    from dmgplan.dmg.collision import _row_groups

    rng = np.random.default_rng(8)
    keys = np.c_[np.repeat(np.round(rng.normal(size=(6, 3)), 9), 70, axis=0), rng.integers(0, 9, 420) / 1e6]
    keys[::50, 0] = 0.0
    keys[1::50, 0] = -0.0  # equal as floats: one group, as in np.unique
    rng.shuffle(keys)
    u, inv = np.unique(keys, axis=0, return_inverse=True)
    u2, inv2 = _row_groups(keys)
    assert np.array_equal(u, u2) and np.array_equal(inv.reshape(-1), inv2)
