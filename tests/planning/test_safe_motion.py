"""Plans are safe in every motion (reproduced failures): regions, in-place rotations, tilted gravity."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from dmgplan.balance.tiebreak import TieSlack
from dmgplan.check.verify import verify_plan
from dmgplan.errors import UnreachableError
from dmgplan.geometry.frames import approach_direction
from dmgplan.model.objects import box_object
from dmgplan.planning.planner import Planner, PlanOptions


def _in_rect(poly, xy):
    p = np.asarray(poly)
    return p[:, 0].min() - 1e-12 <= xy[0] <= p[:, 0].max() + 1e-12 and p[:, 1].min() - 1e-12 <= xy[1] <= p[:, 1].max() + 1e-12


def test_swapped_targets_respect_regions(tray, dmg5):
    s1 = dmg5.nearest_node([-0.126, -0.05, tray.mid_plane_z])
    s2 = dmg5.nearest_node([0.154, 0.0, tray.mid_plane_z])
    wall = box_object((-0.12, 0.0, 0.02), (0.06, 0.004, 0.03), 0.0, name="wall")
    plan = Planner(tray, dmg5, [wall], PlanOptions(), start=[s1, s2]).plan([0.0, 0.09], 0.3)
    for g in (1, 2):
        xy = dmg5.grasp_points[plan["targets"][str(g)]["node"], :2]
        assert _in_rect(plan["regions"][str(g)]["polygon"], xy)
    swapped = [a for a in plan["alternatives"] if a["targets"]["1"] != plan["targets"]["1"]["node"]]
    assert swapped and all(not a["feasible"] and "outside gripper 1's region" in a["error"] for a in swapped)
    rep = verify_plan(plan, dmg5, tray)
    assert rep["checks"]["targets_in_regions"]["ok"]
    # the claim is the check: collision_free is exactly what the independent re-check finds
    assert plan["collision_free"] == rep["checks"]["motion_collision_free"]["ok"]


def _largest_turn(plan, g):
    """(index of first sample, position, start angle, signed turn) of gripper g's largest in-place rotation."""
    s = [x for x in plan["trajectory"]["samples"]]
    best = None
    i = 0
    while i < len(s):
        j = i
        while j + 1 < len(s) and s[j + 1]["gripper"] == g and np.allclose(s[j + 1]["position"], s[i]["position"]):
            j += 1
        if s[i]["gripper"] == g and j > i:
            turn = float(np.sum(np.diff(np.unwrap([x["angle"] for x in s[i:j + 1]]))))
            if best is None or abs(turn) > abs(best[3]):
                best = (i, np.asarray(s[i]["position"]), s[i]["angle"], turn)
        i = j + 1
    return best


def test_rotation_is_collision_checked(tray, dmg5):
    com = [0.1097, -0.0596]
    # a force slack wide enough to leave the forces as they are: gripper 2 then turns ~80 deg in place
    opts = PlanOptions(tie_tol=TieSlack(0.001, 1.0))
    plan = Planner(tray, dmg5, [], opts).plan(com)
    _, pos, a0, turn = _largest_turn(plan, 2)
    assert abs(math.degrees(turn)) > 60  # gripper 2 turns ~80 deg in place
    mid = a0 + turn / 2
    node = dmg5.nearest_node(pos)
    c = pos + 0.028 * np.asarray(approach_direction(dmg5.normals[node], mid)).reshape(3)
    cube = box_object(c, (0.004, 0.004, 0.004), 0.0, name="cube")
    # the old motion with the cube: the independent check sees the palm sweep through it
    tampered = copy.deepcopy(plan.to_dict())
    tampered["objects"] = [cube.to_dict()]
    rep = verify_plan(tampered, dmg5, tray)
    assert not rep["ok"] and "cube" in rep["checks"]["motion_collision_free"]["detail"]
    # replanning either finds a motion that verifies or exits 1 naming the blocker
    try:
        p2 = Planner(tray, dmg5, [cube], opts).plan(com)
    except UnreachableError as exc:
        assert "cube" in str(exc) and "turning in place" in str(exc)
    else:
        assert p2["collision_free"] and verify_plan(p2, dmg5, tray)["ok"]


def test_two_number_com_gets_mid_plane_z_under_tilted_gravity(dmg10):
    from dmgplan.model.tray import Tray

    t = Tray.load()
    a = math.radians(20)
    t.config.gravity = 9.80665 * np.array([0.0, math.sin(a), -math.cos(a)])
    c, _, _ = Planner(t, dmg10, [], PlanOptions()).total_com([0.01, 0.02])
    assert c[2] == pytest.approx(t.com[2])  # the z of the tray's mid-plane, not its height along gravity
    assert t.mid_z != pytest.approx(t.com[2])


def test_torque_mode_minimises_torque_under_tilted_gravity(dmg10):
    """Tray tilted 15 deg about x, COM raised 30 mm: the torque-mode targets carry the least torque of
    all candidate pairs (brute force with the test's own |r_a x f| formula)."""
    from dmgplan.model.tray import Tray

    t = Tray.load()
    a = math.radians(15)
    g = 9.80665 * np.array([0.0, math.sin(a), -math.cos(a)])
    t.config.gravity = g
    com = np.array([0.03, 0.02, t.com[2] + 0.03])
    pl = Planner(t, dmg10, [], PlanOptions(mode="torque", tie_tol=None))
    plan = pl.plan(com, 0.2)
    f = (t.config.mass + 0.2) * g
    prob = pl.problem(com, t.config.mass + 0.2)
    gp = dmg10.grasp_points
    P1, P2 = gp[prob.candidates[1]], gp[prob.candidates[2]]
    best = math.inf
    for p1 in P1:
        pr = P2 - p1
        r1 = ((com - p1) @ pr.T) / np.einsum("ij,ij->i", pr, pr)
        ra = (com - p1)[None, :] - r1[:, None] * pr
        best = min(best, float(np.linalg.norm(np.cross(ra, f), axis=1).min()))
    n1, n2 = plan["targets"]["1"]["node"], plan["targets"]["2"]["node"]
    p1, p2 = gp[n1], gp[n2]
    pr = p2 - p1
    r1 = float((com - p1) @ pr / (pr @ pr))
    tau = float(np.linalg.norm(np.cross(com - p1 - r1 * pr, f)))
    assert tau == pytest.approx(best, rel=1e-6, abs=1e-9)


def test_turn_on_free_node_goes_the_short_way(dmg10):
    from dmgplan.planning.trajectory import free_all_round, path_segments

    n = 0
    k = dmg10.resolution.angle_samples
    start, end = np.array(dmg10.arc_start), np.array(dmg10.arc_end)
    start[n], end[n] = 0.0, 2 * math.pi * (k - 1) / k  # the builder's "free at every angle"
    d = dataclasses.replace(dmg10, arc_start=start, arc_end=end)
    assert free_all_round(d, n)
    dmg10 = d
    segs = path_segments(dmg10, 1, [n], math.radians(350), math.radians(10), dmg10.edge_angles)
    assert len(segs) == 1 and math.degrees(segs[0].dtheta) == pytest.approx(20.0)


def test_trajectory_spacing_is_a_true_maximum(dmg10):
    from dmgplan.planning.trajectory import MotionLimits, Segment, time_plan

    p0, p1 = np.zeros(3), np.array([0.006, 0.0, 0.0])
    n = np.array([0.0, 0.0, 1.0])
    slide = Segment(1, "slide", p0, p1, n, n, 0.005, 0.005, 0.0, 0.0)
    rot = Segment(1, "rotate", p1, p1, n, n, 0.005, 0.005, 0.0, math.radians(80))
    traj = time_plan(dmg10, [(1, [slide, rot])], {1: (p0, n, 0.005, 0.0), 2: (np.ones(3), n, 0.005, 0.0)},
                     MotionLimits(), spacing=0.002, angle_spacing=math.radians(5))
    pos = traj.positions[:, 0]
    gaps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert gaps.max() <= 0.002 + 1e-12
    ang = np.diff(np.unwrap(traj.angles[:, 0]))
    assert np.abs(ang).max() <= math.radians(5) + 1e-12
