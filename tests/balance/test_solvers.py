"""Problem 1 of the wrench-balancing paper (dmgplan.balance.solvers): cost, solvers, target angle."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from dmgplan.balance.angles import target_angle
from dmgplan.balance.cost import cost, penalty_continuous, penalty_paper
from dmgplan.balance.problem import BalanceProblem, candidate_nodes, combined_com
from dmgplan.balance.solvers import SOLVERS, SlsqpSettings, solve, solve_grid, solve_grid_slsqp, solve_slsqp
from dmgplan.balance.weights import BalanceWeights
from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.geometry.arcs import arc_contains, arc_middle
from dmgplan.geometry.polygons import Region

PAPER_TOTAL_KG = 0.6  # tray + grippers + sensors (WB IV; docs/theory.md#paper-figures)
N_COMS = 32


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def random_coms(tray) -> np.ndarray:
    """32 COMs over the plate (m): x, y inside the footprint, z from the mid-plane up to 5 cm."""
    rng = np.random.default_rng(20240611)
    (x0, y0, _), (x1, y1, _) = tray.mesh.bounds
    n = N_COMS
    return np.stack([rng.uniform(x0 + 0.01, x1 - 0.01, n), rng.uniform(y0 + 0.01, y1 - 0.01, n),
                     tray.mid_plane_z + rng.uniform(0.0, 0.05, n)], axis=1)


# ---------------------------------------------------------------------------- scalar reference
def scalar_cost(p1, p2, pc, w: BalanceWeights, f_dir=None) -> float:
    """WB eq. 10-11 for one pair, in plain Python floats (independent of the vectorised code).

    With ``f_dir`` the torque term is ``|r_a x f_hat|^2`` (docs/theory.md#torque-cost-tilted-gravity),
    computed here as the squared cross product."""
    p1 = [float(v) for v in p1]
    p2 = [float(v) for v in p2]
    pc = [float(v) for v in pc]
    pr = [p2[k] - p1[k] for k in range(3)]
    nn = sum(v * v for v in pr)
    r1 = sum((pc[k] - p1[k]) * pr[k] for k in range(3)) / nn
    r2 = sum((p2[k] - pc[k]) * pr[k] for k in range(3)) / nn
    ra = [pc[k] - (r1 * p2[k] + r2 * p1[k]) for k in range(3)]
    n = math.sqrt(nn)
    if w.penalty == "paper":
        c = 0.0 if n > w.d_min else sum((v - w.d_min) ** 2 for v in pr)
    else:
        c = (w.d_min - n) ** 2 if n < w.d_min else 0.0
    if f_dir is None:
        torque = sum(v * v for v in ra)
    else:
        fn = math.sqrt(sum(float(v) ** 2 for v in f_dir))
        u = [float(v) / fn for v in f_dir]
        x = [ra[1] * u[2] - ra[2] * u[1], ra[2] * u[0] - ra[0] * u[2], ra[0] * u[1] - ra[1] * u[0]]
        torque = sum(v * v for v in x)
    return w.alpha * (r1 - r2) ** 2 + w.beta * torque + w.gamma * c


def brute_force(dmg: DMG, c1, c2, pc, w: BalanceWeights, f_dir=(0.0, 0.0, -1.0)) -> tuple[float, int, int]:
    gp = dmg.grasp_points.tolist()
    best = (math.inf, -1, -1)
    for i in c1.tolist():
        for j in c2.tolist():
            v = scalar_cost(gp[i], gp[j], pc, w, f_dir)
            if v < best[0]:
                best = (v, i, j)
    return best


# ---------------------------------------------------------------------------- cost
def test_cost_hand_derived_long_grasp():
    # p_r = (1, 0, 0); r1' = 0.25, r2' = 0.75; r_a = (0, 0.5, 0); |p_r| = 1 > d_min
    p1, p2, pc = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.25, 0.5, 0.0]
    w = BalanceWeights.preset("both")
    assert cost(p1, p2, pc, w) == pytest.approx(10 * 0.25 + 100 * 0.25)
    assert cost(p1, p2, pc, BalanceWeights.preset("force")) == pytest.approx(2.5)
    assert cost(p1, p2, pc, BalanceWeights.preset("torque")) == pytest.approx(25.0)


def test_cost_hand_derived_close_grasps_both_penalties():
    # |p_r| = 0.1 < d_min = 0.15: r1' = r2' = 0.5, r_a = (0, 0.02, 0)
    p1, p2, pc = [0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.05, 0.02, 0.0]
    cont = BalanceWeights.preset("torque")
    paper = BalanceWeights.preset("torque", penalty="paper")
    # continuous: (0.15 - 0.1)^2 = 0.0025; paper: |(0.1, 0, 0) - 0.15 (1, 1, 1)|^2 = 0.0475
    assert cost(p1, p2, pc, cont) == pytest.approx(100 * 4e-4 + 1000 * 0.0025)
    assert cost(p1, p2, pc, paper) == pytest.approx(100 * 4e-4 + 1000 * 0.0475)


def test_cost_units_com_above_the_grasp_line():
    # COM 3 cm above the middle of a 0.3 m grasp: r_a = (0, 0, 0.03) m, balanced forces
    w = BalanceWeights.preset("both")
    assert cost([0, 0, 0], [0.3, 0, 0], [0.15, 0, 0.03], w) == pytest.approx(100 * 0.03**2)


def test_cost_is_vectorised_and_matches_scalar():
    rng = np.random.default_rng(0)
    p1 = rng.uniform(-0.2, 0.2, (4, 5, 3))
    p2 = rng.uniform(-0.2, 0.2, (4, 5, 3))
    pc = rng.uniform(-0.1, 0.1, 3)
    for w in (BalanceWeights.preset("both"), BalanceWeights.preset("both", penalty="paper")):
        J = cost(p1, p2, pc, w)
        assert J.shape == (4, 5)
        ref = np.array([[scalar_cost(p1[i, j], p2[i, j], pc, w) for j in range(5)] for i in range(4)])
        np.testing.assert_allclose(J, ref, rtol=1e-12)
    # broadcasting (n1, 1, 3) x (1, n2, 3)
    J = cost(p1[:, :1], p2[:1, :], pc, w)
    assert J.shape == (4, 5)
    # a degenerate pair has no grasp line
    assert cost([0, 0, 0], [0, 0, 0], pc, w) == math.inf


def test_penalty_paper_jumps_at_dmin_continuous_does_not():
    d = 0.15
    u = np.array([1.0, 0.0, 0.0])
    eps = 1e-9
    below, at, above = u * (d - eps), u * d, u * (d + eps)
    # as printed: not zero at |p_r| = d_min, zero just above: a jump of |d (u - 1)|^2 = 2 d^2
    assert penalty_paper(above, d) == 0.0
    assert penalty_paper(at, d) == pytest.approx(2 * d * d)
    assert penalty_paper(below, d) == pytest.approx(2 * d * d)
    assert penalty_paper(below, d) - penalty_paper(above, d) > 0.04
    # continuous: zero on both sides of d_min and tends to 0 at it
    assert penalty_continuous(above, d) == 0.0
    assert penalty_continuous(at, d) == 0.0
    assert penalty_continuous(below, d) == pytest.approx(eps**2, abs=1e-20)
    assert penalty_continuous(u * 0.05, d) == pytest.approx(0.01)
    # vectorised
    assert penalty_continuous(np.stack([below, above, u * 0.05]), d).shape == (3,)


def test_weights_presets_and_validation():
    f, t, b = (BalanceWeights.preset(m) for m in ("force", "torque", "both"))
    assert (f.alpha, f.beta, t.alpha, t.beta, b.alpha, b.beta) == (10, 0, 0, 100, 10, 100)
    for w in (f, t, b, BalanceWeights()):
        assert (w.gamma, w.d_min, w.penalty) == (1000.0, 0.15, "continuous")
    assert BalanceWeights.preset("force", alpha=3.0, penalty="paper").to_dict()["alpha"] == 3.0
    with pytest.raises(InputError, match="mode"):
        BalanceWeights.preset("energy")
    with pytest.raises(InputError, match="beta"):
        BalanceWeights(beta=-1)
    with pytest.raises(InputError, match="d_min"):
        BalanceWeights(d_min=math.nan)
    with pytest.raises(InputError, match="penalty"):
        BalanceWeights(penalty="smooth")
    with pytest.raises(InputError, match="nothing to balance"):
        BalanceWeights(alpha=0, beta=0)


# ---------------------------------------------------------------------------- problem set-up
def test_combined_com():
    c = combined_com([0, 0, 0], 0.6, 0.2, [0.1, 0.05, 0.04])
    np.testing.assert_allclose(c, [0.025, 0.0125, 0.01])
    c2 = combined_com([0, 0, 0], 0.6, [0.2, 0.2], [[0.1, 0, 0], [-0.1, 0, 0]])
    np.testing.assert_allclose(c2, [0, 0, 0], atol=1e-15)
    with pytest.raises(InputError):
        combined_com([0, 0, 0], 0.0, 0.2, [0, 0, 0])
    with pytest.raises(InputError):
        combined_com([0, 0, math.nan], 0.6, 0.2, [0, 0, 0])
    with pytest.raises(InputError):
        combined_com([0, 0, 0], 0.6, -0.1, [0, 0, 0])


@pytest.mark.parametrize("com", [[math.nan, 0.0], [0.0, math.inf], [0.0, 0.0, -math.inf], [0.1]])
def test_bad_com_is_input_error(dmg10, tray, com):
    with pytest.raises(InputError, match="COM"):
        BalanceProblem.create(dmg10, tray, com)


@pytest.mark.parametrize("mass", [0.0, -0.3, math.nan, math.inf])
def test_bad_mass_is_input_error(dmg10, tray, mass):
    with pytest.raises(InputError, match="mass"):
        BalanceProblem.create(dmg10, tray, [0.0, 0.0], mass_total=mass)
    ok = BalanceProblem.create(dmg10, tray, [0.0, 0.0])
    with pytest.raises(InputError, match="mass"):
        BalanceProblem(ok.dmg, tray, ok.p_com, mass, ok.f_com, ok.weights, ok.regions, ok.start)


def test_default_problem(dmg10, tray):
    p = BalanceProblem.create(dmg10, tray, [0.05, 0.02])
    assert p.p_com[2] == pytest.approx(tray.mid_plane_z)
    assert p.mass_total == pytest.approx(tray.config.mass)
    np.testing.assert_allclose(p.f_com, [0, 0, -tray.config.mass * 9.80665])
    assert p.weights.mode == "torque"
    sp = tray.start_points()
    for i in (1, 2):
        assert p.start[i] == dmg10.nearest_node(sp[i])
        gp = dmg10.grasp_points[p.candidates[i]]
        assert tray.config.regions[i].contains(gp[:, :2]).all()
        assert len(p.candidates[i]) > 10
    # starts given as node ids or points
    q = BalanceProblem.create(dmg10, tray, [0.05, 0.02], start=[p.start[2], sp[1]])
    assert q.start == {1: p.start[2], 2: p.start[1]}


def test_candidates_stay_in_the_start_component():
    # two components: nodes 0-1 (component 0), nodes 2-3 (component 1), all inside the region
    pos = np.array([[0.0, 0.0, 0.005], [0.01, 0.0, 0.005], [0.0, 0.01, 0.005], [0.01, 0.01, 0.005]])
    nrm = np.tile([0.0, 0.0, 1.0], (4, 1))
    d = DMG(pos, nrm, np.full(4, 0.005), np.zeros(4), np.full(4, 1.0), [0, 0, 1, 1], np.arange(4),
            [[0, 1], [2, 3]], [0.01, 0.01], [0.5, 0.5], [0.01, 0.01])
    region = Region.rectangle(-0.05, -0.05, 0.05, 0.05)
    assert candidate_nodes(d, region, 0, 1).tolist() == [0, 1]
    assert candidate_nodes(d, region, 3, 2).tolist() == [2, 3]
    far = Region.rectangle(1.0, 1.0, 1.1, 1.1)
    with pytest.raises(InfeasibleError, match="gripper 2.*region 2"):
        candidate_nodes(d, far, 0, 2)
    only_comp1 = Region.rectangle(-0.005, 0.005, 0.02, 0.02)
    with pytest.raises(InfeasibleError, match="gripper 1.*component 0"):
        candidate_nodes(d, only_comp1, 0, 1)


def test_empty_region_on_the_tray_is_infeasible(dmg10, tray):
    regs = dict(tray.config.regions)
    regs[2] = Region.rectangle(0.5, 0.5, 0.6, 0.6)  # off the tray
    with pytest.raises(InfeasibleError, match="gripper 2"):
        BalanceProblem.create(dmg10, tray, [0.0, 0.0], regions=regs)


# ---------------------------------------------------------------------------- solvers
@pytest.mark.parametrize("mode", ["force", "torque", "both"])
def test_grid_equals_brute_force(dmg10, tray, random_coms, mode):
    w = BalanceWeights.preset(mode)
    for com in random_coms:
        p = BalanceProblem.create(dmg10, tray, com, mass_total=PAPER_TOTAL_KG, weights=w)
        g = solve_grid(dmg10, p.candidates[1], p.candidates[2], p.p_com, p.f_com, w)
        jb, i, j = brute_force(dmg10, p.candidates[1], p.candidates[2], p.p_com, w)
        # |r_a x f_hat|^2 as |r_a|^2 - (r_a . f_hat)^2 (the code) and as a cross product (here) differ
        # by round-off of order 1e-16 |r_a|^2: abs 1e-12 (a torque arm of 1e-7 m at beta = 100)
        assert g.J == pytest.approx(jb, rel=1e-9, abs=1e-12)
        # the grid's pair is a brute-force optimum too (ties allowed)
        assert scalar_cost(dmg10.grasp_points[g.node1], dmg10.grasp_points[g.node2], p.p_com, w, p.f_com) == pytest.approx(
            jb, rel=1e-9, abs=1e-12)
        assert g.node1 in p.candidates[1] and g.node2 in p.candidates[2]


def test_grid_equals_brute_force_paper_penalty_close_regions(dmg10, tray):
    # regions next to each other so that the separation penalty (and its jump) is active
    regs = {1: Region.rectangle(-0.136, -0.1, 0.0, 0.1), 2: Region.rectangle(0.0, -0.1, 0.164, 0.1)}
    rng = np.random.default_rng(7)
    for penalty in ("paper", "continuous"):
        w = BalanceWeights.preset("both", penalty=penalty)
        for _ in range(4):
            com = [rng.uniform(-0.1, 0.1), rng.uniform(-0.08, 0.08), tray.mid_plane_z]
            p = BalanceProblem.create(dmg10, tray, com, weights=w, regions=regs, start=[[-0.12, 0], [0.15, 0]])
            g = solve(p, "grid")
            jb, _, _ = brute_force(dmg10, p.candidates[1], p.candidates[2], p.p_com, w)
            assert g.J == pytest.approx(jb, rel=1e-9, abs=1e-15)


def test_balancing_reduces_errors_relative_to_start(dmg10, tray, random_coms):
    strict = {"torque": 0, "force": 0}
    for com in random_coms:
        for mode, key in (("torque", "torque_error_Nm"), ("force", "force_error_N")):
            p = BalanceProblem.create(dmg10, tray, com, mass_total=PAPER_TOTAL_KG, mode=mode)
            before = p.evaluate(p.start[1], p.start[2])
            r = solve(p)
            after = p.evaluate(r.node1, r.node2)
            assert after[key] == pytest.approx(getattr(r, key), abs=1e-12)
            assert after["J"] <= before["J"] + 1e-12
            assert after[key] <= before[key] + 1e-9
            if before[key] > (0.02 if mode == "torque" else 0.2):
                assert after[key] < before[key] - 1e-3
                strict[mode] += after[key] < 0.5 * before[key]
    # most random COMs start unbalanced, and most of those are more than halved
    assert strict["torque"] >= N_COMS // 2 and strict["force"] >= N_COMS // 2


def test_grid_slsqp_never_worse_than_grid(dmg10, tray, random_coms):
    for mode in ("force", "torque", "both"):
        for com in random_coms[:12]:
            p = BalanceProblem.create(dmg10, tray, com, mass_total=PAPER_TOTAL_KG, mode=mode)
            g = solve(p, "grid")
            gs = solve(p, "grid+slsqp")
            assert gs.J <= g.J + 1e-12
            assert gs.J_continuous <= g.J + 1e-12
            for i, c in ((1, gs.p1), (2, gs.p2)):
                assert p.regions[i].signed_distance(c[:2]) <= 1e-6


def test_slsqp_alone_can_land_in_a_worse_local_optimum(dmg10, tray):
    """A COM near a short edge, on the line through the start grasps, in force mode.

    The regions are symmetric about that line, so the two mirror optima (grasp line tilted up or
    down) are equally good, and SLSQP started on the line sees no gradient across it: it stays at
    the symmetric saddle. The grid finds a mirror optimum.
    """
    p0 = BalanceProblem.create(dmg10, tray, [0.0, 0.0], mass_total=PAPER_TOTAL_KG, mode="force")
    gp = dmg10.grasp_points
    y_line = 0.5 * (gp[p0.start[1], 1] + gp[p0.start[2], 1])
    found = []
    for x in (0.16, 0.155, 0.15, -0.13, -0.125):  # deterministic scan; the first one already fails
        p = p0.with_com([x, y_line, tray.mid_plane_z])
        g, s = solve(p, "grid"), solve(p, "slsqp")
        if s.J > g.J + 1.0:
            found.append((x, g, s, solve(p, "grid+slsqp")))
    assert found, "expected SLSQP to stall at the symmetric saddle for a COM on the start line"
    x, g, s, gs = found[0]
    assert x == 0.16
    assert s.J_continuous > g.J + 1.0  # worse even before snapping: a local solution, not a snap loss
    assert s.force_error_N > g.force_error_N + 0.5
    assert gs.J == pytest.approx(g.J)


def test_solver_results_report_and_serialise(dmg10, tray):
    p = BalanceProblem.create(dmg10, tray, [0.04, 0.025], mass_total=PAPER_TOTAL_KG, mode="both")
    for name in SOLVERS:
        r = solve(p, name)
        assert r.name == name
        assert r.time_s > 0 and r.iterations >= 1 and r.pairs_evaluated >= 1
        assert r.p1.shape == (3,) and r.p2.shape == (3,)
        ev = p.evaluate(r.node1, r.node2)
        assert r.J == pytest.approx(ev["J"])
        assert r.force_error_N == pytest.approx(ev["force_error_N"])
        assert r.torque_error_Nm == pytest.approx(ev["torque_error_Nm"])
        d = json.loads(json.dumps(r.to_dict()))
        assert d["node1"] == r.node1 and d["name"] == name
    with pytest.raises(InputError, match="solver"):
        solve(p, "newton")
    # the functional API agrees with the dispatcher
    assert solve_slsqp(p).nodes == solve(p, "slsqp").nodes
    assert solve_slsqp(p, SlsqpSettings(k=3)).nodes == solve(p, "slsqp", k=3).nodes
    assert solve_grid_slsqp(p).J == pytest.approx(solve(p, "grid").J)


def test_paper_figures_torque_balancing(dmg10, tray):
    """WB IV (docs/theory.md#paper-figures): with about 0.6 kg on the arms and typical objects, torque balancing drives the
    torque error to near zero while the force error may rise; balancing both (the paper's
    successful force balancing) lowers both."""
    rng = np.random.default_rng(11)
    rows = {"torque": [], "both": []}
    for _ in range(20):
        om = rng.uniform(0.1, 0.3)  # a mug, a small box
        oc = [rng.uniform(-0.08, 0.12), rng.uniform(-0.07, 0.07), 0.005 + rng.uniform(0.02, 0.06)]
        com = combined_com(tray.com, PAPER_TOTAL_KG, om, oc)
        for mode in rows:
            p = BalanceProblem.create(dmg10, tray, com, mass_total=PAPER_TOTAL_KG + om, mode=mode)
            b = p.evaluate(p.start[1], p.start[2])
            r = solve(p)
            rows[mode].append((b["force_error_N"], b["torque_error_Nm"], r.force_error_N, r.torque_error_Nm))
    t = np.array(rows["torque"])
    both = np.array(rows["both"])
    # before: of the order of the paper's 1 N and 0.15 N m
    assert 0.3 < t[:, 0].mean() < 3.0 and 0.03 < t[:, 1].mean() < 0.3
    # torque balancing: |tau_e| near zero for every run
    assert t[:, 3].max() < 0.005
    # balancing both: both errors fall on average
    assert both[:, 2].mean() < both[:, 0].mean() and both[:, 3].mean() < both[:, 1].mean()


# ---------------------------------------------------------------------------- target angle
def test_target_angle_is_normal_to_the_edge(dmg10, tray):
    p = BalanceProblem.create(dmg10, tray, [0.0, 0.0])
    for i, expected in ((1, math.pi), (2, 0.0)):  # left edge: point along -x; right edge: +x
        n = p.start[i]
        ta = target_angle(dmg10, n, tray)
        assert ta.rule == "clearance"
        assert abs(math.remainder(ta.angle - expected, 2 * math.pi)) < 1e-9
        assert arc_contains(dmg10.arc_start[n], dmg10.arc_end[n], ta.angle)
        assert ta.clearance_m > 0.0
        mid = target_angle(dmg10, n, tray, rule="middle")
        assert mid.rule == "middle" and mid.angle == pytest.approx(float(arc_middle(dmg10.arc_start[n], dmg10.arc_end[n])))
        assert mid.clearance_m <= ta.clearance_m + 1e-9
    # without a tray the clearance rule cannot apply: the middle, and it says so
    assert target_angle(dmg10, p.start[1], None).rule == "middle"
    with pytest.raises(InputError, match="rule"):
        target_angle(dmg10, p.start[1], tray, rule="random")


def test_target_angle_on_solver_targets_and_obstacles(dmg10, tray, random_coms):
    for com in random_coms[:8]:
        p = BalanceProblem.create(dmg10, tray, com, mass_total=PAPER_TOTAL_KG)
        r = solve(p)
        for n in r.nodes:
            ta = target_angle(dmg10, n, tray)
            assert arc_contains(dmg10.arc_start[n], dmg10.arc_end[n], ta.angle, tol=1e-6)
            assert ta.clearance_m >= -1e-9
    # a box beside the gripper's best direction pushes the angle away from it
    n = p.start[1]
    free = target_angle(dmg10, n, tray)
    box = Obstacle.box(dmg10.positions[n] + [-0.04, 0.035, 0.0], [0.03, 0.03, 0.06])
    blocked = target_angle(dmg10, n, tray, obstacles=[box])
    assert blocked.clearance_m < free.clearance_m
    assert math.sin(blocked.angle) < -0.1  # the palm now points away from the box (towards -y)
    assert arc_contains(dmg10.arc_start[n], dmg10.arc_end[n], blocked.angle)


# ---------------------------------------------------------------------------- performance & hygiene
def test_5mm_problem_is_large_and_solved(tray):
    # the solver and target-angle times are measured in benchmarks/bench_balance.py (wall clock
    # belongs there, not in tests run under -n 2)
    dmg = build_dmg(tray, 0.005, math.radians(5))
    p = BalanceProblem.create(dmg, tray, [0.04, 0.025], mass_total=PAPER_TOTAL_KG, mode="both")
    assert len(p.candidates[1]) * len(p.candidates[2]) > 50_000
    assert solve(p, "grid+slsqp").J == pytest.approx(solve(p, "grid").J, rel=1e-12, abs=1e-15)


def test_library_is_quiet_and_cli_free(dmg10, tray, capsys):
    p = BalanceProblem.create(dmg10, tray, [0.04, 0.025])
    for name in SOLVERS:
        solve(p, name)
    target_angle(dmg10, p.start[1], tray)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    import dmgplan.balance.solvers as mod

    tree = ast.parse(Path(mod.__file__).read_text())
    names = {a.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names}
    names |= {(node.module or "").split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert "typer" not in names and "rich" not in names
    assert not any(isinstance(n, ast.Call) and getattr(n.func, "id", None) == "print" for n in ast.walk(tree))


def test_slsqp_with_a_non_convex_region(dmg10, tray):
    # an L-shaped region 1 (signed-distance constraint) and the usual rectangle for gripper 2
    L = Region.from_polygon([[-0.136, -0.1], [-0.08, -0.1], [-0.08, -0.06], [-0.101, -0.06], [-0.101, 0.1], [-0.136, 0.1]])
    regs = {1: L, 2: tray.config.regions[2]}
    p = BalanceProblem.create(dmg10, tray, [0.02, -0.05], regions=regs, mode="both")
    for name in SOLVERS:
        r = solve(p, name)
        assert r.node1 in p.candidates[1]
        assert L.signed_distance(r.p1[:2]) <= 1e-6
    assert solve(p, "grid+slsqp").J <= solve(p, "grid").J + 1e-12
