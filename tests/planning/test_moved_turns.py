"""A blocked in-place turn done at another node of the path, against a brute force written here.

The scene: a 12 x 12 x 20 mm box where gripper 2's palm passes while it turns in place near its
target (0.3 kg at COM (0.1097, -0.0596)). The oracle enumerates, on the plan's own node paths, every
way of doing one turn of gripper 2 at another node (the slides in between at the angle the turn
went to, or came from; the angle inside every arc on the way), and sweeps the whole motion of
gripper 2 with its own separating-axis test of the gripper's boxes against the box, the plate
(a 300 x 200 x 5 mm slab) and gripper 1's boxes standing at its target.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from support import boxes_intersect, gripper_boxes

from dmgplan.model.objects import box_object
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner

COM, MASS = (0.1097, -0.0596), 0.3
BOX_C, BOX_S = np.array([0.1852, -0.1045, 0.017]), np.array([0.012, 0.012, 0.02])
TWO_PI = 2 * math.pi


def _on_arc(dmg, n, a) -> bool:
    s, e = float(dmg.arc_start[n]), float(dmg.arc_end[n])
    return (a - s + 1e-9) % TWO_PI <= (e - s) % TWO_PI + 2e-9


def _poses(dmg, nodes, phis):
    """Poses (contact, angle) of a path with angle profile phis[0..k+1], turning inside the arcs."""
    P = dmg.positions
    out = []
    for m, n in enumerate(nodes):
        a, b = phis[m], phis[m + 1]
        s = float(dmg.arc_start[n])
        assert _on_arc(dmg, n, a) and _on_arc(dmg, n, b)
        turn = ((b - s + 1e-9) % TWO_PI) - ((a - s + 1e-9) % TWO_PI)
        k = max(int(math.ceil(abs(turn) / math.radians(0.5))), 1)
        out += [(P[n], a + turn * f) for f in np.linspace(0, 1, k + 1)]
        if m + 1 < len(nodes):
            q = P[nodes[m + 1]]
            k = max(int(math.ceil(np.linalg.norm(q - P[n]) / 5e-4)), 1)
            out += [(P[n] + f * (q - P[n]), b) for f in np.linspace(0, 1, k + 1)]
    return out


def _clear(world, dmg, nodes, phis) -> bool:
    gripper, width, others = world
    for p, th in _poses(dmg, nodes, phis):
        for c, R, h in gripper_boxes(gripper, np.asarray(p, float), th, width):
            if any(boxes_intersect(c, R, h, *o) for o in others):
                return False
    return True


@pytest.fixture(scope="module")
def scene(tray, dmg5):
    box = box_object(BOX_C.tolist(), tuple(BOX_S), 0.0, name="box1")
    plan = Planner(tray, dmg5, [box], PlanOptions()).plan(COM, MASS)
    lo, hi = tray.mesh.bounds
    eye = np.eye(3)
    others = [(BOX_C, eye, BOX_S / 2), ((lo + hi) / 2, eye, (hi - lo) / 2)]
    t1 = plan["targets"]["1"]
    others += gripper_boxes(tray.config.gripper, np.asarray(t1["position"]), t1["angle"], float(dmg5.widths[t1["node"]]))
    return plan, (tray.config.gripper, float(dmg5.widths[plan["targets"]["2"]["node"]]), others)


@pytest.mark.slow
def test_the_blocked_turn_is_done_at_another_node(scene, dmg5):
    plan, world = scene
    assert plan["order"] == [1, 2] and plan["collision_free"] and "motion_search" not in plan
    (mv,) = plan["collision_check"]["moved_turns"]
    nodes = next(p["nodes"] for p in plan["paths"] if p["gripper"] == 2)
    assert mv["gripper"] == 2 and mv["from_node"] in nodes and mv["to_node"] in nodes
    phis = [plan["start"]["2"]["angle"]] + [float(dmg5.edge_angles[dmg5.edge_index(a, b)])
                                            for a, b in zip(nodes[:-1], nodes[1:])] + [plan["targets"]["2"]["angle"]]
    assert not _clear(world, dmg5, nodes, phis)  # as Algorithm 1's edges turn, the palm hits something
    j = nodes.index(mv["from_node"])
    found = []  # the oracle's clear placements of that turn, nearest first (earlier first on ties)
    for dist in range(1, len(nodes)):
        for i in (j - dist, j + dist):
            if not 0 <= i < len(nodes):
                continue
            angle, edges = (phis[j + 1], range(i, j)) if i < j else (phis[j], range(j, i))
            if not all(_on_arc(dmg5, nodes[m], angle) and _on_arc(dmg5, nodes[m + 1], angle) for m in edges):
                continue
            moved = list(phis)
            for m in edges:
                moved[m + 1] = angle
            if _clear(world, dmg5, nodes, moved):
                found.append((nodes[i], angle))
    assert found, "the brute force finds no placement"
    assert (mv["to_node"], pytest.approx(mv["slide_angle_rad"])) == found[0]
    # the plan's own samples: gripper 2 slides the re-angled edges at that angle
    s2 = [s for s in plan["trajectory"]["samples"] if s["gripper"] == 2]
    at = [s["angle"] for s in s2 if np.allclose(s["position"], dmg5.positions[mv["to_node"]])]
    assert any(abs(a - mv["slide_angle_rad"]) < 1e-9 for a in at)


def test_the_moved_plan_passes_the_independent_checker(scene, tray, dmg5):
    from dmgplan.check.verify import verify_plan
    from dmgplan.check.world import Box, World

    plan, _ = scene
    world = World(tray, dmg5, [Box("box1", BOX_C, BOX_S, np.eye(3))], np.array([*COM, tray.mid_plane_z]), MASS)
    rep = verify_plan(plan, dmg5, tray, world)
    assert all(c["ok"] for c in rep["checks"].values()), {k: v for k, v in rep["checks"].items() if not v["ok"]}
