"""Tolerance mode's motion search: when the least-sliding qualifying pair has no safe motion (blocked,
or only sliding over penalised edges), the next ones in increasing sliding, and a refusal only when
none has one; after penalised slides a limit (time or pairs) keeps the sliding plan, flagged.

The oracle, written here: every candidate pair within the torque tolerance, the arms' limits and
d_min (errors from WB eq. 2, 3, 5, 9, pair by pair), Algorithm 1 on each (both orders, both
assignments, objects attached), sorted by its cost; the planner's whole-motion check on each in
that order; and the tests' own separating-axis check (tests/support.py) of the collisions the
planner reports and of the rest poses at a target.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from support import boxes_intersect, gripper_boxes

from dmgplan.errors import UnreachableError
from dmgplan.model.objects import box_object
from dmgplan.planning.ordering import find_in_hand_paths
from dmgplan.planning.planner import Planner, PlanOptions
from dmgplan.planning.search import Budget, SearchStopped
from dmgplan.planning.tolerance import Following, SlidingChoice, Tolerances
from dmgplan.planning.tolerance_motion import tolerance_search

TOL = Tolerances(torque=0.004)


def _errors(p1, p2, pc, f):
    pr = p2 - p1
    r1 = (pc - p1) @ pr / (pr @ pr)
    ra = pc - (r1 * p2 + (1 - r1) * p1)
    W = np.linalg.norm(f)
    return float(np.linalg.norm(np.cross(ra, f))), abs(1 - r1) * W, abs(r1) * W


def _qualifying_by_sliding(pl, prob, tol=TOL):
    """(Algorithm 1 cost, pair) of every reachable qualifying pair, least sliding first."""
    lim = pl.tray.config.limits
    gp = pl.dmg.grasp_points
    s = dict(prob.start)
    out = []
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            if a == b or np.linalg.norm(gp[b] - gp[a]) < prob.weights.d_min:
                continue
            t, f1, f2 = _errors(gp[a], gp[b], prob.p_com, prob.f_com)
            if t > tol.torque or max(f1, f2) > lim.force or t > lim.torque:
                continue
            angles = {(g, n): pl.angle(n)[0] for g in (1, 2) for n in (s[1], s[2], a, b)}
            alt, _ = find_in_hand_paths(pl.finder, s, (int(a), int(b)), angles, "cost", prob.regions)
            if alt.feasible:
                out.append((alt.total_cost, (int(a), int(b))))
    return sorted(out, key=lambda x: x[0])


def _safe(pl, prob, pair) -> bool:
    try:
        return pl._reach(prob, dict(prob.start), pair)[2].clean
    except UnreachableError:
        return False


def _box_near(c, r, deg):
    p = np.asarray(c) + r * np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
    return box_object([p[0], p[1], 0.0], (0.012, 0.012, 0.02), 0.0, name="box1")


@pytest.mark.slow
def test_the_least_sliding_pair_with_a_safe_motion(tray, dmg10):
    """A box where gripper 1's palm passes while it turns at its least-sliding target."""
    com, mass = (0.0, -0.05), 0.25
    pl = Planner(tray, dmg10, [_box_near((-0.121, -0.085), 0.05, 200)], PlanOptions(tolerances=TOL))
    plan = pl.plan(com, mass)
    s = plan["motion_search"]
    assert plan["collision_free"] and s["exhaustive"] and s["pairs_checked"] >= 2
    assert s["sliding_cost_m"] >= s["blocked_sliding_cost_m"] and plan["tolerance"]["nodes"] == s["nodes"]
    prob = pl.problem(*pl.total_com(com, mass)[::2])
    ranked = _qualifying_by_sliding(pl, prob)
    assert ranked[0][0] == pytest.approx(s["blocked_sliding_cost_m"], abs=1e-9)
    first_safe = next(c for c, pair in ranked if _safe(pl, prob, pair))
    assert s["sliding_cost_m"] == pytest.approx(first_safe, abs=1e-9)
    assert plan["tolerance"]["sliding_cost_m"] == pytest.approx(first_safe, abs=1e-9)
    gp = dmg10.grasp_points
    kept = plan["tolerance"]["nodes"]
    assert _errors(gp[kept[0]], gp[kept[1]], prob.p_com, prob.f_com)[0] <= TOL.torque


REFUSE_COM, REFUSE_MASS = (0.13204789329748873, 0.030790780576038415), 0.28753579161794024
REFUSE_BOXES = [(0.09221109960968854, 0.08053164653701418), (0.14883771777625812, 0.025132934271581434)]


@pytest.mark.slow
def test_refuses_only_when_no_qualifying_pair_has_a_safe_motion(tray, dmg10):
    com, mass = REFUSE_COM, REFUSE_MASS
    boxes = [box_object([x, y, 0.015], (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}")
             for i, (x, y) in enumerate(REFUSE_BOXES)]
    pl = Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL))
    with pytest.raises(UnreachableError, match=r"no target pair in the regions has a safe motion within the "
                                               r"tolerances \(torque <= 0.004 N m\); best blocked pair"):
        pl.plan(com, mass)
    prob = pl.problem(*pl.total_com(com, mass)[::2])
    ranked = _qualifying_by_sliding(pl, prob)
    assert ranked and not any(_safe(pl, prob, pair) for _, pair in ranked)


def _choice(nodes, cost, following=None):
    return SlidingChoice(nodes, False, cost, 0.001, 0.1, 3, 1, True, following=following)


def test_the_search_goes_on_in_sliding_order_and_says_when_it_stopped():
    later = [_choice((3, 4), 0.2), _choice((5, 6), 0.3), _choice((7, 8), 0.4)]
    seen = []

    def reach(pair):
        seen.append(pair)
        if pair != (5, 6):
            raise UnreachableError("blocked")
        return "motion"

    kept, result, rep = tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m")
    assert kept.nodes == (5, 6) and result == "motion" and seen == [(3, 4), (5, 6)]
    d = rep.to_dict()
    assert d["pairs_checked"] == 3 and d["exhaustive"] and d["sliding_above_least"] == pytest.approx(0.2)
    with pytest.raises(UnreachableError, match="no target pair in the regions has a safe motion within the tolerances "
                                               r"\(torque <= 1 N m\); best blocked pair \(1, 2\): first blocked"):
        tolerance_search(lambda p: reach((0, 0)), _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m")
    with pytest.raises(UnreachableError, match="not exhaustive"):
        tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m", Budget(0.0))


def test_a_time_limit_that_ends_the_following_pairs_is_not_a_proof():
    """The least-sliding search's own time limit may stop the next pairs before any follows: the
    refusal must then say it is not exhaustive, not that no pair has a safe motion."""
    def blocked(pair):
        raise UnreachableError("blocked")

    stopped = Following(iter([]), {"exhaustive": False})
    with pytest.raises(UnreachableError, match="not exhaustive"):
        tolerance_search(blocked, _choice((1, 2), 0.1, stopped), "first blocked", "torque <= 1 N m")
    with pytest.raises(UnreachableError) as exc:
        tolerance_search(blocked, _choice((1, 2), 0.1, Following(iter([]), {"exhaustive": True})), "first blocked",
                         "torque <= 1 N m")
    assert "not exhaustive" not in str(exc.value)


def test_a_pair_limit_stops_the_search_and_says_so():
    later = [_choice((3, 4), 0.2), _choice((5, 6), 0.3), _choice((7, 8), 0.4)]
    seen = []

    def reach(pair):
        seen.append(pair)
        raise UnreachableError("blocked")

    with pytest.raises(SearchStopped, match=r"among the 3 least-sliding \(the search stopped at its 3-pair limit") as exc:
        tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m", Budget(pairs=3))
    assert seen == [(3, 4), (5, 6)] and exc.value.checked == 3 and exc.value.by == "pairs"



class _Sliding(UnreachableError):
    """What the planner's check raises for a motion that reaches its pair over penalised edges."""

    def __init__(self, result):
        super().__init__("slides through box1")
        self.result = result


def test_a_limit_after_a_blocked_motion_keeps_the_least_sliding_pair_that_reaches_over_penalised_edges():
    """Pairs in sliding order: (3, 4) blocked, (5, 6) and (7, 8) reach over penalised edges, none safe.
    Stopped at 4 pairs, the first of those is kept (collision_free false in the report and its rule);
    without keep_penalised (the search after penalised slides keeps its own pair) it refuses as not
    exhaustive; with room to search every pair is seen and none is safe: a refusal, not a sliding plan."""
    later = [_choice((3, 4), 0.2), _choice((5, 6), 0.3), _choice((7, 8), 0.4), _choice((9, 10), 0.5)]

    def reach(pair):
        if pair in ((5, 6), (7, 8)):
            raise _Sliding(f"sliding motion to {pair}")
        raise UnreachableError("blocked")

    kept, result, rep = tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m",
                                         Budget(pairs=4), keep_penalised=True)
    d = rep.to_dict()
    assert kept.nodes == (5, 6) and result == "sliding motion to (5, 6)" and not rep.collision_free
    assert d["nodes"] == [5, 6] and d["blocked_nodes"] == [1, 2] and not d["exhaustive"]
    assert d["stopped_by"] == "pairs" and d["pairs_checked"] == 4 and d["limits"] == {"seconds": None, "pairs": 4}
    assert d["sliding_above_least"] == pytest.approx(0.2)
    assert d["rule"].startswith("the least-sliding qualifying pair seen whose motion reaches its targets over "
                                "penalised edges, kept with collision_free false") and "pair limit" in d["rule"]
    with pytest.raises(SearchStopped, match="its 4-pair limit: not exhaustive"):
        tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m", Budget(pairs=4))
    with pytest.raises(UnreachableError) as exc:
        tolerance_search(reach, _choice((1, 2), 0.1, iter(later)), "first blocked", "torque <= 1 N m",
                         Budget(pairs=50), keep_penalised=True)
    assert type(exc.value) is UnreachableError and "not exhaustive" not in str(exc.value)
    safe_after = later + [_choice((11, 12), 0.6)]
    kept, result, rep = tolerance_search(lambda p: "safe" if p == (11, 12) else reach(p),
                                         _choice((1, 2), 0.1, iter(safe_after)), "first blocked", "torque <= 1 N m",
                                         Budget(pairs=50), keep_penalised=True)
    assert kept.nodes == (11, 12) and rep.collision_free and rep.to_dict()["exhaustive"]


def test_the_search_after_a_blocked_motion_is_bounded_by_default(tray, dmg10, monkeypatch):
    """Tolerance mode's search after a blocked motion gets the limits of every safe-motion search: 5 s,
    or 50 pairs with DMGPLAN_DETERMINISTIC=1, or the options' (the budget handed to the search,
    recorded here; before, it ran to the end unless --search-time-limit was given)."""
    from dmgplan.planning import tolerance_motion

    seen = []

    def record(reach, choice, reason, describe, budget=None, node_clear=None, keep_penalised=False):
        seen.append((budget, keep_penalised))
        raise UnreachableError("recorded")

    monkeypatch.setattr(tolerance_motion, "tolerance_search", record)
    boxes = [box_object([x, y, 0.015], (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}")
             for i, (x, y) in enumerate(REFUSE_BOXES)]
    for env, options, budget in ((None, {}, Budget(5.0, None)), ("1", {}, Budget(None, 50)),
                                 (None, {"search_pair_limit": 3, "search_time_limit": 2.0}, Budget(2.0, 3))):
        if env is None:
            monkeypatch.delenv("DMGPLAN_DETERMINISTIC", raising=False)
        else:
            monkeypatch.setenv("DMGPLAN_DETERMINISTIC", env)
        with pytest.raises(UnreachableError, match="recorded"):
            Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL, **options)).plan(REFUSE_COM, REFUSE_MASS)
        assert seen[-1] == (budget, True)


@pytest.mark.slow
def test_a_pair_limit_stops_the_search_after_a_blocked_motion(tray, dmg10):
    """The scene where no qualifying pair has a safe motion (every motion blocked, none sliding): a limit
    of 2 pairs refuses saying the search was not exhaustive, with room it refuses outright."""
    boxes = [box_object([x, y, 0.015], (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}")
             for i, (x, y) in enumerate(REFUSE_BOXES)]
    with pytest.raises(SearchStopped, match=r"among the 2 least-sliding \(the search stopped at its 2-pair limit: "
                                            r"not exhaustive\); best blocked pair") as exc:
        Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL, search_pair_limit=2)).plan(REFUSE_COM, REFUSE_MASS)
    assert exc.value.checked == 2 and exc.value.by == "pairs"
    with pytest.raises(UnreachableError) as exc:
        Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL, search_pair_limit=50)).plan(REFUSE_COM, REFUSE_MASS)
    assert "not exhaustive" not in str(exc.value)



# A random scene (tolerance mode, a pair limit of 4, seed 1 of a scan like the one above): every motion to
# the least-sliding qualifying pair is blocked (gripper 2 at rest touches box2), and the next pair in
# sliding order only slides gripper 2 through box2.
SLIDE_COM, SLIDE_MASS = (-0.03512245360871767, 0.08004682000774893), 0.33980638626878734
SLIDE_BOXES = [(0.10255155003329626, 0.06530175378236983), (0.15411666640331464, 0.042988260696122854)]


@pytest.mark.slow
def test_a_limit_after_a_blocked_motion_keeps_a_sliding_plan_that_says_so(tray, dmg10):
    """Bounded at 2 pairs, tolerance mode keeps the next qualifying pair in sliding order: its motion
    reaches the targets through box2 (the tests' own separating-axis check confirms every hit), the
    plan says collision_free false and why, and matches its schema; with room to search (50 pairs, or
    the default 5 s) every qualifying pair is seen and none has a safe motion: a refusal."""
    from importlib import resources

    import jsonschema

    from dmgplan.core.jsonio import dumps

    boxes = [box_object([x, y, 0.015], (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}") for i, (x, y) in enumerate(SLIDE_BOXES)]
    pl = Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL, search_pair_limit=2))
    plan = pl.plan(SLIDE_COM, SLIDE_MASS)
    ms = plan["motion_search"]
    assert not plan["collision_free"] and not ms["exhaustive"] and ms["stopped_by"] == "pairs"
    assert ms["pairs_checked"] == 2 and ms["limits"] == {"seconds": None, "pairs": 2}
    assert ms["nodes"] != ms["blocked_nodes"] and ms["nodes"] == plan["tolerance"]["nodes"]
    assert ms["rule"].startswith("the least-sliding qualifying pair seen whose motion reaches its targets over "
                                 "penalised edges, kept with collision_free false")
    def touches(p, theta, width) -> bool:  # the tests' own separating-axis check against both boxes
        return any(boxes_intersect(*b, np.array([x, y, 0.015]), np.eye(3), np.array([0.006, 0.006, 0.01]))
                   for x, y in SLIDE_BOXES for b in gripper_boxes(tray.config.gripper, p, theta, width))

    def no_rest(n) -> bool:  # no orientation of the node's arc (1 deg steps, ends included) clear of the boxes
        s0, e0 = float(dmg10.arc_start[n]), float(dmg10.arc_end[n])
        length = (e0 - s0) % (2 * math.pi) or 2 * math.pi
        angles = s0 + np.linspace(0.0, length, int(math.degrees(length)) + 2)
        return all(touches(dmg10.positions[n], a, float(dmg10.widths[n])) for a in angles)

    prob = pl.problem(*pl.total_com(SLIDE_COM, SLIDE_MASS)[::2])
    ranked = [list(p) for _, p in _qualifying_by_sliding(pl, prob)]
    assert ranked[0] == ms["blocked_nodes"]  # the least sliding, then the first the search checks
    assert sorted(next(p for p in ranked[1:] if not (no_rest(p[0]) or no_rest(p[1])))) == sorted(ms["nodes"])
    hits = plan["collision_check"]["hits"]
    assert hits and all(h["kind"] == "slide" and touches(h["position"], h["angle_rad"], float(dmg10.widths[0]))
                        for h in hits)
    schema = json.loads(resources.files("dmgplan").joinpath("schemas/plan.schema.json").read_text())
    jsonschema.validate(json.loads(dumps(plan)), schema)
    with pytest.raises(UnreachableError) as exc:
        Planner(tray, dmg10, boxes, PlanOptions(tolerances=TOL, search_pair_limit=50)).plan(SLIDE_COM, SLIDE_MASS)
    assert "not exhaustive" not in str(exc.value) and "best blocked pair" in str(exc.value)

@pytest.mark.slow
def test_the_cli_says_in_one_line_that_the_bounded_search_was_not_exhaustive(tmp_path):
    """``balance`` in tolerance mode on the scene above, bounded at 2 pairs: exit 1, one error line that
    names the limit, nothing on stdout; with the default limits it refuses outright (every pair checked)."""
    from support import check_one_error_line, run_cli

    boxes = [a for x, y in REFUSE_BOXES for a in ("--object-box", x, y, 0.015, 0.012, 0.012, 0.02)]
    args = ["balance", "--step", "10", "--angle-step", "10", "--com", *REFUSE_COM, "--mass", REFUSE_MASS,
            "--torque-tolerance", "0.004", *boxes]
    r = run_cli(*args, "--search-pair-limit", "2", cwd=tmp_path)
    assert r.returncode == 1 and r.stdout == "" and "Traceback" not in r.stderr
    check_one_error_line(r.stderr, 1, "stopped search")
    assert "among the 2 least-sliding (the search stopped at its 2-pair limit: not exhaustive)" in r.stderr
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 1 and "not exhaustive" not in r.stderr
    check_one_error_line(r.stderr, 1, "refusal")

# A random scene (a scan like benchmarks/bench_refusals.py's, seed 7) on the 10 mm DMG: the motion
# to the least-sliding qualifying pair only slides gripper 2 over a penalised edge through the box.
PEN_COM, PEN_MASS = (0.04100950502552739, -0.06384811888540634), 0.2011794025542506
PEN_BOX = np.array([0.14305627816291694, -0.045447314035080455, 0.015])
PEN_HALF = np.array([0.006, 0.006, 0.01])


def _pen_planner(tray, dmg, **options):
    return Planner(tray, dmg, [box_object(list(PEN_BOX), tuple(2 * PEN_HALF), 0.0, name="box1")], PlanOptions(**options))


def _overlaps(tray, p, theta, width) -> bool:
    """The tests' own separating-axis check of a gripper pose against the box."""
    return any(boxes_intersect(*b, PEN_BOX, np.eye(3), PEN_HALF) for b in gripper_boxes(tray.config.gripper, p, theta, width))


def _really_collides(tray, dmg, pair) -> str:
    """Why no motion to ``pair`` is safe, by the tests' own check: every rest pose at a target (the
    whole circle, 1 deg steps) overlaps the box, or the motion the planner found (all of Algorithm 1's
    alternatives tried, the pair held fixed) has a hit whose pose overlaps it. '' when neither."""
    for n in pair:
        if all(_overlaps(tray, dmg.positions[n], math.radians(d), float(dmg.widths[n])) for d in range(360)):
            return f"every rest pose at node {n} overlaps the box"
    pl = _pen_planner(tray, dmg)
    prob = pl.problem(*pl.total_com(PEN_COM, PEN_MASS)[::2])
    try:
        motion = pl._reach(prob, dict(prob.start), pair)[2]  # not a plan: the motion the planner checked
    except UnreachableError:
        return ""
    width = float(dmg.widths[pair[0]])
    real = [h for h in motion.hits if _overlaps(tray, h.position, h.angle, width)]
    return f"{len(real)} hits confirmed" if real and not motion.clean else ""


def test_after_a_penalised_slide_the_least_sliding_qualifying_pair_with_a_safe_motion(tray, dmg10):
    tol = Tolerances(torque=0.0025)
    pl = _pen_planner(tray, dmg10, tolerances=tol)
    plan = pl.plan(PEN_COM, PEN_MASS)
    ms = plan["motion_search"]
    assert plan["collision_free"] and ms["exhaustive"] and ms["stopped_by"] is None
    assert "sliding hits box1" in ms["blocked_reason"] and ms["nodes"] != ms["blocked_nodes"]
    assert plan["tolerance"]["nodes"] == ms["nodes"] and ms["limits"] == {"seconds": 5.0, "pairs": None}
    prob = pl.problem(*pl.total_com(PEN_COM, PEN_MASS)[::2])
    ranked = _qualifying_by_sliding(pl, prob, tol)
    assert ranked[0][1] == tuple(ms["blocked_nodes"]) and _really_collides(tray, dmg10, ranked[0][1])
    first_safe = next(c for c, pair in ranked if _safe(pl, prob, pair))
    assert ms["sliding_cost_m"] == pytest.approx(first_safe, abs=1e-9)
    assert ms["sliding_cost_m"] > ms["blocked_sliding_cost_m"]
    for node in plan["targets"].values():  # the final grasps are clear by the tests' own check
        assert not _overlaps(tray, dmg10.positions[node["node"]], node["angle"], float(dmg10.widths[node["node"]]))


def test_after_a_penalised_slide_refuses_only_when_no_qualifying_pair_has_a_safe_motion(tray, dmg10):
    tol = Tolerances(torque=0.0003)
    pl = _pen_planner(tray, dmg10, tolerances=tol)
    with pytest.raises(UnreachableError, match=r"no target pair in the regions has a safe motion within the "
                                               r"tolerances \(torque <= 0.0003 N m\); best blocked pair .*sliding hits"):
        pl.plan(PEN_COM, PEN_MASS)
    prob = pl.problem(*pl.total_com(PEN_COM, PEN_MASS)[::2])
    ranked = _qualifying_by_sliding(pl, prob, tol)
    assert len(ranked) >= 2
    assert all(_really_collides(tray, dmg10, pair) for _, pair in ranked), \
        [(pair, _really_collides(tray, dmg10, pair)) for _, pair in ranked]


# Another scene of that scan (seed 11, scene 173): the least-sliding pair's motion slides gripper 1
# through box1 deeply enough for the independent checker's own sweep to see it too.
FLAG_COM, FLAG_MASS = (-0.004458235242616224, 0.06538824444302843), 0.18575694427080439
FLAG_BOXES = [(-0.122585244877731, 0.02162439695739711, 0.015), (0.12848665971342726, 0.08075162491956805, 0.015),
              (0.14581087208908378, -0.08077548017118558, 0.015)]


def test_after_a_penalised_slide_a_limit_keeps_the_flagged_plan(tray, dmg10, monkeypatch):
    """A pair limit of 1 (only the least-sliding pair checked) or no time keeps that pair's plan,
    collision_free false (the suite's own verify run confirms the collision), and says which limit
    stopped the search; the plan matches its schema. With room to search it refuses: no qualifying
    pair of this scene has a safe motion."""
    from importlib import resources

    import jsonschema

    from dmgplan.core.jsonio import dumps

    schema = json.loads(resources.files("dmgplan").joinpath("schemas/plan.schema.json").read_text())

    tol = Tolerances(torque=0.003)
    boxes = [box_object(c, (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}") for i, c in enumerate(FLAG_BOXES)]
    from dmgplan.planning import search

    class SlowClock:  # every reading 100 s after the last (from far beyond the real clock): a very slow machine
        t = 1e12

        def perf_counter(self) -> float:
            self.t += 100.0
            return self.t

    for options, by in (({"search_pair_limit": 1}, "pairs"), ({}, "time")):
        if by == "time":
            monkeypatch.setattr(search, "time", SlowClock())
        plan = Planner(tray, dmg10, boxes, PlanOptions(tolerances=tol, **options)).plan(FLAG_COM, FLAG_MASS)
        ms = plan["motion_search"]
        assert not plan["collision_free"] and not ms["exhaustive"] and ms["stopped_by"] == by
        assert ms["nodes"] == ms["blocked_nodes"] == plan["tolerance"]["nodes"] and ms["pairs_checked"] == 1
        assert ms["sliding_above_least"] == 0 and f"stopped at its {by[:-1] if by == 'pairs' else by} limit" in ms["rule"]
        assert ms["limits"] == ({"seconds": None, "pairs": 1} if by == "pairs" else {"seconds": 5.0, "pairs": None})
        jsonschema.validate(json.loads(dumps(plan)), schema)
        assert "sliding hits box1" in ms["blocked_reason"]
    monkeypatch.undo()
    with pytest.raises(UnreachableError) as exc:  # with room to search, every qualifying pair is blocked
        Planner(tray, dmg10, boxes, PlanOptions(tolerances=tol, search_pair_limit=50)).plan(FLAG_COM, FLAG_MASS)
    assert "no target pair in the regions has a safe motion within the tolerances" in str(exc.value)
    assert "not exhaustive" not in str(exc.value)
