"""Obstacles on a built DMG (dmgplan.dmg.obstacles, .samples, .overlay), checked with this file's own OBB-OBB SAT.

Independent check: for every edge the slide is sampled here (both ends and at most ``slide_step``
apart, as the docs define the slide), the YuMi boxes are placed by hand (gripper frame for the
plate's top face: x = (cos t, sin t, 0), y = (-sin t, cos t, 0), z = +z; box numbers from
yumi.yaml, checked against the loaded model), and each box is tested against the obstacle box with
the 15-axis separating-axis theorem. No FCL, no dmgplan frames or broadphase.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial.transform import Rotation

from dmgplan.core.jsonio import dumps
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.overlay import DEFAULT_FACTOR, ObstacleSet
from dmgplan.dmg.search import PathSearch
from dmgplan.errors import InputError
from dmgplan.model.tray import Tray

CLEAR, WIDTH = 1e-4, 0.005
BOXES = [  # (centre, size) in the gripper frame for the 5 mm pinch
    ((0.015, 0.0, 0.004 + CLEAR), (0.040, 0.020, 0.008)),
    ((0.015, 0.0, -(WIDTH + CLEAR) - 0.004), (0.040, 0.020, 0.008)),
    ((0.050, 0.0, -WIDTH / 2), (0.030, 0.060, 0.070)),
    ((0.095, 0.0, -WIDTH / 2), (0.060, 0.050, 0.050)),
]
SAT_TOL = 1e-7  # (m) |margin| below this = exactly touching: such edges are left out of the comparison


# ---------------------------------------------------------------------- the independent check
def obb_margin(ca, Ra, ha, cb, Rb, hb):
    """Separating-axis margin of oriented boxes, vectorised over the leading axis.

    ca, cb (N, 3) centres; Ra, Rb (N, 3, 3) rotations (columns = box axes); ha, hb (N, 3) half
    extents. Returns (N,): the largest over the 15 candidate axes of (|T.L| - rA - rB) / |L|;
    > 0 means a separating axis exists (no overlap), <= 0 overlap.
    """
    T = cb - ca
    axes = [Ra[:, :, i] for i in range(3)] + [Rb[:, :, j] for j in range(3)]
    axes += [np.cross(Ra[:, :, i], Rb[:, :, j]) for i in range(3) for j in range(3)]
    best = np.full(len(T), -np.inf)
    for L in axes:
        norm = np.linalg.norm(L, axis=1)
        ok = norm > 1e-9  # parallel edges: the cross axis is degenerate, face axes cover it
        Ln = L / np.where(ok, norm, 1.0)[:, None]
        ra = np.sum(ha * np.abs(np.einsum("nij,ni->nj", Ra, Ln)), axis=1)
        rb = np.sum(hb * np.abs(np.einsum("nij,ni->nj", Rb, Ln)), axis=1)
        sep = np.abs(np.sum(T * Ln, axis=1)) - ra - rb
        best = np.where(ok, np.maximum(best, sep), best)
    return best


def slide_poses(dmg, slide_step):
    """Sample points and rotations of every edge's slide: (edge id (S,), points (S, 3), R (S, 3, 3))."""
    u, v = dmg.edges[:, 0], dmg.edges[:, 1]
    d = np.linalg.norm(dmg.positions[v] - dmg.positions[u], axis=1)
    n = np.ceil(d / slide_step - 1e-9).astype(int) + 1
    eid = np.repeat(np.arange(dmg.n_edges), n)
    s = np.concatenate([np.linspace(0, 1, m) for m in n])
    p = dmg.positions[u[eid]] + s[:, None] * (dmg.positions[v[eid]] - dmg.positions[u[eid]])
    t = dmg.edge_angles[eid]
    c, sn = np.cos(t), np.sin(t)
    z = np.zeros_like(t)
    R = np.stack([np.stack([c, sn, z], 1), np.stack([-sn, c, z], 1), np.stack([z, z, z + 1], 1)], axis=2)
    return eid, p, R


def edges_hit_by(dmg, slide_step, obstacle_boxes, gripper_boxes=BOXES):
    """Edges whose slide has a sample where a gripper box overlaps one of the obstacle boxes.

    obstacle_boxes: list of (centre (3,), rotation (3, 3), size (3,)) in the tray frame.
    Returns (hit edge ids, ambiguous edge ids) as sets.
    """
    eid, p, R = slide_poses(dmg, slide_step)
    S = len(p)
    margin = np.full(S, np.inf)
    for c, size in gripper_boxes:
        cw = p + np.einsum("nij,j->ni", R, np.asarray(c))
        hg = np.broadcast_to(np.asarray(size) / 2, (S, 3))
        for oc, oR, osize in obstacle_boxes:
            m = obb_margin(cw, R, hg, np.broadcast_to(np.asarray(oc, float), (S, 3)),
                           np.broadcast_to(np.asarray(oR, float), (S, 3, 3)), np.broadcast_to(np.asarray(osize) / 2, (S, 3)))
            margin = np.minimum(margin, m)
    hit = np.zeros(dmg.n_edges, bool)
    np.logical_or.at(hit, eid, margin < 0)
    # an edge is ambiguous when its decision rests on a touching sample
    clear_hit = np.zeros(dmg.n_edges, bool)
    np.logical_or.at(clear_hit, eid, margin < -SAT_TOL)
    near = np.zeros(dmg.n_edges, bool)
    np.logical_or.at(near, eid, np.abs(margin) < SAT_TOL)
    amb = near & ~clear_hit
    return set(np.flatnonzero(hit & ~amb).tolist()), set(np.flatnonzero(amb).tolist())


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def base(dmg10):
    return dmg10


@pytest.fixture
def dmg(base):
    return base


@pytest.fixture(scope="module")
def slide_step(base):
    return base.meta["resolution"]["slide_step_m"]


def test_hand_boxes_match_the_model(tray, slide_step):
    got = tray.config.gripper.boxes_at(WIDTH)
    for (_, c, s), (hc, hs) in zip(got, BOXES):
        assert np.allclose(c, hc, atol=1e-12) and np.allclose(s, hs, atol=1e-12)
    assert slide_step == pytest.approx(0.0025)


def test_sat_by_hand():
    eye = np.eye(3)[None]
    h = np.array([[0.5, 0.5, 0.5]])
    # unit cubes 1.5 apart along x: 0.5 gap; 0.9 apart: overlap by 0.1
    assert obb_margin(np.zeros((1, 3)), eye, h, np.array([[1.5, 0, 0]]), eye, h)[0] == pytest.approx(0.5)
    assert obb_margin(np.zeros((1, 3)), eye, h, np.array([[0.9, 0, 0]]), eye, h)[0] == pytest.approx(-0.1)
    # a cube turned 45 degrees about z reaches sqrt(0.5) along x: at 1.2 the gap is 1.2 - 0.5 - 0.7071
    R = Rotation.from_euler("z", 45, degrees=True).as_matrix()[None]
    assert obb_margin(np.zeros((1, 3)), eye, h, np.array([[1.2, 0, 0]]), R, h)[0] == pytest.approx(1.2 - 0.5 - math.sqrt(0.5))
    # edge-edge case: both turned, separated only along a cross-product axis
    Ra = Rotation.from_euler("x", 45, degrees=True).as_matrix()[None]
    Rb = Rotation.from_euler("y", 45, degrees=True).as_matrix()[None]
    # along z the two cubes reach sqrt(0.5) each; 1.5 apart along z is separated by 1.5 - 1.4142
    assert obb_margin(np.zeros((1, 3)), Ra, h, np.array([[0, 0, 1.5]]), Rb, h)[0] > 0
    assert obb_margin(np.zeros((1, 3)), Ra, h, np.array([[0, 0, 1.3]]), Rb, h)[0] < 0
    # containment is overlap
    assert obb_margin(np.zeros((1, 3)), eye, h * 10, np.zeros((1, 3)), eye, h)[0] < 0


# ---------------------------------------------------------------------- exactly the right edges
OBSTACLES = {
    # a cup-sized box standing on the top face near the left edge
    "on_top_left": ((-0.115, 0.021, 0.020), np.eye(3), (0.021, 0.033, 0.030)),
    # rotated about z by 25 degrees and tilted 10 degrees, straddling the right rim at plate level:
    # hits palms and bodies of grippers pointing out over the rim
    "across_right_rim": ((0.181, -0.031, 0.002), Rotation.from_euler("zx", [25, 10], degrees=True).as_matrix(),
                         (0.023, 0.052, 0.019)),
    # under the plate near the bottom edge: only finger 2 can reach it
    "under_bottom": ((-0.049, -0.081, -0.0042), Rotation.from_euler("z", -15, degrees=True).as_matrix(),
                     (0.031, 0.029, 0.0057)),
}


@pytest.mark.parametrize("key", sorted(OBSTACLES))
def test_box_raises_exactly_the_edges_whose_slide_passes_through_it(dmg, slide_step, key):
    c, R, s = OBSTACLES[key]
    obs = ObstacleSet(dmg, Tray.load("paper_tray").config.gripper)
    h = obs.add(Obstacle.box(c, s, rotation=R, name=key))
    got = set(obs.penalised())
    expected, ambiguous = edges_hit_by(dmg, slide_step, [(c, R, s)])
    assert not ambiguous  # no sample touches the obstacle within 0.1 um
    assert got - ambiguous == expected
    assert 0 < len(expected) < dmg.n_edges
    assert all(v == [key] for v in obs.penalised().values())
    # and the costs say so
    raised = np.flatnonzero(obs.costs != dmg.base_costs)
    assert set(raised.tolist()) == got
    obs.remove(h)
    assert np.array_equal(obs.costs, dmg.base_costs)


def test_under_plate_box_only_hits_finger_two(dmg, slide_step):
    """Sanity of the fixture above: without finger 2 the independent check finds nothing."""
    c, R, s = OBSTACLES["under_bottom"]
    assert edges_hit_by(dmg, slide_step, [(c, R, s)], [b for i, b in enumerate(BOXES) if i != 1])[0] == set()
    assert edges_hit_by(dmg, slide_step, [(c, R, s)])[0]


def test_gripper_obstacle_at_a_node(dmg, slide_step, tray):
    obs = ObstacleSet(dmg, tray.config.gripper)
    # a node in the middle of the left band, gripper at its arc's middle
    node = int(np.argmin(np.linalg.norm(dmg.positions[:, :2] - [-0.131, 0.005], axis=1)))
    theta = float(dmg.arc_start[node])  # a feasible angle (the arc's first sample)
    o = obs.gripper_obstacle(node, theta, "other")
    assert o.kind == "gripper" and len(o.objs) == 4
    obs.add(o)
    got = set(obs.penalised())
    # every edge at the node is penalised: the two grippers would share the contact
    incident = set(np.flatnonzero((dmg.edges == node).any(axis=1)).tolist())
    assert incident and incident <= got
    # only edges near it: both ends within twice the gripper's reach sphere
    r = tray.config.gripper.radius(WIDTH)
    near = np.linalg.norm(dmg.positions[dmg.edges[list(got)]] - dmg.positions[node], axis=2).min(axis=1)
    assert np.all(near <= 2 * r)
    # exactly the independent answer, with the obstacle gripper's 4 boxes placed by hand
    c_, s_ = math.cos(theta), math.sin(theta)
    R = np.array([[c_, -s_, 0], [s_, c_, 0], [0, 0, 1.0]])
    boxes = [(dmg.positions[node] + R @ np.asarray(c), R, size) for c, size in BOXES]
    expected, ambiguous = edges_hit_by(dmg, slide_step, boxes)
    assert got - ambiguous == expected
    assert len(got) < dmg.n_edges / 2


def test_far_obstacle_penalises_nothing(dmg, tray):
    obs = ObstacleSet(dmg, tray.config.gripper)
    obs.add(Obstacle.box((1.0, 1.0, 1.0), (0.1, 0.1, 0.1)))
    # just beyond the farthest reach of a gripper at the right rim (body ends 125 mm out)
    obs.add(Obstacle.box((0.164 + 0.126 + 0.05, 0.0, 0.0), (0.1, 0.1, 0.1)))
    assert obs.penalised() == {}
    assert np.array_equal(obs.costs, dmg.base_costs)


def test_box_covering_the_whole_tray_penalises_every_edge(dmg, slide_step, tray):
    """Solid semantics: a gripper wholly inside a box obstacle touches no face but collides."""
    c, s = (0.014, 0.0, 0.0025), (1.0, 1.0, 1.0)
    obs = ObstacleSet(dmg, tray.config.gripper)
    obs.add(Obstacle.box(c, s))
    assert set(obs.penalised()) == set(range(dmg.n_edges))
    assert edges_hit_by(dmg, slide_step, [(c, np.eye(3), s)])[0] == set(range(dmg.n_edges))


# ---------------------------------------------------------------------- costs
def _scipy_cost(dmg, costs, s, t):
    ok = np.isfinite(costs)
    e = dmg.edges[ok]
    m = coo_matrix((costs[ok], (e[:, 0], e[:, 1])), shape=(dmg.n_nodes,) * 2).tocsr()
    return dijkstra(m, directed=False, indices=s)[t]


def test_add_remove_restores_costs_exactly(dmg, tray):
    before = dmg.base_costs.copy()
    dmg_bytes = dumps(dmg.to_dict())
    path0 = PathSearch(dmg).shortest_path(0, dmg.n_nodes - 1)
    obs = ObstacleSet(dmg, tray.config.gripper, factor=37.5)
    assert np.array_equal(obs.costs, before)
    names = ["on_top_left", "across_right_rim", "under_bottom"]
    handles = [obs.add(Obstacle.box(OBSTACLES[k][0], OBSTACLES[k][2], rotation=OBSTACLES[k][1], name=k)) for k in names]
    # a second box overlapping the first's edges
    handles.append(obs.add(Obstacle.box((-0.118, 0.03, 0.02), (0.03, 0.03, 0.03), name="again")))
    assert not np.array_equal(obs.costs, before)
    assert np.array_equal(dmg.base_costs, before) and dumps(dmg.to_dict()) == dmg_bytes  # the DMG is only read
    both = set(obs._hits[handles[0]][1].tolist()) & set(obs._hits[handles[-1]][1].tolist())
    assert both  # shared edges stay penalised until the last obstacle on them goes
    obs.remove(handles[0])
    assert all(obs.costs[e] == dmg.base_costs[e] * 37.5 for e in both)
    for h in (handles[2], handles[-1], handles[1]):
        obs.remove(h)
    assert np.array_equal(obs.costs, before)  # bit for bit
    assert obs.search.shortest_path(0, dmg.n_nodes - 1) == path0
    # clear() as well
    obs.add(Obstacle.box(*OBSTACLES["on_top_left"][::2]))
    obs.clear()
    assert np.array_equal(obs.costs, before) and obs.obstacles() == []
    with pytest.raises(ValueError, match="read-only"):
        obs.costs[0] = 0.0  # the overlay's costs change only through add and remove
    with pytest.raises(KeyError):
        obs.remove(handles[0])


def test_penalty_factor(dmg, tray):
    c, R, s = OBSTACLES["on_top_left"]
    for factor in (DEFAULT_FACTOR, 3.0, 1.0):
        d = dmg
        obs = ObstacleSet(d, tray.config.gripper, factor=factor)
        obs.add(Obstacle.box(c, s, rotation=R))
        pen = np.array(sorted(obs.penalised()))
        assert len(pen)
        assert np.array_equal(obs.costs[pen], d.base_costs[pen] * factor)
        rest = np.setdiff1d(np.arange(d.n_edges), pen)
        assert np.array_equal(obs.costs[rest], d.base_costs[rest])
    assert DEFAULT_FACTOR == 1000.0
    for bad in (0.5, float("nan"), float("inf")):
        with pytest.raises(InputError):
            ObstacleSet(dmg, tray.config.gripper, factor=bad)


def test_block_and_route_around(dmg, tray):
    c, R, s = OBSTACLES["on_top_left"]
    # a start and a goal on the left band, on either side of the obstacle
    a = int(np.argmin(np.linalg.norm(dmg.positions[:, :2] - [-0.121, -0.035], axis=1)))
    b = int(np.argmin(np.linalg.norm(dmg.positions[:, :2] - [-0.121, 0.075], axis=1)))
    free_path, free_cost = PathSearch(dmg).shortest_path(a, b)
    obs = ObstacleSet(dmg, tray.config.gripper, block=True)
    obs.add(Obstacle.box(c, s, rotation=R))
    pen = set(obs.penalised())
    assert set(dmg.path_edges(free_path).tolist()) & pen  # the free path crosses the obstacle
    assert np.all(np.isinf(obs.costs[list(pen)]))
    path, cost = obs.search.shortest_path(a, b)
    assert not set(dmg.path_edges(path).tolist()) & pen
    assert cost > free_cost
    assert cost == pytest.approx(_scipy_cost(dmg, obs.costs, a, b), rel=1e-12)
    # penalised instead of blocked: the detour is still cheaper than 1000 x a crossing edge
    d2 = dmg
    obs2 = ObstacleSet(d2, tray.config.gripper)
    obs2.add(Obstacle.box(c, s, rotation=R))
    p2, c2 = obs2.search.shortest_path(a, b)
    assert c2 == pytest.approx(_scipy_cost(d2, obs2.costs, a, b), rel=1e-12)
    assert c2 == pytest.approx(cost, rel=1e-12)
    assert obs2.penalised(edges=dmg.path_edges(free_path)) != {}
    assert obs2.penalised(edges=d2.path_edges(p2)) == {}


def test_box_validation():
    with pytest.raises(InputError, match="positive"):
        Obstacle.box((0, 0, 0), (0.1, 0.0, 0.1))
    with pytest.raises(InputError, match="finite"):
        Obstacle.box((0, float("nan"), 0), (0.1, 0.1, 0.1))
    o = Obstacle.box((0.1, 0, 0), (0.02, 0.04, 0.06), name="b")
    assert np.allclose(o.lo, [0.09, -0.02, -0.03]) and np.allclose(o.hi, [0.11, 0.02, 0.03])
    assert o.spec == {"name": "b", "type": "box", "center": [0.1, 0.0, 0.0], "size": [0.02, 0.04, 0.06]}


def test_a_gripper_body_under_another_name_is_the_same_geometry(dmg10):
    """Bodies of one pose share their FCL boxes whatever their names; each is what a body built from
    scratch is (same bounds, spec but its name, a pickled copy under its own name)."""
    import pickle

    import fcl

    from dmgplan.dmg.collision import GripperGeometry

    geom = GripperGeometry(Tray.load().config.gripper, 72)
    n = 7
    args = (dmg10.positions[n], dmg10.normals[n], float(dmg10.widths[n]), 0.4)
    a = Obstacle.gripper(geom, *args, name="gripper 1")
    b = Obstacle.gripper(geom, *args, name="gripper 1 at node 7")
    fresh = Obstacle._gripper(geom, *args, "gripper 1 at node 7")
    assert b.name == "gripper 1 at node 7" and b.spec == fresh.spec and a.spec["name"] == "gripper 1"
    assert all(x is y for x, y in zip(a.objs, b.objs))
    for got in (b, pickle.loads(pickle.dumps(b))):
        assert got.name == fresh.name and got.spec == fresh.spec
        assert np.array_equal(got.lo, fresh.lo) and np.array_equal(got.part_hi, fresh.part_hi)
        probe = fcl.CollisionObject(fcl.Sphere(0.02), fcl.Transform(np.asarray(args[0], float) + [0.0, 0.0, 0.03]))
        req = fcl.DistanceRequest()
        assert [fcl.distance(o, probe, req, fcl.DistanceResult()) for o in got.objs] == \
            [fcl.distance(o, probe, req, fcl.DistanceResult()) for o in fresh.objs]
