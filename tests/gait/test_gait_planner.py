"""Tray gaits (dmgplan.gait.planner, ``dmgplan gait``): the pruned product graph, exact and learned solvers (docs/theory.md#tray-gaits).

Every gait is checked independently of the planner: each slide is re-interpolated at 0.25 mm and the
wrenches recomputed with :func:`dmgplan.mechanics.wrench.grasp_wrenches`. Fast DMGs only: 10 mm / 10 deg and
20 mm / 20 deg of the paper tray.
"""

from __future__ import annotations

import json
import math
import subprocess
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from support import DMGPLAN
from typer.testing import CliRunner

from dmgplan.balance.cost import cost
from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.solvers import solve
from dmgplan.balance.weights import BalanceWeights
from dmgplan.control.learning import shortest_path
from dmgplan.core.jsonio import dumps
from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.gait.options import GaitOptions, SarsaOptions
from dmgplan.gait.planner import GaitPlanner
from dmgplan.gait.search import goal_pairs
from dmgplan.gait.space import C1G, C12, CHECK_RTOL, Release, Slide, TrayGaitMDP, pruned_mdp
from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force
from dmgplan.model.gripper import Limits
from dmgplan.model.tray import Tray
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner

MASS = 0.35  # objects (kg); the paper tray is 0.186 kg: 0.536 kg in all
FORCE_CASE = {"com": [-0.03, 0.03], "mode": "force"}  # force balancing raises the torque midway (10 mm DMG)
DENSE = 0.00025  # independent re-interpolation of every slide (m)


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("DMGPLAN_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()


@pytest.fixture(scope="module")
def dmg20(tray):
    return build_dmg(tray, 0.020, math.radians(20))


@pytest.fixture(scope="module")
def dmg10_file(dmg10, tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("dmg") / "paper10.dmg.json"
    dmg10.save(p)
    return p


@pytest.fixture(scope="module")
def force_gait(tray, dmg10):
    """The force-balancing case with the paper's limits (4.9 N, 0.3 N m), goal = the balance plan's targets."""
    opts = GaitOptions(mode="force", goal="targets", compare_plan=True)
    return GaitPlanner(tray, dmg10, options=opts).plan(FORCE_CASE["com"], MASS)


@pytest.fixture(scope="module")
def schema() -> dict:
    return json.loads((resources.files("dmgplan") / "schemas" / "gait.schema.json").read_text())


# ---------------------------------------------------------------------------- independent checks
def dense_grasp_points(dmg, u: int, v: int, spacing: float = DENSE) -> np.ndarray:
    """Grasp points (m, shape (K, 3)) along the slide u -> v, ends included."""
    d = float(np.linalg.norm(dmg.positions[v] - dmg.positions[u]))
    s = np.linspace(0.0, 1.0, max(int(math.ceil(d / spacing)), 1) + 1)[:, None]
    p = dmg.positions[u] + s * (dmg.positions[v] - dmg.positions[u])
    n = dmg.normals[u] + s * (dmg.normals[v] - dmg.normals[u])
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    w = dmg.widths[u] + s[:, 0] * (dmg.widths[v] - dmg.widths[u])
    return p - n * w[:, None] / 2


def slide_peaks(dmg, gripper: int, u: int, v: int, other: int, p_com, f_com) -> tuple[float, float, float]:
    """Largest |f1|, |f2| (N) and |tau| (N m) along a slide, by dense sampling and dmgplan.mechanics.wrench."""
    P = dense_grasp_points(dmg, u, v)
    q = dmg.grasp_points[other]
    w = grasp_wrenches(P, q, p_com, f_com) if gripper == 1 else grasp_wrenches(q, P, p_com, f_com)
    return float(w.force1.max()), float(w.force2.max()), float(w.torque.max())


def check_gait(dmg, g: dict) -> float:
    """Assert that a gait dict is a valid chain of single-gripper DMG slides keeping both arms within
    the limits at every dense pose; returns the largest torque seen (N m)."""
    lim = g["limits"]
    F, T = lim["force_N"], lim["torque_Nm"]
    p_com, f_com = np.array(g["com"]), np.array(g["f_com_N"])
    states = [tuple(s) for s in g["gait"]["states"]]
    slides = g["gait"]["slides"]
    assert len(states) == len(slides) + 1
    assert states[0] == (g["start"]["1"]["node"], g["start"]["2"]["node"])
    assert states[-1] == (g["reached"]["1"]["node"], g["reached"]["2"]["node"])
    worst = 0.0
    for s, s2, sl in zip(states[:-1], states[1:], slides):
        i = sl["gripper"]
        assert s[2 - i] == s2[2 - i], "the holding gripper moved"
        assert (s[i - 1], s2[i - 1]) == (sl["from"], sl["to"])
        assert dmg.edge_index(sl["from"], sl["to"]) == sl["edge"]
        f1, f2, tau = slide_peaks(dmg, i, sl["from"], sl["to"], s[2 - i], p_com, f_com)
        assert f1 <= F * (1 + 1e-9) and f2 <= F * (1 + 1e-9), (sl, f1, f2, F)
        assert tau <= T * (1 + 1e-9), (sl, tau, T)
        worst = max(worst, tau)
    assert g["limit_violations"] == []
    prof = g["wrench_profile"]
    assert np.max(prof["force_N"]) <= F * (1 + 1e-9) and np.max(prof["torque_Nm"]) <= T * (1 + 1e-9)
    # the runs are maximal and cover the slides
    runs = g["gait"]["runs"]
    assert sum(r["slides"] for r in runs) == len(slides)
    assert all(a["gripper"] != b["gripper"] for a, b in zip(runs[:-1], runs[1:]))
    return worst


def problem(tray, dmg, com, mode="torque", start=None) -> BalanceProblem:
    return BalanceProblem.create(dmg, tray, com, mass_total=tray.config.mass + MASS, weights=BalanceWeights.preset(mode),
                                 start=start)


# ---------------------------------------------------------------------------- the pruning rule
def test_gait_keeps_both_arms_within_limits_at_every_pose(force_gait, dmg10):
    worst = check_gait(dmg10, force_gait)
    assert worst > 0.29  # the gait goes right up to the torque limit (0.3 N m) ...
    assert force_gait["search"]["pruned"]["torque"] > 0  # ... and the rule pruned slides beyond it
    assert force_gait["gait"]["n_runs"] > 2  # so it alternates the grippers


def test_balance_plan_violates_midway_and_the_gait_does_not(force_gait, tray, dmg10):
    """Force balancing from the default start: the balance plan (gripper 1 all the way, then gripper 2)
    exceeds the 0.3 N m torque limit in the middle; the gait reaches the same targets within it."""
    plan = Planner(tray, dmg10, options=PlanOptions(mode="force")).plan(FORCE_CASE["com"], MASS)
    viol = plan["limit_violations"]
    assert viol and all(v["exceeds"] == ["torque"] for v in viol)
    tq = plan["wrench_profile"]["torque_Nm"]
    lim = tray.config.limits.torque
    # within the limit at both ends; midway, with the first mover at its target and the other at its
    # start, the torque (WB eq. 6, written out here) is over it, and the profile's peak is at least that
    first = plan["order"][0]
    mid = {first: plan["targets"][str(first)]["grasp_point"], 3 - first: plan["start"][str(3 - first)]["grasp_point"]}
    p1, p2, pc, f = (np.asarray(v, float) for v in (mid[1], mid[2], plan["com"], plan["f_com_N"]))
    r1 = (pc - p1) @ (p2 - p1) / ((p2 - p1) @ (p2 - p1))
    tau_mid = float(np.linalg.norm(np.cross(pc - p1 - r1 * (p2 - p1), f)))
    assert tq[0] < lim and tq[-1] < lim and tau_mid > lim and max(tq) >= tau_mid - 1e-9
    targets = {plan["targets"]["1"]["node"], plan["targets"]["2"]["node"]}
    reached = {force_gait["reached"]["1"]["node"], force_gait["reached"]["2"]["node"]}
    assert reached == targets
    assert force_gait["limit_violations"] == [] and force_gait["wrench_profile"]["peak"]["torque_Nm"] <= lim
    cmp = force_gait["plan_comparison"]
    assert cmp["limit_violations"] == len(viol) and cmp["peak"]["torque_Nm"] == pytest.approx(max(tq))
    # same total sliding as the plan: the gait only reorders (interleaves) the slides
    plan_len = sum(p["length_m"] for p in plan["paths"])
    assert force_gait["gait"]["length_m"] == pytest.approx(plan_len)


def test_torque_limit_between_start_and_plan_peak(tray, dmg10):
    """Torque balancing with a torque limit set between the start's torque and the plain plan's peak."""
    com = [0.06, 0.0]
    plan = Planner(tray, dmg10).plan(com, MASS)
    tq = plan["wrench_profile"]["torque_Nm"]
    limit = 0.5 * (tq[0] + max(tq))
    assert tq[0] < limit < max(tq)
    lim = Limits(tray.config.limits.force, limit)
    for goal in ("balanced", "targets"):
        g = GaitPlanner(tray, dmg10, options=GaitOptions(limits=lim, goal=goal)).plan(com, MASS)
        check_gait(dmg10, g)
        assert g["balance"]["after"]["torque_error_Nm"] < g["balance"]["before"]["torque_error_Nm"]
    f = np.asarray(plan["wrench_profile"]["force_N"])
    assert np.sum((np.asarray(tq) > limit) | (f > lim.force).any(axis=1)) > 0


def test_releases_are_pruned_unless_one_arm_can_carry_the_tray(tray, dmg10):
    com = np.array([0.05, 0.04, tray.mid_plane_z])
    f_com = gravity_force(tray.config.mass + MASS)
    paper = GaitPlanner(tray, dmg10)
    sp = paper.space(com, f_com)
    s = (9, 257)
    assert sp.held(s) == frozenset([C12])  # the YuMi cannot carry 0.536 kg alone
    assert sp.prune_reasons(s, Release(2)) == ("release",)
    strong = GaitPlanner(tray, dmg10, options=GaitOptions(limits=Limits(100.0, 100.0)))
    sp2 = strong.space(com, f_com)
    assert C1G in sp2.held(s) and sp2.maintained(s, Release(2)) == frozenset([C1G])
    assert sp2.prune_reasons(s, Release(2)) == ()


def test_edge_peaks_match_dense_wrenches(tray, dmg10):
    """The planner's refined peaks (1 mm samples + parabola) agree with 0.25 mm dense sampling."""
    com = np.array([0.02, 0.07, tray.mid_plane_z])
    f_com = gravity_force(tray.config.mass + MASS)
    sp = GaitPlanner(tray, dmg10).space(com, f_com)
    rng = np.random.default_rng(3)
    for e in rng.choice(dmg10.n_edges, 40, replace=False):
        u, v = (int(x) for x in dmg10.edges[e])
        for g in (1, 2):
            other = int(rng.integers(dmg10.n_nodes))
            if other in (u, v):
                continue
            pk = sp.edge_peaks(g, [e], other)
            ref = slide_peaks(dmg10, g, u, v, other, com, f_com)
            got = (pk["force1_N"][0], pk["force2_N"][0], pk["torque_Nm"][0])
            assert np.allclose(got, ref, rtol=CHECK_RTOL, atol=1e-12), (e, g, other, got, ref)


# ---------------------------------------------------------------------------- no safe gait
def test_start_over_a_limit_is_reported(tray, dmg10):
    with pytest.raises(InfeasibleError, match=r"start grasps .* already exceed the torque limit"):
        GaitPlanner(tray, dmg10).plan([0.10, 0.06], MASS)  # docs/gaits.md's example: 0.342 N m at the start


def _trap(tray, dmg, a, b, com, slack):
    """Limits just above the start's wrench (the start carries almost the limits)."""
    n1, n2 = dmg.nearest_node(a), dmg.nearest_node(b)
    c = np.array([com[0], com[1], tray.mid_plane_z])
    w = grasp_wrenches(dmg.grasp_points[n1], dmg.grasp_points[n2], c, gravity_force(tray.config.mass + MASS))
    lim = Limits(float(max(w.force1, w.force2)) * (1 + slack), float(w.torque) * (1 + slack) + 1e-3)
    return [n1, n2], lim


def test_no_safe_gait_every_slide_from_the_start_is_pruned(tray, dmg10):
    """Both grippers near the bottom corners, COM at the plate's centre: each arm carries half the weight
    and 0.5 N m; with limits just above that, every slide overloads one arm."""
    start, lim = _trap(tray, dmg10, [-0.131, -0.095], [0.159, -0.095], [0.014, 0.0], 0.002)
    with pytest.raises(InfeasibleError) as ei:
        GaitPlanner(tray, dmg10, options=GaitOptions(limits=lim), start=start).plan([0.014, 0.0], MASS)
    msg = str(ei.value)
    assert "every slide from the start" in msg and "gripper 1's" in msg and "gripper 2's" in msg
    assert "letting go is pruned" in msg and "\n" not in msg


def test_no_safe_gait_frontier_exhausted(tray, dmg20):
    start, lim = _trap(tray, dmg20, [-0.126, -0.01], [0.134, -0.07], [0.014, 0.0], 0.01)
    with pytest.raises(InfeasibleError, match=r"frontier exhausted") as ei:
        GaitPlanner(tray, dmg20, options=GaitOptions(limits=lim), start=start).plan([0.014, 0.0], MASS)
    assert "states reachable from the start" in str(ei.value)


def test_no_safe_gait_when_every_goal_pair_is_over_a_limit(tray, dmg10):
    with pytest.raises(InfeasibleError, match=r"every one of the \d+ balanced goal pairs itself exceeds a limit .* the torque limit"):
        GaitPlanner(tray, dmg10, options=GaitOptions(mode="force", goal="targets", limits=Limits(4.9, 0.25))).plan(
            FORCE_CASE["com"], MASS)


def test_budget_exhausted(tray, dmg10):
    with pytest.raises(InfeasibleError, match=r"within 3 expanded states .* raise the budget") as info:
        GaitPlanner(tray, dmg10, options=GaitOptions(mode="force", goal="targets", max_expansions=3)).plan(
            FORCE_CASE["com"], MASS)
    assert info.value.param == "max_expansions"


# ---------------------------------------------------------------------------- optimality
def brute_force_cost(tray, dmg, planner: GaitPlanner, com, mode, limits, tolerance, start=None) -> tuple[float, int]:
    """Dijkstra on the whole pruned product graph, built independently: dense wrench checks, every
    (edge, other node) collision checked with the obstacle machinery, goal pairs from balance.cost."""
    N, E = dmg.n_nodes, dmg.n_edges
    prob = problem(tray, dmg, com, mode, start)
    p_com, f_com = prob.p_com, prob.f_com
    F, T = limits.force, limits.torque
    dense = [dense_grasp_points(dmg, int(u), int(v)) for u, v in dmg.edges]
    P = np.concatenate(dense)
    first = np.cumsum([0] + [len(x) for x in dense[:-1]])
    safe = {g: np.zeros((E, N), bool) for g in (1, 2)}
    for m in range(N):
        q = dmg.grasp_points[m]
        for g in (1, 2):
            w = grasp_wrenches(P, q, p_com, f_com) if g == 1 else grasp_wrenches(q, P, p_com, f_com)
            peak = np.maximum(np.maximum(w.force1 / F, w.force2 / F), w.torque / T)
            safe[g][:, m] = np.maximum.reduceat(np.nan_to_num(peak, nan=np.inf), first) <= 1.0
    obs = planner.planner.obstacles
    hit = np.zeros((E, N), bool)
    for m in range(N):
        ob = obs.gripper_obstacle(m, planner.planner.angle(m)[0], f"g{m}")
        hit[obs.samples.edges_hitting(ob), m] = True
    rows, cols, vals = [], [], []
    others = np.arange(N)
    for e, (u, v) in enumerate(dmg.edges):
        for a, b in ((u, v), (v, u)):
            ok1 = others[safe[1][e] & ~hit[e]]  # gripper 1 slides a -> b, gripper 2 holds at m
            rows.append(a * N + ok1), cols.append(b * N + ok1), vals.append(np.full(len(ok1), obs.costs[e]))
            ok2 = others[safe[2][e] & ~hit[e]]  # gripper 2 slides a -> b, gripper 1 holds at m
            rows.append(ok2 * N + a), cols.append(ok2 * N + b), vals.append(np.full(len(ok2), obs.costs[e]))
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    G = csr_matrix((vals, (rows, cols)), shape=(N * N, N * N))
    # goal pairs, independently of dmgplan.gait.planner
    j_star = solve(prob, "grid").J
    w = prob.weights
    gp = dmg.grasp_points
    goals = []
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            if cost(gp[a], gp[b], p_com, w) <= j_star + tolerance * (w.alpha + w.beta):
                for x, y in ((a, b), (b, a)):
                    ww = grasp_wrenches(gp[x], gp[y], p_com, f_com)
                    if ww.force1 <= F and ww.force2 <= F and ww.torque <= T:
                        goals.append(x * N + y)
    s = prob.start[1] * N + prob.start[2]
    dist = dijkstra(G, directed=True, indices=s)
    return float(dist[goals].min()), G.nnz


@pytest.mark.parametrize("com,mode,lim,start", [
    ([-0.06, 0.0], "force", Limits(4.9, 0.3), None),
    ([0.05, 0.03], "force", Limits(4.9, 0.3), None),
    ([0.014, 0.0], "torque", Limits(4.9, 0.12), None),
    # both grippers start on the left edge: gripper 2 must pass gripper 1 (collisions prune slides)
    ([0.014, 0.0], "torque", Limits(50.0, 5.0), ([-0.126, 0.03], [-0.126, 0.09])),
])
def test_optimal_against_brute_force_on_the_full_product_graph(tray, dmg20, com, mode, lim, start):
    start = None if start is None else [dmg20.nearest_node(p) for p in start]
    gps = {s: GaitPlanner(tray, dmg20, options=GaitOptions(mode=mode, limits=lim, solver=s), start=start)
           for s in ("astar", "dijkstra")}
    if start is not None:
        # the search prunes slides into the other gripper but not turns in place: the optimal gait's
        # first turn sweeps gripper 2's palm through gripper 1, and the planner refuses it (exit 1)
        for gp in gps.values():
            with pytest.raises(InfeasibleError, match="turning in place .* hits gripper 1"):
                gp.plan(com, MASS)
        return
    res = {s: gp.plan(com, MASS) for s, gp in gps.items()}
    ref, nnz = brute_force_cost(tray, dmg20, gps["astar"], com, mode, lim, GaitOptions().tolerance, start)
    assert nnz > 1000  # the whole pruned product graph of 66 x 66 states
    if start is not None:
        assert res["astar"]["search"]["pruned"]["collision"] > 0
    for r in res.values():
        assert r["gait"]["cost"] == pytest.approx(ref, abs=1e-9)
        assert r["search"]["optimal"]
        check_gait(dmg20, r)
    assert res["astar"]["search"]["expanded"] <= res["dijkstra"]["search"]["expanded"]


def test_astar_and_dijkstra_agree_on_10mm(tray, dmg10):
    for com, mode in (([0.05, 0.04], "torque"), ([0.06, 0.0], "torque")):
        a = GaitPlanner(tray, dmg10, options=GaitOptions(mode=mode)).plan(com, MASS)
        d = GaitPlanner(tray, dmg10, options=GaitOptions(mode=mode, solver="dijkstra")).plan(com, MASS)
        assert a["gait"]["cost"] == pytest.approx(d["gait"]["cost"], abs=1e-12)
        assert a["search"]["expanded"] < d["search"]["expanded"]


def test_lazy_collision_search_matches_the_mdp_shortest_path(tray, dmg20):
    """dmgplan.control.learning.shortest_path on the pruned MDP (collisions checked eagerly) gives the
    same cost as the lazy A*."""
    com, lim = [-0.06, 0.0], Limits(4.9, 0.3)
    gp = GaitPlanner(tray, dmg20, options=GaitOptions(mode="force", limits=lim))
    res = gp.plan(com, MASS)
    prob = problem(tray, dmg20, com, "force")
    space = gp.space(prob.p_com, prob.f_com)
    goal = gp._safe_goals(space, goal_pairs(prob))
    start = (prob.start[1], prob.start[2])
    mdp = pruned_mdp(space, TrayGaitMDP(space, start, goal.pairs))
    ref = shortest_path(mdp, start, cost=lambda s, a, s2: a.cost if isinstance(a, Slide) else 0.0)
    assert ref.cost == pytest.approx(res["gait"]["cost"], abs=1e-12)
    assert all(isinstance(a, Slide) for a in ref.actions)


# ---------------------------------------------------------------------------- SARSA
def test_sarsa_returns_a_valid_gait_with_a_fixed_seed(tray, dmg20):
    com, lim = [-0.06, 0.0], Limits(4.9, 0.3)
    opts = GaitOptions(mode="force", limits=lim, solver="sarsa", seed=0, sarsa=SarsaOptions(episodes=40))
    a = GaitPlanner(tray, dmg20, options=opts).plan(com, MASS)
    b = GaitPlanner(tray, dmg20, options=opts).plan(com, MASS)
    assert a["gait"]["slides"] == b["gait"]["slides"]  # seeded: reproducible
    assert not a["search"]["optimal"] and a["search"]["info"]["approximate"]
    check_gait(dmg20, a)
    exact = GaitPlanner(tray, dmg20, options=GaitOptions(mode="force", limits=lim)).plan(com, MASS)
    assert a["gait"]["cost"] >= exact["gait"]["cost"] - 1e-12
    assert a["balance"]["after"]["J"] <= a["goal"]["J_max"] + 1e-12


# ---------------------------------------------------------------------------- JSON
def test_json_validates_against_the_schema(schema, force_gait, tray, dmg20):
    import jsonschema
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.validate(json.loads(dumps(force_gait)), schema)
    assert force_gait["schema"] == "dmgplan.gait/1"
    for solver in ("dijkstra", "sarsa"):
        g = GaitPlanner(tray, dmg20, options=GaitOptions(mode="force", limits=Limits(4.9, 0.3), solver=solver,
                                                        sarsa=SarsaOptions(episodes=20))).plan([-0.06, 0.0], MASS)
        jsonschema.validate(json.loads(dumps(g)), schema)
    empty = GaitPlanner(tray, dmg20).plan([0.014, -0.01], MASS)  # the start is already balanced
    assert empty["gait"]["n_slides"] == 0 and empty["gait"]["runs"] == []
    jsonschema.validate(json.loads(dumps(empty)), schema)


def test_bad_options_are_input_errors(tray, dmg20):
    for kw in ({"goal": "nowhere"}, {"solver": "bfs"}, {"tolerance": -1.0}, {"check_spacing": 0.01},
               {"max_expansions": 0}, {"limits": Limits(0.0, 0.3)}):
        with pytest.raises(InputError):
            GaitPlanner(tray, dmg20, options=GaitOptions(**kw))
    with pytest.raises(InputError, match="far outside the tray"):
        GaitPlanner(tray, dmg20).plan([3.0, 0.0], MASS)


# ---------------------------------------------------------------------------- CLI
def _run(args):
    return CliRunner().invoke(app, ["gait", *args])


def test_cli_writes_the_gait(tmp_path, dmg10_file, schema):
    import jsonschema

    out = tmp_path / "gait.json"
    r = _run(["--com", "-0.03", "0.03", "--mass", "0.35", "--mode", "force", "--goal", "targets", "--dmg", str(dmg10_file),
              "--compare-plan", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    g = json.loads(out.read_text())
    jsonschema.validate(g, schema)
    # the balance plan's poses over a limit, counted here from its (verified) wrench profile
    tray = Tray.load()
    plan = Planner(tray, DMG.load(dmg10_file), options=PlanOptions(mode="force")).plan([-0.03, 0.03], 0.35)
    lim = g["limits"]
    f = np.asarray(plan["wrench_profile"]["force_N"]).reshape(-1, 2)
    over = int(((f > lim["force_N"]).any(axis=1) | (np.asarray(plan["wrench_profile"]["torque_Nm"]) > lim["torque_Nm"])).sum())
    assert over > 0 and g["limit_violations"] == [] and g["plan_comparison"]["limit_violations"] == over
    assert len(lines) == 1 and f"gait of {len(g['gait']['slides'])} slides" in lines[0]
    assert f"the balance plan: {over} poses over a limit" in lines[0]


def test_cli_stdout_quiet_and_options(dmg10_file):
    r = _run(["--com-mm", "50", "40", "--mass", "0.35", "--dmg", str(dmg10_file), "--start", "9", "257",
              "--limit-force", "6", "--limit-torque", "0.4", "--solver", "dijkstra", "--quiet"])
    assert r.exit_code == 0, r.output
    assert r.stderr == ""
    g = json.loads(r.stdout)
    assert g["limits"] == {"force_N": 6.0, "torque_Nm": 0.4} and g["search"]["solver"] == "dijkstra"
    assert g["com"][:2] == pytest.approx([0.05, 0.04])


def test_cli_builds_the_dmg_into_the_cache():
    r = _run(["--com", "0.05", "0.04", "--mass", "0.35", "--step", "20", "--angle-step", "20"])
    assert r.exit_code == 0, r.output
    assert "DMG built" in r.stderr and json.loads(r.stdout)["dmg"]["nodes"] > 0


def test_cli_no_safe_gait_exits_1_with_the_reason(dmg10, dmg10_file):
    n1, n2 = dmg10.nearest_node([-0.131, -0.095]), dmg10.nearest_node([0.159, -0.095])
    r = _run(["--com", "0.014", "0", "--mass", "0.35", "--dmg", str(dmg10_file), "--start", str(n1), str(n2),
              "--limit-force", "2.633", "--limit-torque", "0.5005"])
    assert r.exit_code == 1
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("dmgplan: error: no safe gait: every slide from the start")
    r = _run(["--com", "0.10", "0.06", "--mass", "0.35", "--dmg", str(dmg10_file), "--quiet"])
    assert r.exit_code == 1 and "already exceed the torque limit" in r.stderr


@pytest.mark.parametrize("args", [
    ["--com", "0.05", "--mass", "0.35"],
    ["--mass", "0.35"],
    ["--com", "0.05", "0.04", "--solver", "bfs"],
    ["--com", "0.05", "0.04", "--goal", "nowhere"],
    ["--com", "0.05", "0.04", "--mode", "weight"],
    ["--com", "0.05", "0.04", "--limit-force", "-1"],
    ["--com", "0.05", "0.04", "--tolerance", "-1"],
    ["--com", "0.05", "0.04", "--start", "9.5", "257"],
    ["--com", "0.05", "0.04", "--mass", "0.35", "--start", "9", "99999"],
    ["--com", "0.05", "0.04", "--mass", "-2"],
])
def test_cli_bad_input_exits_2_with_one_line(args, dmg10_file):
    r = _run([*args, "--dmg", str(dmg10_file)])
    assert r.exit_code == 2, r.output
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: ") and "Traceback" not in r.stderr


def test_cli_subprocess(tmp_path, dmg10_file):
    out = tmp_path / "g.json"
    p = subprocess.run([DMGPLAN, "gait", "--com", "0.05", "0.04", "--mass", "0.35", "--dmg", str(dmg10_file),
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1
    g = json.loads(out.read_text())
    assert g["schema"] == "dmgplan.gait/1" and g["search"]["optimal"]
    p = subprocess.run([DMGPLAN, "gait", "--com", "0.05", "0.04", "--solver", "bfs", "--dmg", str(dmg10_file)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == "" and len(p.stderr.strip().splitlines()) == 1
