"""WB Algorithm 1 (dmgplan.planning.ordering): four PATHS alternatives, obstacles, order, null and unreachable paths.

The DMG is the paper tray's at 10 mm / 10 deg (a ring of three rows of nodes along the rim, one
component). Collisions of a path with a box or with the other gripper are checked here
independently of :mod:`dmgplan.dmg.obstacles`: the gripper's boxes are placed along each edge every
millimetre and tested against the obstacle's boxes with a separating-axis test written below (no
FCL, no broadphase of the library).
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from support import boxes_intersect, gripper_boxes

from dmgplan.balance.angles import target_angle
from dmgplan.balance.solvers import solve
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.objects import object_obstacle
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.overlay import ObstacleSet
from dmgplan.dmg.samples import SlideSamples
from dmgplan.dmg.search import PathSearch
from dmgplan.errors import InputError, UnreachableError
from dmgplan.model.objects import box_object
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.ordering import Alternative, find_in_hand_paths, paths
from dmgplan.planning.paths import GripperPath, PathFinder
from dmgplan.planning.planner import Planner

N_COMS = 16


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def dmg10_base(dmg10) -> DMG:
    """The paper tray at 10 mm / 10 deg (conftest)."""
    return dmg10


@pytest.fixture(scope="module")
def samples(dmg10_base, tray) -> SlideSamples:
    return SlideSamples(dmg10_base, tray.config.gripper)


@pytest.fixture
def dmg(dmg10_base) -> DMG:
    """The shared DMG (immutable: obstacle sets keep their own costs)."""
    return dmg10_base


def obstacle_set(dmg, tray, samples, block=False) -> ObstacleSet:
    return ObstacleSet(dmg, tray.config.gripper, block=block, samples=samples)


def node_at(dmg: DMG, x: float, y: float) -> int:
    """The node at contact point (x, y) (m); asserts that there is exactly one."""
    d = np.linalg.norm(dmg.positions[:, :2] - [x, y], axis=1)
    idx = np.flatnonzero(d < 1e-6)
    assert len(idx) == 1, f"expected one node at ({x}, {y}), found {idx.tolist()}"
    return int(idx[0])


def angles_for(dmg, tray, nodes) -> dict:
    """``(gripper, node) -> angle`` for both grippers at every node (the clearance rule)."""
    out = {}
    for n in nodes:
        a = target_angle(dmg, n, tray).angle
        out[(1, n)] = out[(2, n)] = a
    return out


# ---------------------------------------------------------------------------- independent checks
def edge_set(dmg: DMG) -> set[tuple[int, int]]:
    return {(int(u), int(v)) for u, v in dmg.edges} | {(int(v), int(u)) for u, v in dmg.edges}


def assert_walk(dmg: DMG, nodes, start: int, goal: int) -> None:
    """``nodes`` is a walk along DMG edges from ``start`` to ``goal``."""
    assert nodes[0] == start and nodes[-1] == goal
    es = edge_set(dmg)
    for a, b in zip(nodes[:-1], nodes[1:]):
        assert (a, b) in es, f"{a}-{b} is not a DMG edge"


def euclid_length(dmg: DMG, nodes) -> float:
    p = dmg.positions[list(nodes)]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())




def slide_poses(dmg: DMG, u: int, v: int, step: float = 0.001):
    """Contact points, widths and the angle of the slide u -> v, sampled every ``step`` (m)."""
    assert np.allclose(dmg.normals[[u, v]], [0, 0, 1]), "these checks are for the plate's top face"
    theta = float(dmg.edge_angles[dmg.edge_index(u, v)])
    n = max(int(math.ceil(np.linalg.norm(dmg.positions[v] - dmg.positions[u]) / step)), 1) + 1
    s = np.linspace(0.0, 1.0, n)
    pts = dmg.positions[u] + s[:, None] * (dmg.positions[v] - dmg.positions[u])
    wid = dmg.widths[u] + s * (dmg.widths[v] - dmg.widths[u])
    return pts, wid, theta


def _extent(R, h) -> np.ndarray:
    """Half extents of the axis-aligned bounds of an oriented box."""
    return np.abs(R) @ h


def edge_hits(dmg, gripper, u, v, boxes) -> bool:
    """Whether the gripper sliding u -> v sweeps through any of ``boxes`` (centre, rotation, half)."""
    pts, wid, theta = slide_poses(dmg, u, v)
    bext = [_extent(bR, bh) for _, bR, bh in boxes]
    for p, w in zip(pts, wid):
        for gc, gR, gh in gripper_boxes(gripper, p, theta, w):
            gext = _extent(gR, gh)
            for (bc, bR, bh), be in zip(boxes, bext):
                if np.any(np.abs(bc - gc) > gext + be):
                    continue  # bounds apart: no contact
                if boxes_intersect(gc, gR, gh, bc, bR, bh):
                    return True
    return False


def path_hits(dmg, gripper, nodes, boxes) -> list[tuple[int, int]]:
    """Edges of a node path whose slide sweeps through ``boxes``."""
    return [(a, b) for a, b in zip(nodes[:-1], nodes[1:]) if edge_hits(dmg, gripper, a, b, boxes)]


def aabb(center, size):
    return (np.asarray(center, float), np.eye(3), np.asarray(size, float) / 2)


# ---------------------------------------------------------------------------- walks and the best of four
@pytest.fixture(scope="module")
def planned(tray, dmg10_base):
    """Plans for random COMs (fixed seed), with the DMG they were made on."""
    d = dmg10_base
    pl = Planner(tray, d)
    rng = np.random.default_rng(7)
    out = []
    for _ in range(N_COMS):
        com = (rng.uniform(-0.12, 0.15), rng.uniform(-0.09, 0.09))
        out.append(pl.plan(com, float(rng.uniform(0.0, 0.4))))
    return d, out


def balanced_pair(plan) -> tuple[int, int]:
    """The node pair Problem 1 chose: the solver's, or its least-sliding near-tie when reported."""
    tie = plan["solver"].get("tie_break")
    if tie:
        return tuple(tie["nodes"])
    r = plan["solver"]["result"]
    return r["node1"], r["node2"]


def test_paths_are_walks_from_the_starts_to_the_balanced_targets(planned):
    d, plans = planned
    assert len(plans) == N_COMS
    for plan in plans:
        starts = {int(g): v["node"] for g, v in plan["start"].items()}
        targets = {int(g): v["node"] for g, v in plan["targets"].items()}
        # the two targets are the balanced pair, in one of the two assignments
        assert sorted(targets.values()) == sorted(balanced_pair(plan))
        assert sorted(p["gripper"] for p in plan["paths"]) == [1, 2]
        assert [p["gripper"] for p in plan["paths"]] == plan["order"]
        for p in plan["paths"]:
            g = p["gripper"]
            assert_walk(d, p["nodes"], starts[g], targets[g])
            assert p["positions"] == d.positions[p["nodes"]].tolist()
            assert p["length_m"] == pytest.approx(euclid_length(d, p["nodes"]), abs=1e-12)
            assert p["size"] == len(p["nodes"])


def test_best_is_the_cheapest_of_the_four_alternatives(planned):
    d, plans = planned
    for plan in plans:
        alts = plan["alternatives"]
        assert len(alts) == 4
        assert sorted((tuple(a["order"]), a["targets"]["1"]) for a in alts) == sorted(
            (o, t) for o in ((1, 2), (2, 1)) for t in balanced_pair(plan))
        chosen = [a for a in alts if a["order"] == plan["order"]
                  and {k: v for k, v in a["targets"].items()} == {g: plan["targets"][g]["node"] for g in ("1", "2")}]
        assert len(chosen) == 1
        best = chosen[0]
        assert best["feasible"] and best["collision_free"]
        assert best["paths"] == plan["paths"]
        for a in alts:
            if a["feasible"] and a["collision_free"]:
                assert best["total_cost"] <= a["total_cost"] + 1e-12
            # totals are the sums of the paths
            if a["feasible"]:
                assert a["total_cost"] == pytest.approx(sum(p["cost"] for p in a["paths"]), abs=1e-12)
                assert a["total_size"] == sum(len(p["nodes"]) for p in a["paths"])


def _random_case(rng, d, tray):
    """Random start nodes in the regions and solver targets for a random COM."""
    from dmgplan.balance.problem import BalanceProblem

    prob = BalanceProblem.create(d, tray, (rng.uniform(-0.12, 0.15), rng.uniform(-0.09, 0.09)), mass_total=0.6)
    starts = {1: int(rng.choice(prob.candidates[1])), 2: int(rng.choice(prob.candidates[2]))}
    res = solve(prob, "grid")
    return starts, (res.node1, res.node2)


def test_path_costs_are_dijkstra_optimal_with_the_other_gripper_as_obstacle(dmg, tray, samples):
    """PATHS: gripper n plans with m at its start, then m with n at its goal; each path is a
    shortest path (networkx Dijkstra on the same costs) and the obstacles are removed afterwards."""
    obs = obstacle_set(dmg, tray, samples)
    rng = np.random.default_rng(3)
    for _ in range(6):
        starts, (t1, t2) = _random_case(rng, dmg, tray)
        angles = angles_for(dmg, tray, {*starts.values(), t1, t2})
        base = obs.costs.copy()
        pn, pm = paths(PathFinder(obs), 1, starts[1], t1, starts[2], t2, angles)
        assert np.array_equal(obs.costs, base), "PATHS must remove the gripper obstacles it added"
        assert (pn.gripper, pm.gripper) == (1, 2)
        for p, other, pose in ((pn, 2, starts[2]), (pm, 1, t1)):
            h = obs.add(obs.gripper_obstacle(pose, angles[(other, pose)], "check"))
            g = nx.Graph()
            for i, (u, v) in enumerate(dmg.edges):
                if np.isfinite(obs.costs[i]):
                    g.add_edge(int(u), int(v), w=float(obs.costs[i]))
            ref = nx.dijkstra_path_length(g, p.nodes[0], p.nodes[-1], weight="w")
            assert p.cost == pytest.approx(ref, rel=1e-12, abs=1e-15)
            assert p.cost == pytest.approx(float(obs.costs[dmg.path_edges(p.nodes)].sum()) if p.size > 1 else 0.0)
            obs.remove(h)


def test_compare_size_picks_the_smallest_node_count(dmg, tray, samples):
    obs = obstacle_set(dmg, tray, samples)
    rng = np.random.default_rng(11)
    for _ in range(12):
        starts, targets = _random_case(rng, dmg, tray)
        angles = angles_for(dmg, tray, {*starts.values(), *targets})
        best_c, alts_c = find_in_hand_paths(PathFinder(obs), starts, targets, angles, "cost")
        best_s, alts_s = find_in_hand_paths(PathFinder(obs), starts, targets, angles, "size")
        clean = [a for a in alts_s if a.feasible and not a.penalised]
        assert clean, "this random case should have a collision-free alternative"
        assert best_s.total_size == min(a.total_size for a in clean)
        assert best_c.total_cost == pytest.approx(min(a.total_cost for a in clean))
        # same four alternatives whatever the comparison
        assert [(a.order, a.targets, a.total_cost) for a in alts_c] == [(a.order, a.targets, a.total_cost) for a in alts_s]
    with pytest.raises(InputError, match="compare"):
        find_in_hand_paths(PathFinder(obs), starts, targets, angles, "length")


def test_compare_rule_cost_versus_size():
    """The paper reads 'smaller' as path size (node count); dmgplan's default is total cost. Two
    alternatives where the readings disagree: a short path with many nodes and a long one with few."""
    many = Alternative((1, 2), {1: 5, 2: 9}, [GripperPath(1, list(range(12)), 0.10, 0.10), GripperPath(2, [9], 0.0, 0.0)])
    few = Alternative((2, 1), {1: 5, 2: 9}, [GripperPath(2, [9, 8], 0.07, 0.07), GripperPath(1, [0, 3, 5], 0.06, 0.06)])
    bad = Alternative((1, 2), {1: 9, 2: 5}, [], "gripper 1: target node 9 unreachable")
    hit = Alternative((2, 1), {1: 9, 2: 5}, [GripperPath(2, [1], 0.0, 0.0), GripperPath(1, [0], 0.0, 0.0, {3: ["box"]})])
    alts = [bad, hit, many, few]
    assert (many.total_cost, many.total_size) == (pytest.approx(0.10), 13)
    assert (few.total_cost, few.total_size) == (pytest.approx(0.13), 5)
    assert min(alts, key=lambda a: a.key("cost")) is many
    assert min(alts, key=lambda a: a.key("size")) is few
    # infeasible last, penalised after every collision-free one, whatever the reading
    for c in ("cost", "size"):
        assert sorted(alts, key=lambda a: a.key(c))[2:] == [hit, bad]


def test_null_paths_are_legal(dmg, tray, samples):
    obs = obstacle_set(dmg, tray, samples)
    a, b = node_at(dmg, -0.131, 0.005), node_at(dmg, 0.159, 0.005)
    angles = angles_for(dmg, tray, (a, b))
    best, alts = find_in_hand_paths(PathFinder(obs), {1: a, 2: b}, (a, b), angles)
    assert best.feasible and not best.penalised
    assert best.targets == {1: a, 2: b}
    assert [p.nodes for p in best.paths] in ([[a], [b]], [[b], [a]])
    assert best.total_cost == 0.0 and best.total_length == 0.0
    # one null path, one real one
    c = node_at(dmg, 0.159, 0.055)
    angles = angles_for(dmg, tray, (a, b, c))
    best, _ = find_in_hand_paths(PathFinder(obs), {1: a, 2: b}, (a, c), angles)
    by_g = {p.gripper: p for p in best.paths}
    assert by_g[1].nodes == [a] and by_g[1].cost == 0.0
    assert_walk(dmg, by_g[2].nodes, b, c)
    assert by_g[2].length == pytest.approx(0.05)


# ---------------------------------------------------------------------------- obstacles
# On the bottom long edge the DMG has three rows of nodes (y = -0.095, -0.085, -0.075). A gripper
# pointing out over the edge covers, with its finger, from 5 mm inside its contact to the rim, so a
# low box just inside the inner row is hit only by slides along the inner row.
ROW_IN = -0.075
LOW_BOX = ([-0.010, -0.070, 0.0085], [0.020, 0.008, 0.007])  # x -0.02..0, y -0.074..-0.066, z 5..12 mm


def test_routes_around_a_box_on_the_tray(dmg, tray, samples):
    s, t = node_at(dmg, -0.061, ROW_IN), node_at(dmg, 0.059, ROW_IN)
    gripper = tray.config.gripper
    box = [aabb(*LOW_BOX)]
    straight, _ = PathSearch(dmg).shortest_path(s, t)
    assert straight == [node_at(dmg, x, ROW_IN) for x in np.arange(-0.061, 0.0591, 0.01)]
    crossing = path_hits(dmg, gripper, straight, box)
    assert crossing, "the straight path along the inner row must cross the box"

    obs = obstacle_set(dmg, tray, samples)
    h = obs.add(object_obstacle(box_object(*LOW_BOX, name="low box")))
    hit = set(obs.penalised())
    assert {dmg.edge_index(a, b) for a, b in crossing} <= hit
    nodes, cost = obs.search.shortest_path(s, t)
    assert_walk(dmg, nodes, s, t)
    assert not obs.penalised(dmg.path_edges(nodes)), "the chosen path has a penalised edge"
    assert path_hits(dmg, gripper, nodes, box) == [], "independent check: the chosen path crosses the box"
    assert cost == pytest.approx(euclid_length(dmg, nodes)) and cost > euclid_length(dmg, straight)
    assert min(dmg.positions[nodes, 1]) < ROW_IN - 0.005, "the detour leaves the inner row"
    # every edge the library penalises really meets the box (no false positive), checked on a sample
    for e in sorted(hit)[:: max(1, len(hit) // 8)]:
        u, v = dmg.edges[e]
        assert edge_hits(dmg, gripper, int(u), int(v), box)
    obs.remove(h)
    assert np.array_equal(obs.costs, dmg.base_costs)


def test_routes_around_the_other_gripper(dmg, tray, samples):
    """Gripper 2 stands on the bottom edge between gripper 1 and its target: gripper 1 goes the
    other way round the rim."""
    a, b, t = (node_at(dmg, x, -0.095) for x in (-0.071, 0.009, 0.089))
    angles = angles_for(dmg, tray, (a, b, t))
    gripper = tray.config.gripper
    other = gripper_boxes(gripper, dmg.positions[b], angles[(2, b)], dmg.widths[b])
    direct, direct_cost = PathSearch(dmg).shortest_path(a, t)
    assert path_hits(dmg, gripper, direct, other), "the direct path must sweep through gripper 2"

    obs = obstacle_set(dmg, tray, samples)
    pn, pm = paths(PathFinder(obs), 1, a, t, b, b, angles)
    assert pm.nodes == [b]
    assert_walk(dmg, pn.nodes, a, t)
    assert pn.penalised == {}
    assert path_hits(dmg, gripper, pn.nodes, other) == [], "independent check: gripper 1 sweeps through gripper 2"
    # the way round the other side of the tray: via the top edge, much longer than the direct way
    assert max(dmg.positions[pn.nodes, 1]) > 0.07
    assert pn.length > 3 * direct_cost


# The paper's case (WB IV): gripper 1 must pass where gripper 2 stands, so gripper 2 moves first.
# On the bottom edge, in x order: gripper 1 at A, gripper 2 at B, then targets T1 and T2, 80 mm
# apart (a gripper's palm is 60 mm wide). A wall across the left short edge cuts the rim's ring, so
# nobody can go the other way round; blocked edges are unreachable (block=True).
ORDER_X = (-0.111, -0.031, 0.049, 0.129)
WALL = ([-0.12, 0.03, 0.02], [0.06, 0.03, 0.04])


def _order_case(dmg, tray, samples, wall=True):
    A, B, T1, T2 = (node_at(dmg, x, -0.095) for x in ORDER_X)
    obs = obstacle_set(dmg, tray, samples, block=True)
    if wall:
        obs.add(Obstacle.box(*WALL, name="wall"))
    angles = angles_for(dmg, tray, (A, B, T1, T2))
    return (A, B, T1, T2), obs, angles


def test_order_1_2_blocked_only_2_1_works(dmg, tray, samples):
    (A, B, T1, T2), obs, angles = _order_case(dmg, tray, samples)
    best, alts = find_in_hand_paths(PathFinder(obs), {1: A, 2: B}, (T1, T2), angles)
    by = {(a.order, a.targets[1]): a for a in alts}
    # order (1, 2): gripper 1 would have to slide through gripper 2 standing at B
    a12 = by[((1, 2), T1)]
    assert not a12.feasible or a12.penalised
    assert "gripper 1" in a12.error and f"target node {T1}" in a12.error
    # swapped targets: gripper 1 to T2 must pass B (gripper 2 there, or at T1) either way
    assert not by[((1, 2), T2)].feasible and not by[((2, 1), T2)].feasible
    # order (2, 1) as given works and is chosen
    a21 = by[((2, 1), T1)]
    assert a21.feasible and not a21.penalised
    assert best is a21 and best.order == (2, 1) and best.targets == {1: T1, 2: T2}
    p2, p1 = best.paths
    assert (p2.gripper, p1.gripper) == (2, 1)
    assert_walk(dmg, p2.nodes, B, T2)
    assert_walk(dmg, p1.nodes, A, T1)
    gripper = tray.config.gripper
    # gripper 2 moved first, with gripper 1 standing at A; then gripper 1 with gripper 2 at T2
    g1_at_a = gripper_boxes(gripper, dmg.positions[A], angles[(1, A)], dmg.widths[A])
    g2_at_t2 = gripper_boxes(gripper, dmg.positions[T2], angles[(2, T2)], dmg.widths[T2])
    assert path_hits(dmg, gripper, p2.nodes, g1_at_a) == []
    assert path_hits(dmg, gripper, p1.nodes, g2_at_t2) == []
    # and the straight way of order (1, 2) really runs into gripper 2 at B
    g2_at_b = gripper_boxes(gripper, dmg.positions[B], angles[(2, B)], dmg.widths[B])
    straight = [node_at(dmg, x, -0.095) for x in np.arange(ORDER_X[0], ORDER_X[2] + 1e-4, 0.01)]
    assert path_hits(dmg, gripper, straight, g2_at_b)


def test_order_case_without_the_wall_goes_round(dmg, tray, samples):
    """Control: without the wall, order (1, 2) is possible the long way round the rim."""
    (A, B, T1, T2), obs, angles = _order_case(dmg, tray, samples, wall=False)
    _, alts = find_in_hand_paths(PathFinder(obs), {1: A, 2: B}, (T1, T2), angles)
    a12 = next(a for a in alts if a.order == (1, 2) and a.targets[1] == T1)
    a21 = next(a for a in alts if a.order == (2, 1) and a.targets[1] == T1)
    assert a12.feasible and not a12.penalised
    assert a12.total_cost > a21.total_cost


def test_order_case_with_penalties_prefers_the_collision_free_order(dmg, tray, samples):
    """With penalties (not blocking), order (1, 2) goes through gripper 2 at a high cost; (2, 1) wins."""
    A, B, T1, T2 = (node_at(dmg, x, -0.095) for x in ORDER_X)
    obs = obstacle_set(dmg, tray, samples, block=False)
    obs.add(Obstacle.box(*WALL, name="wall"))
    angles = angles_for(dmg, tray, (A, B, T1, T2))
    best, alts = find_in_hand_paths(PathFinder(obs), {1: A, 2: B}, (T1, T2), angles)
    a12 = next(a for a in alts if a.order == (1, 2) and a.targets[1] == T1)
    assert a12.feasible and a12.penalised
    names = {n for p in a12.paths for ns in p.penalised.values() for n in ns}
    assert any(n.startswith("gripper 2") or n == "wall" for n in names)
    assert best.order == (2, 1) and best.targets == {1: T1, 2: T2} and not best.penalised


# ---------------------------------------------------------------------------- unreachable
def _split(d: DMG) -> DMG:
    """The DMG cut in two at x = 0.014 (edges crossing it removed): two components."""
    P = d.positions
    left = P[:, 0] < 0.014
    keep = left[d.edges[:, 0]] == left[d.edges[:, 1]]
    return DMG(P, d.normals, d.widths, d.arc_start, d.arc_end, np.where(left, 0, 1), d.point, d.edges[keep],
               d.lengths[keep], d.edge_angles[keep], d.base_costs[keep], None, d.meta)


def test_target_in_another_component_is_unreachable(dmg, tray):
    d = _split(dmg)
    assert d.n_components() == 2
    obs = ObstacleSet(d, tray.config.gripper)
    a, b = node_at(d, -0.131, 0.005), node_at(d, 0.159, 0.005)
    far = node_at(d, 0.089, -0.095)  # right half: gripper 1 (left half) cannot get there
    near = node_at(d, -0.131, 0.055)
    angles = angles_for(d, tray, (a, b, far, near))
    with pytest.raises(UnreachableError, match=rf"gripper 1: target node {far} unreachable from node {a}.*component"):
        paths(PathFinder(obs), 1, a, far, b, b, angles)
    with pytest.raises(UnreachableError, match=rf"gripper 2: target node {near} unreachable from node {b}.*component"):
        paths(PathFinder(obs), 1, a, a, b, near, angles)
    # targets given as (far, near): only the swapped assignment keeps each gripper on its side
    best, alts = find_in_hand_paths(PathFinder(obs), {1: a, 2: b}, (far, near), angles)
    assert best.feasible and best.targets == {1: near, 2: far}
    assert [x.feasible for x in alts] == [False, False, True, True]
    # both targets on the right: gripper 1 reaches neither, all four alternatives fail, with reasons
    far2 = node_at(d, 0.159, -0.045)
    angles.update(angles_for(d, tray, (far2,)))
    best, alts = find_in_hand_paths(PathFinder(obs), {1: a, 2: b}, (far, far2), angles)
    assert not best.feasible and all(not x.feasible for x in alts)
    assert all("unreachable" in x.error and "component" in x.error for x in alts)
    assert best.to_dict(d)["total_cost"] == "inf" and best.to_dict(d)["paths"] == []


def test_box_over_the_whole_tray_with_block_is_unreachable(tray, dmg10_base):
    cover = box_object([0.014, 0.0, 0.02], [0.4, 0.3, 0.06], name="cover")
    pl = Planner(tray, dmg10_base, [cover], PlanOptions(block=True))
    with pytest.raises(UnreachableError) as ei:
        pl.plan((0.05, 0.04), 0.2)
    msg = str(ei.value)
    assert "gripper " in msg and "target node " in msg and "blocked" in msg
    assert "cover" in msg  # names the obstacle that blocks the way
    # with penalties the paths go through, but the grippers stand inside the cover: no motion is
    # collision-free, and the planner says which gripper hits what
    pl = Planner(tray, dmg10_base, [cover], PlanOptions(block=False))
    with pytest.raises(UnreachableError, match="motion collides: gripper . .*cover"):
        pl.plan((0.05, 0.04), 0.2)
