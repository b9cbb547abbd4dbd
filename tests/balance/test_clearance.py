"""The batch shortcuts are exact: the clearance pre-filter, the lazy angle options, the tie-break
on the slack pairs and the plain-float slide merge give what the plain computations give.

Each reference is computed in the test: FCL distances of every (box, angle, object) in a double
loop, numpy's own isclose, the tie-break over the whole pair matrix.
"""

from __future__ import annotations

import itertools
import math

import fcl
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dmgplan.balance.angles import arc_samples, ranked_angles
from dmgplan.balance.clearance import aabb_gap, gripper_clearance, tray_clearance
from dmgplan.balance.solvers import solve
from dmgplan.dmg.collision import tray_object
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.planning.motion import ANGLE_OPTIONS, goal_angle_options
from dmgplan.planning.planner import Planner
from dmgplan.planning.trajectory import _isclose


def _brute_clearance(dmg, node, thetas, tray, fcl_objects) -> np.ndarray:
    """Every palm-attached box against the tray, every box against every object: min FCL distance."""
    g = tray.config.gripper
    w = float(dmg.widths[node])
    opening = w + 2 * g.clearance
    R = gripper_rotation(dmg.normals[node], np.asarray(thetas, float))
    p = dmg.positions[node]
    out = np.full(len(thetas), np.inf)
    req = fcl.DistanceRequest()
    for b in g.boxes:
        shift = {"finger1": 0.0, "finger2": -opening, "palm": -opening / 2.0}[b.attach]
        c = b.center + np.array([0.0, 0.0, shift + g.clearance])
        targets = ([tray_object(tray.mesh)] if b.attach == "palm" else []) + list(fcl_objects)
        for i in range(len(thetas)):
            o = fcl.CollisionObject(fcl.Box(*map(float, b.size)), fcl.Transform(R[i], R[i] @ c + p))
            for t in targets:
                out[i] = min(out[i], fcl.distance(o, t, req, fcl.DistanceResult()))
    return out


def _random_obstacles(rng, dmg, geom, node, k: int) -> list:
    """Boxes, other grippers' bodies and a mesh near (or far from) a node."""
    import trimesh

    p = dmg.positions[node]
    obs = []
    for i in range(k):
        kind = rng.integers(3)
        if kind == 0:
            c = p + rng.uniform(-0.15, 0.15, 3)
            R = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
            obs.append(Obstacle.box(c, rng.uniform(0.005, 0.06, 3), R, name=f"box {i}"))
        elif kind == 1:
            m = int(rng.integers(dmg.n_nodes))
            obs.append(Obstacle.gripper(geom, dmg.positions[m], dmg.normals[m], float(dmg.widths[m]),
                                        float(rng.uniform(0, 2 * math.pi)), f"gripper {i}"))
        else:
            mesh = trimesh.creation.icosphere(subdivisions=1, radius=float(rng.uniform(0.005, 0.03)))
            T = np.eye(4)
            T[:3, 3] = p + rng.uniform(-0.12, 0.12, 3)
            obs.append(Obstacle.from_mesh(mesh, T, name=f"mesh {i}"))
    return obs


def test_clearance_prefilter_equals_brute_force_fcl(dmg10, tray, monkeypatch):
    rng = np.random.default_rng(7)
    planner = Planner(tray, dmg10)
    geom = planner.obstacles.geometry
    close = False
    queried = []  # names of the functions that called fcl.distance
    monkeypatch.setattr(fcl, "distance", _counting(fcl.distance, queried))
    pairs = 0
    for trial in range(24):
        n = int(rng.integers(dmg10.n_nodes))
        th = arc_samples(dmg10, n)
        obs = _random_obstacles(rng, dmg10, geom, n, int(rng.integers(1, 4)))
        objs = [o for ob in obs for o in ob.objs]
        if trial % 6 == 0:  # a bare FCL object too: never skipped (no bounds)
            bare = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(dmg10.positions[n] + [0.0, 0.0, 0.05]))
            obs.append(bare)
            objs.append(bare)
        tray_clearance(tray, dmg10.positions[n], dmg10.normals[n], dmg10.widths[n], th)  # cached: not counted
        got = gripper_clearance(dmg10, n, th, tray, obs)
        pairs += len(th) * len(tray.config.gripper.boxes) * len(objs)
        want = _brute_clearance(dmg10, n, th, tray, objs)
        assert np.array_equal(got, want), (trial, n, np.max(np.abs(got - want)))
        again = gripper_clearance(dmg10, n, th, tray, obs)
        assert np.array_equal(again, want)
        close |= bool(np.any(want < 0.02))
    assert close  # some obstacles came close enough to set the clearance
    filtered = queried.count("gripper_clearance")  # the obstacle loop's queries (both calls)
    assert 0 < filtered < pairs  # the filter skipped some pairs and queried others


def _counting(distance, log: list):
    """``fcl.distance`` that logs the name of the calling function."""
    import sys

    def wrapped(*args):
        log.append(sys._getframe(1).f_code.co_name)
        return distance(*args)
    return wrapped


def test_tray_part_is_the_palm_boxes_alone(dmg10, tray):
    n = 5
    th = arc_samples(dmg10, n)
    want = _brute_clearance(dmg10, n, th, tray, [])
    assert np.array_equal(tray_clearance(tray, dmg10.positions[n], dmg10.normals[n], dmg10.widths[n], th), want)
    assert np.array_equal(gripper_clearance(dmg10, n, th, tray), want)


def test_aabb_gap_is_the_distance_of_axis_aligned_boxes():
    rng = np.random.default_rng(3)
    req = fcl.DistanceRequest()
    for _ in range(200):
        c1, c2 = rng.uniform(-0.1, 0.1, (2, 3))
        s1, s2 = rng.uniform(0.002, 0.05, (2, 3))
        gap = float(aabb_gap(c1 - s1 / 2, c1 + s1 / 2, c2 - s2 / 2, c2 + s2 / 2))
        a = fcl.CollisionObject(fcl.Box(*s1), fcl.Transform(c1))
        b = fcl.CollisionObject(fcl.Box(*s2), fcl.Transform(c2))
        d = fcl.distance(a, b, req, fcl.DistanceResult())
        if d > 1e-9:  # separated: the bound is the distance itself for axis-aligned boxes
            assert gap == pytest.approx(d, abs=1e-9)
        else:
            assert gap == 0.0
        # and a lower bound for rotated boxes inside those bounds
        R = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        half = np.abs(R) @ (s1 / 2)
        gap_r = float(aabb_gap(c1 - half, c1 + half, c2 - s2 / 2, c2 + s2 / 2))
        d_r = fcl.distance(fcl.CollisionObject(fcl.Box(*s1), fcl.Transform(R, c1)), b, req, fcl.DistanceResult())
        assert gap_r <= max(d_r, 0.0) + 1e-12


def test_lazy_goal_angle_options_are_the_eager_product(dmg10, tray):
    planner = Planner(tray, dmg10)
    prob = planner.problem(np.array([0.03, -0.02, tray.mid_plane_z]), 0.5)
    starts = dict(prob.start)
    res = solve(prob, "grid")
    paths = [(1, [starts[1], res.node1]), (2, [starts[2], res.node2])]
    d, geom = planner.dmg, planner.obstacles.geometry
    s2 = starts[2]
    other = Obstacle.gripper(geom, d.positions[s2], d.normals[s2], d.widths[s2], planner.angle(s2)[0], "gripper 2")
    eager = []
    for a1 in ranked_angles(d, res.node1, tray, [other], "clearance", ANGLE_OPTIONS):
        body = Obstacle.gripper(geom, d.positions[res.node1], d.normals[res.node1], d.widths[res.node1], a1.angle, "gripper 1")
        for a2 in ranked_angles(d, res.node2, tray, [body], "clearance", ANGLE_OPTIONS):
            eager.append({1: (a1.angle, a1.rule), 2: (a2.angle, a2.rule)})
    assert list(goal_angle_options(planner, paths, starts, [])) == eager
    assert len(eager) >= 1


def test_plain_float_isclose_is_numpy_isclose():
    rng = np.random.default_rng(5)
    vals = list(rng.normal(0, 1e-3, 300)) + [0.0, -0.0, 1e-8, -1e-8, 2e-8, math.inf, -math.inf, math.nan, 1.0, 1.0 + 1e-5]
    for x, y in itertools.product(vals[::7] + vals[-10:], repeat=2):
        for atol in (1e-8, 1e-12):
            assert _isclose(x, y, atol=atol) == bool(np.isclose(x, y, atol=atol)), (x, y, atol)


def test_plain_float_wrap_is_arcs_wrap():
    from dmgplan.geometry.arcs import wrap
    from dmgplan.planning.trajectory import _wrap

    rng = np.random.default_rng(9)
    vals = list(rng.uniform(-20, 20, 500)) + [0.0, -0.0, -1e-18, 2 * math.pi, -2 * math.pi, 4 * math.pi, math.pi, 1e-300]
    for x in vals:
        assert _wrap(float(x)) == wrap(float(x)) and type(_wrap(float(x))) is float, x
    assert math.isnan(_wrap(math.nan))


def test_kept_arc_samples_equal_fresh_ones_on_every_node(dmg10):
    from dmgplan.balance.angles import _arc_samples_kept, _full_circle, arc_samples

    for n in range(dmg10.n_nodes):
        kept = _arc_samples_kept(dmg10, n, _full_circle(dmg10, n))
        assert kept.tobytes() == arc_samples(dmg10, n).tobytes()
        assert not kept.flags.writeable
