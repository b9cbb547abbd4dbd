"""The complete motion search: when the preferred pair's motion is blocked, the cheapest pair with a
safe motion, and a refusal only when none has one.

Oracles written here: the pairs' cost from the lever arms (torque mode), a brute force over every
cheaper pair in both assignments and both orders, and, for the refusal, a box that holds a start
contact (the finger touches the tray there, so every motion starts inside the box).
"""

from __future__ import annotations

import numpy as np
import pytest

from dmgplan.errors import UnreachableError
from dmgplan.model.objects import box_object
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner

MASS = 0.3


def _torque_cost(prob, a, b):
    """beta |r_a x f_hat|^2 + gamma * continuous penalty, from the foot of the COM on the grasp line."""
    gp = prob.dmg.grasp_points
    p1, p2, c = gp[a], gp[b], prob.p_com
    d = p2 - p1
    foot = p1 + np.dot(c - p1, d) / np.dot(d, d) * d
    f = prob.f_com / np.linalg.norm(prob.f_com)
    ra = c - foot
    w = prob.weights
    sep = np.linalg.norm(d)
    return w.beta * float(np.dot(np.cross(ra, f), np.cross(ra, f))) + w.gamma * max(w.d_min - sep, 0.0) ** 2


def test_the_blocked_rotation_of_the_issue_scene_plans(tray, dmg5):
    """The preferred pair itself is reached: the blocked turn is done at another node of the path
    (tests/planning/test_moved_turns.py checks that move by brute force); no other pair is searched."""
    box = box_object([0.1852, -0.1045, 0.017], (0.012, 0.012, 0.02), 0.0, name="box1")
    plan = Planner(tray, dmg5, [box], PlanOptions()).plan([0.1097, -0.0596], MASS)
    assert plan["collision_free"] and "motion_search" not in plan and plan["collision_check"]["moved_turns"]
    assert plan["balance"]["after"]["torque_error_Nm"] < 1.1e-3  # no worse than tolerance mode's 1.1 mN m
    kept = plan["solver"]["tie_break"]["nodes"]
    assert sorted(plan["targets"][g]["node"] for g in "12") == sorted(kept)


def test_no_cheaper_pair_has_a_safe_motion(tray, dmg10):
    com = (-0.0026349167363075993, 0.04587836313486185)
    box = box_object([-0.1364, 0.058, 0.017], (0.012, 0.012, 0.02), 0.0, name="box1")
    pl = Planner(tray, dmg10, [box], PlanOptions())
    plan = pl.plan(com, MASS)
    assert "motion_search" in plan and plan["collision_free"]
    # the plan kept is safe by the independent checker too (its own sweep, world given here)
    from dmgplan.check.verify import verify_plan
    from dmgplan.check.world import Box, World

    world = World(tray, dmg10, [Box("box1", np.array([-0.1364, 0.058, 0.017]), np.array([0.012, 0.012, 0.02]), np.eye(3))],
                  np.array([*com, tray.mid_plane_z]), MASS)
    rep = verify_plan(plan, dmg10, tray, world)
    assert all(c["ok"] for c in rep["checks"].values()), {k: v for k, v in rep["checks"].items() if not v["ok"]}
    prob = pl.problem(*pl.total_com(com, MASS)[::2])
    kept = plan["motion_search"]["nodes"]
    j_kept = _torque_cost(prob, *kept)
    # how far the pair kept is from the unconstrained optimum, in the plan and recomputed here
    ms, res = plan["motion_search"], plan["solver"]["result"]
    j_opt = _torque_cost(prob, res["node1"], res["node2"])
    assert (ms["J"], ms["J_optimum"]) == pytest.approx((j_kept, j_opt), rel=1e-9, abs=1e-12)
    assert ms["cost_above_optimum"] == pytest.approx(j_kept - j_opt, rel=1e-9, abs=1e-12) and j_kept >= j_opt
    starts = dict(prob.start)
    cheaper = {frozenset((int(a), int(b))) for a in prob.candidates[1] for b in prob.candidates[2]
               if a != b and _torque_cost(prob, a, b) < j_kept - 1e-12}
    assert cheaper  # the preferred pair at least
    for pair in cheaper:
        a, b = sorted(pair)
        for t in ((a, b), (b, a)):  # both assignments (each tries both orders)
            if t[0] in prob.candidates[1] and t[1] in prob.candidates[2]:
                with pytest.raises(UnreachableError):
                    pl._reach(prob, starts, t)


def test_refuses_only_when_every_motion_starts_in_an_object(tray, dmg10):
    pl0 = Planner(tray, dmg10, [], PlanOptions())
    start1 = dmg10.positions[pl0.problem(*pl0.total_com((0.05, 0.02), MASS)[::2]).start[1]]
    box = box_object(start1 + np.array([0.0, 0.0, 0.005]), (0.02, 0.02, 0.02), 0.0, name="wall")
    lo, hi = start1 + [-0.01, -0.01, -0.005], start1 + [0.01, 0.01, 0.015]
    assert np.all(lo <= start1) and np.all(start1 <= hi)  # the start contact lies inside the box
    with pytest.raises(UnreachableError, match="no target pair in the regions has a safe motion.*start grasp"):
        Planner(tray, dmg10, [box], PlanOptions()).plan((0.05, 0.02), MASS)


def test_refuses_when_a_start_pose_overlaps_an_object_beside_the_contact(tray, dmg10):
    """A 6 x 6 x 20 mm box standing on the tray beside gripper 1's start contact, under its upper
    finger but not over the contact. The witness, written here: the finger's box at the start pose
    (the gripper model's boxes placed in the grasp frame) and the object overlap by the
    separating-axis test, so every motion of gripper 1, whatever pair and order, starts in
    collision, and no target pair has a safe motion."""
    from support import boxes_intersect, gripper_boxes

    com = (0.05, 0.02)
    pl0 = Planner(tray, dmg10, [], PlanOptions())
    n = pl0.problem(*pl0.total_com(com, MASS)[::2]).start[1]
    p, th, w = dmg10.positions[n], pl0.angle(n)[0], float(dmg10.widths[n])
    assert np.allclose(dmg10.normals[n], [0, 0, 1])
    finger = gripper_boxes(tray.config.gripper, p, th, w)[0]  # finger 1, on the top face
    top = float(tray.mesh.bounds[1][2])
    side = finger[1][:, 1]  # the finger's width direction on the plate
    c = p + 0.009 * side
    c[2] = top + 0.01
    size = np.array([0.006, 0.006, 0.02])
    assert np.any(np.abs(p - c) > size / 2)  # the start contact lies outside the box
    assert boxes_intersect(*finger, c, np.eye(3), size / 2)  # the witness
    box = box_object(c.tolist(), tuple(size), 0.0, name="beside")
    with pytest.raises(UnreachableError, match="no target pair in the regions has a safe motion.*start grasp"):
        Planner(tray, dmg10, [box], PlanOptions()).plan(com, MASS)
    box_clear = box_object((c + 0.01 * side).tolist(), tuple(size), 0.0, name="clear")
    assert not boxes_intersect(*finger, c + 0.01 * side, np.eye(3), size / 2)
    assert Planner(tray, dmg10, [box_clear], PlanOptions()).plan(com, MASS)["collision_free"]


def test_a_time_limit_says_the_search_was_not_exhaustive(tray, dmg10):
    box = box_object([-0.1364, 0.058, 0.017], (0.012, 0.012, 0.02), 0.0, name="box1")
    pl = Planner(tray, dmg10, [box], PlanOptions(search_time_limit=0.0))
    with pytest.raises(UnreachableError, match="not exhaustive"):
        pl.plan((-0.0026349167363075993, 0.04587836313486185), MASS)


def test_a_gripper_whose_turns_are_blocked_still_sets_off_at_its_start_angle(tray, dmg5):
    """A box beside gripper 2's start: every turn towards an edge sweeps into it, but sliding away at
    the angle it stands at (the turn done at the next node) does not, so the search's shortcut must
    not keep gripper 2 at its start, and the plan moves it."""
    from dmgplan.dmg.objects import object_obstacle
    from dmgplan.planning.placement import slide_allowed
    from dmgplan.planning.search import can_leave

    box = box_object([0.14830105568726837, -0.015194395639514871, 0.015], (0.012, 0.012, 0.02), 0.0, name="box1")
    pl = Planner(tray, dmg5, [box], PlanOptions())
    com = (-0.03091555126908202, 0.060556873897041064)
    plan = pl.plan(com, 0.3367255300631757)
    start2 = plan["start"]["2"]["node"]
    args = (dmg5, pl.obstacles.geometry, pl.obstacles.samples.angles, start2, pl.angle(start2)[0], [object_obstacle(box)])
    assert not can_leave(*args)
    assert can_leave(*args, lambda u, v, a: slide_allowed(pl, u, v, a))
    assert plan["collision_free"] and plan["targets"]["2"]["node"] != start2
    (mv,) = plan["collision_check"]["moved_turns"]
    assert mv["gripper"] == 2 and mv["from_node"] == start2


def test_a_refusal_holds_for_every_pair_and_order_by_brute_force(tray, dmg10):
    """The refusal above, in two small regions around the starts, against a brute force over every
    target pair in them and both assignments (Algorithm 1 tries both orders of each): not one has
    a safe motion by the planner's motion check, and the witness written here shows why for all of
    them at once: whichever pair and order, the motion begins with gripper 1 at its start pose,
    whose finger overlaps the box by the separating-axis test. Without the box the same brute
    force finds pairs with a safe motion, so the regions are not empty of them."""
    from support import boxes_intersect, gripper_boxes

    from dmgplan.geometry.polygons import Region

    com = (0.05, 0.02)
    pl0 = Planner(tray, dmg10, [], PlanOptions())
    starts = dict(pl0.problem(*pl0.total_com(com, MASS)[::2]).start)
    xy = {g: dmg10.positions[starts[g]][:2] for g in (1, 2)}
    regions = {g: Region.rectangle(xy[g][0] - 0.025, xy[g][1] - 0.025, xy[g][0] + 0.025, xy[g][1] + 0.025)
               for g in (1, 2)}
    n = starts[1]
    p, th, w = dmg10.positions[n], pl0.angle(n)[0], float(dmg10.widths[n])
    finger = gripper_boxes(tray.config.gripper, p, th, w)[0]
    side = finger[1][:, 1]
    c = p + 0.009 * side
    c[2] = float(tray.mesh.bounds[1][2]) + 0.01
    size = np.array([0.006, 0.006, 0.02])
    assert boxes_intersect(*finger, c, np.eye(3), size / 2)  # the witness
    box = box_object(c.tolist(), tuple(size), 0.0, name="beside")

    def safe_pairs(objects, stop_at_first):
        pl = Planner(tray, dmg10, objects, PlanOptions(regions=regions))
        prob = pl.problem(*pl.total_com(com, MASS)[::2])
        c1, c2 = set(prob.candidates[1].tolist()), set(prob.candidates[2].tolist())
        tried, safe = 0, []
        for a in sorted(c1):
            for b in sorted(c2):
                for t in {(a, b), (b, a)}:
                    if t[0] == t[1] or t[0] not in c1 or t[1] not in c2:
                        continue
                    tried += 1
                    try:
                        motion = pl._reach(prob, dict(prob.start), t)[2]
                    except UnreachableError:
                        continue
                    if motion.clean:
                        safe.append(t)
                        if stop_at_first:
                            return tried, safe
        return tried, safe

    tried, safe = safe_pairs([box], False)
    assert tried > 20 and safe == []
    # the planner agrees, with blocked edges and with penalised ones (the default: the motion it finds
    # slides through the box, so it searches on, and the start pose already touches the box)
    for block in (True, False):
        with pytest.raises(UnreachableError, match="no target pair in the regions has a safe motion "
                                                   r"\(gripper 1's start grasp touches an object\)"):
            Planner(tray, dmg10, [box], PlanOptions(regions=regions, block=block)).plan(com, MASS)
    with pytest.raises(UnreachableError, match="start grasp touches"):  # a proof needs no time
        Planner(tray, dmg10, [box], PlanOptions(regions=regions, search_time_limit=0.0)).plan(com, MASS)
    assert safe_pairs([], True)[1]


def test_a_blocked_target_angle_gives_way_to_another_angle_of_the_arc(tray, dmg10):
    """A box where gripper 2's finger stands at its usual target angle (overlap by the test's own
    separating-axis check), the targets held fixed: the plan stands the gripper at another angle of
    the node's arc, whose finger boxes clear the box by the same check, and says collision_free."""
    from support import boxes_intersect, gripper_boxes

    from dmgplan.geometry.arcs import arc_contains

    com = (0.05, 0.02)
    free = Planner(tray, dmg10, [], PlanOptions()).plan(com, MASS)
    pair = tuple(free["targets"][g]["node"] for g in "12")
    n, a0 = pair[1], free["targets"]["2"]["angle"]
    p, w = dmg10.positions[n], float(dmg10.widths[n])
    assert np.allclose(dmg10.normals[n], [0, 0, 1])
    finger = gripper_boxes(tray.config.gripper, p, a0, w)[0]
    c = finger[0] + 0.01 * finger[1][:, 0]
    c[2] = float(tray.mesh.bounds[1][2]) + 0.01
    half = np.array([0.003, 0.003, 0.01])
    assert boxes_intersect(*finger, c, np.eye(3), half)  # the usual angle is blocked
    box = box_object(c.tolist(), tuple(2 * half), 0.0, name="b")
    plan = Planner(tray, dmg10, [box], PlanOptions()).plan(com, MASS, targets=pair)
    a = plan["targets"]["2"]["angle"]
    assert plan["collision_free"] and abs(a - a0) > 1e-6
    assert arc_contains(dmg10.arc_start[n], dmg10.arc_end[n], a)
    assert not any(boxes_intersect(*b, c, np.eye(3), half) for b in gripper_boxes(tray.config.gripper, p, a, w))


# A random scene of benchmarks/bench_refusals.py (seed 2022, scene 192): the preferred pair's only
# motion slides over a penalised edge through the box; a slightly less balanced pair is safe.
SLIDE_COM = (-0.0059801167033817215, -0.027345590640600957)
SLIDE_MASS = 0.24154974102478502
SLIDE_BOX = ([-0.12283155755687283, -0.024319268916906736, 0.015], (0.012, 0.012, 0.02))


def _world(tray, dmg, com, mass, boxes):
    from dmgplan.check.world import Box, World

    return World(tray, dmg, [Box(f"box{i + 1}", np.array(c, float), np.array(s, float), np.eye(3))
                             for i, (c, s) in enumerate(boxes)], np.array([*com, tray.mid_plane_z]), mass)


def test_a_motion_that_only_slides_through_a_box_gives_way_to_a_safe_pair(tray, dmg5):
    """The preferred pair's motion (the targets held fixed) slides through the box: the plan says
    collision_free false and the independent checker (its own sweep, the world given here) finds
    the collision too. The default plan searches on and keeps another pair, whose whole motion the
    checker accepts, and reports its cost above the optimum, recomputed here from the lever arms."""
    from dmgplan.check.verify import verify_plan

    box = box_object(*SLIDE_BOX, 0.0, name="box1")
    world = _world(tray, dmg5, SLIDE_COM, SLIDE_MASS, [SLIDE_BOX])
    pl = Planner(tray, dmg5, [box], PlanOptions())
    plan = pl.plan(SLIDE_COM, SLIDE_MASS)
    ms = plan["motion_search"]
    assert plan["collision_free"] and ms["exhaustive"] and "sliding hits box1" in ms["blocked_reason"]
    assert sorted(ms["nodes"]) != sorted(ms["blocked_nodes"]) and ms["rule"].startswith("the cheapest")
    rep = verify_plan(plan, dmg5, tray, world)
    assert all(c["ok"] for c in rep["checks"].values()), {k: v for k, v in rep["checks"].items() if not v["ok"]}

    blocked = pl.plan(SLIDE_COM, SLIDE_MASS, targets=tuple(ms["blocked_nodes"]))
    assert not blocked["collision_free"] and "motion_search" not in blocked
    assert {h["kind"] for h in blocked["collision_check"]["hits"]} == {"slide"}
    rep = verify_plan(blocked, dmg5, tray, world)
    assert not all(c["ok"] for c in rep["checks"].values())  # the checker sees the slide through the box

    prob = pl.problem(*pl.total_com(SLIDE_COM, SLIDE_MASS)[::2])
    res = plan["solver"]["result"]
    j_kept, j_opt = _torque_cost(prob, *ms["nodes"]), _torque_cost(prob, res["node1"], res["node2"])
    assert (ms["J"], ms["J_optimum"]) == pytest.approx((j_kept, j_opt), rel=1e-9, abs=1e-12)
    assert ms["cost_above_optimum"] == pytest.approx(j_kept - j_opt, rel=1e-9, abs=1e-12)
    assert j_kept >= j_opt - 1e-12


def test_a_time_limit_keeps_the_sliding_plan_and_says_the_search_was_not_exhaustive(tray, dmg5):
    """With no time to search, the plan kept is the preferred pair's, which says collision_free
    false and a motion search that was not exhaustive (never a claim more than was checked)."""
    box = box_object(*SLIDE_BOX, 0.0, name="box1")
    plan = Planner(tray, dmg5, [box], PlanOptions(search_time_limit=0.0)).plan(SLIDE_COM, SLIDE_MASS)
    ms = plan["motion_search"]
    assert not plan["collision_free"] and not ms["exhaustive"]
    assert ms["nodes"] == ms["blocked_nodes"] == plan["solver"]["tie_break"]["nodes"]
    assert ms["pairs_checked"] == 1 and ms["cost_above_optimum"] >= 0 and "time limit" in ms["rule"]
    assert {h["kind"] for h in plan["collision_check"]["hits"]} == {"slide"}


def test_the_documented_default_time_limit_is_the_code_s():
    """docs/theory.md and balance --help state the default limit of the search after penalised slides."""
    from pathlib import Path

    from dmgplan_cli.main import app
    from typer.testing import CliRunner

    from dmgplan.planning.search import PENALISED_SEARCH_TIME_LIMIT

    theory = " ".join((Path(__file__).parents[2] / "docs" / "theory.md").read_text().split())
    assert f"bounded by default ({PENALISED_SEARCH_TIME_LIMIT:g} s, `dmgplan.planning.search.PENALISED_SEARCH_TIME_LIMIT`" \
        in theory
    r = CliRunner(env={"COLUMNS": "400", "TERM": "dumb", "NO_COLOR": "1"}).invoke(app, ["balance", "--help"])
    assert f"Default: {PENALISED_SEARCH_TIME_LIMIT:g} s for the search" in " ".join(r.output.split())
    from dmgplan.planning.search import PENALISED_SEARCH_PAIR_LIMIT

    assert f"`DMGPLAN_DETERMINISTIC=1` ({PENALISED_SEARCH_PAIR_LIMIT} pairs, `dmgplan.planning.search.PENALISED_SEARCH_PAIR_LIMIT`" \
        in theory
    assert f"or {PENALISED_SEARCH_PAIR_LIMIT} with DMGPLAN_DETERMINISTIC=1" in " ".join(r.output.split())


# benchmarks/bench_refusals.py's scene 39 (seed 2022): the preferred pair's motion slides through
# box1 and none of the cheapest pairs has a safe motion, so a bounded search stops at its limit.
S39_COM, S39_MASS = (-0.04492726943546342, -0.05460713320857674), 0.11688948181502652
S39_BOXES = [(-0.12366092721564809, -0.04603768343912408, 0.015), (0.10353187262508692, 0.08155395225884815, 0.015),
             (0.006902026747198142, 0.07038697348606893, 0.015)]


class _SlowClock:
    """A clock for the search module on which every reading is 100 s after the last: a very slow
    machine, for a wall-clock limit."""

    def __init__(self):
        self.t = 0.0

    def perf_counter(self) -> float:
        self.t += 100.0
        return self.t


def test_a_pair_limit_checks_that_many_pairs_and_gives_the_same_plan_on_every_run(tray, dmg5, monkeypatch):
    """Two runs with --search-pair-limit 4, one of them on a (simulated) very slow machine, give the
    same JSON byte for byte (timings zeroed as DMGPLAN_DETERMINISTIC=1 writes them) and record the
    limit; the same slow machine with the default wall-clock limit stops after the first pair."""
    from dmgplan.core.jsonio import dumps
    from dmgplan.planning import search

    boxes = [box_object(c, (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}") for i, c in enumerate(S39_BOXES)]

    def run(**options) -> str:
        return dumps(Planner(tray, dmg5, boxes, PlanOptions(**options)).plan(S39_COM, S39_MASS), deterministic=True)

    fast = run(search_pair_limit=4)
    monkeypatch.setattr(search, "time", _SlowClock())
    assert run(search_pair_limit=4) == fast
    import json

    plan = json.loads(fast)
    ms = plan["motion_search"]
    assert not plan["collision_free"] and not ms["exhaustive"] and ms["nodes"] == ms["blocked_nodes"]
    assert ms["pairs_checked"] == 4 and ms["stopped_by"] == "pairs" and ms["limits"] == {"seconds": None, "pairs": 4}
    assert "stopped at its pair limit" in ms["rule"]
    slow = json.loads(run())["motion_search"]
    assert slow["pairs_checked"] == 1 and slow["stopped_by"] == "time" and slow["limits"] == {"seconds": 5.0, "pairs": None}


def test_deterministic_runs_bound_the_search_by_pairs_not_by_the_clock(tray, dmg5, monkeypatch):
    """With DMGPLAN_DETERMINISTIC=1 the search after penalised slides is bounded by
    PENALISED_SEARCH_PAIR_LIMIT pairs, not by the clock: on a (simulated) very slow machine it still
    finds scene 192's safe pair, as the default does on this one."""
    from dmgplan.planning import search

    box = box_object(*SLIDE_BOX, 0.0, name="box1")
    default = Planner(tray, dmg5, [box], PlanOptions()).plan(SLIDE_COM, SLIDE_MASS)
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "1")
    monkeypatch.setattr(search, "time", _SlowClock())
    plan = Planner(tray, dmg5, [box], PlanOptions()).plan(SLIDE_COM, SLIDE_MASS)
    ms = plan["motion_search"]
    assert plan["collision_free"] and ms["exhaustive"] and ms["stopped_by"] is None
    assert ms["limits"] == {"seconds": None, "pairs": search.PENALISED_SEARCH_PAIR_LIMIT}
    assert ms["nodes"] == default["motion_search"]["nodes"] and ms["pairs_checked"] == default["motion_search"]["pairs_checked"]
    assert ms["pairs_checked"] < search.PENALISED_SEARCH_PAIR_LIMIT


def test_a_blocked_motions_search_is_bounded_and_its_refusal_says_not_exhaustive(tray, dmg5):
    """A blocked rotation (gripper 1 turning in place into a box) whose search finds no safe pair among
    the first pairs: the search stops at its limit (here 3 pairs, so the test does not depend on the
    clock) and refuses with exit 1, saying it was not exhaustive, instead of checking pairs without end
    (benchmarks/verify_random.py, seed 23, case 30: the unbounded search ran for minutes)."""
    from dmgplan.planning.search import SearchStopped

    boxes = [(-0.13749926772246546, 0.0627902299400418, 0.008737098307948648, 0.011673871841876033,
              0.016917956071483952, 0.007474196615897296),
             (0.11830828399943012, -0.01352785825136893, 0.009789176233479913, 0.008117738753750763,
              0.008881401732539217, 0.009578352466959823)]
    objs = [box_object(b[:3], b[3:], 0.0, name=f"box{i + 1}") for i, b in enumerate(boxes)]
    with pytest.raises(SearchStopped) as e:
        Planner(tray, dmg5, objs, PlanOptions(search_pair_limit=3)).plan((0.02567211418846696, 0.08303115457316104), 0.0)
    assert e.value.exit_code == 1 and e.value.checked == 3 and e.value.by == "pairs"
    msg = str(e.value)
    assert "among the 3 cheapest (the search stopped at its 3-pair limit: not exhaustive)" in msg
    assert "turning in place" in msg and "box1" in msg


def test_a_stopped_searchs_rule_never_calls_a_kept_sliding_pair_collision_free():
    """A report of a search stopped by a limit (exhaustive false) keeps a sliding motion: its rule says
    so for the preferred pair and for another pair kept as the fallback of a blocked motion's search."""
    from dmgplan.planning.search import MotionSearch

    base = dict(blocked_reason="r", J=1.0, J_optimum=0.5, torque_error_Nm=0.0, optimum_torque_error_Nm=0.0,
                force_error_N=0.0, optimum_force_error_N=0.0, pairs_checked=3, time_s=0.1, stopped_by="pairs")
    same = MotionSearch(blocked_nodes=(1, 2), nodes=(1, 2), exhaustive=False, **base).rule
    other = MotionSearch(blocked_nodes=(1, 2), nodes=(3, 4), exhaustive=False, **base).rule
    found = MotionSearch(blocked_nodes=(1, 2), nodes=(3, 4), exhaustive=True, **base).rule
    assert same.startswith("the preferred pair, kept with collision_free false") and "pair limit" in same
    assert other.startswith("the cheapest pair seen whose motion reaches its targets over penalised edges, kept "
                            "with collision_free false")
    assert found == "the cheapest target pair whose whole motion is collision-free"
