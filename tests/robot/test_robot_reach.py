"""Reachability-aware targets (``balance --robot yumi``, dmgplan.robot.reach): a reachable plan within the
tie-break slack (torque and force errors of WB eq. 9 recomputed here), re-checked by an independent joints
run and the checker; the planner passed in left as it was; a tray pose out of reach refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.check.joints import check_joints  # noqa: E402
from dmgplan.core.jsonio import dumps  # noqa: E402
from dmgplan.errors import InfeasibleError  # noqa: E402
from dmgplan.io.validate import validate_document  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import JointsOptions, plan_joints  # noqa: E402
from dmgplan.robot.reach import _candidate_pairs, reachable_plan  # noqa: E402

COM, MASS = (0.05, 0.02), 0.25
SLACK_NM, SLACK_N = 1e-3, 0.05          # the default tie-break slack (N m, N), as docs/theory.md#tie-break states


@pytest.fixture(scope="module")
def planner(dmg5):
    return Planner(Tray.load(), dmg5)


@pytest.fixture(scope="module")
def rplan(planner):
    return reachable_plan(planner, COM, MASS)


def _errors(p1, p2, p_com, f_com):
    """|tau_e| (N m) and |f_e| (N) of grasp pairs (WB eq. 3, 5, 9), written out here: ``r1'`` is where the
    COM projects on the grasp line, ``r_a`` the COM's offset from it, ``tau_e = r_a x f_com`` and
    ``f_e = (r1' - r2') f_com``. ``p1``, ``p2``: shape (..., 3) m."""
    p_r = p2 - p1
    r1 = np.einsum("...i,...i", p_com - p1, p_r) / np.einsum("...i,...i", p_r, p_r)
    r2 = 1.0 - r1
    r_a = p_com - (r1[..., None] * p2 + r2[..., None] * p1)
    return np.linalg.norm(np.cross(r_a, f_com), axis=-1), np.abs(r1 - r2) * np.linalg.norm(f_com)


def _penalty(p1, p2, w):
    """gamma c(p_r) with the continuous separation penalty (docs/theory.md#separation-penalty)."""
    assert w["penalty"] == "continuous"
    return w["gamma"] * np.maximum(w["d_min"] - np.linalg.norm(p2 - p1, axis=-1), 0.0) ** 2


def test_the_pairs_within_the_slack_are_those_of_the_tie_break_rule(planner, dmg5):
    plain = planner.plan(COM, MASS)
    gp = dmg5.grasp_points
    p_com, f_com = np.asarray(plain["com"]), np.asarray(plain["f_com_N"])
    opt = (plain["solver"]["result"]["node1"], plain["solver"]["result"]["node2"])
    prob = planner.problem(p_com, plain["mass"]["total_kg"])
    within, beyond, j_star = _candidate_pairs(prob, opt, planner.options.tie_tol)
    c1, c2 = np.asarray(prob.candidates[1]), np.asarray(prob.candidates[2])
    P1, P2 = gp[c1][:, None, :], gp[c2][None, :, :]
    t, f = _errors(P1, P2, p_com, f_com)
    t_opt, f_opt = (float(v) for v in _errors(gp[opt[0]], gp[opt[1]], p_com, f_com))
    pen_ok = _penalty(P1, P2, plain["weights"]) <= float(_penalty(gp[opt[0]], gp[opt[1]], plain["weights"])) + 1e-15
    eps = 1e-12                         # pairs this close to a slack's edge are left to round-off
    sure_in = (t <= t_opt + SLACK_NM - eps) & (f <= f_opt + SLACK_N - eps) & pen_ok
    sure_out = (t > t_opt + SLACK_NM + eps) | (f > f_opt + SLACK_N + eps) | ~pen_ok
    got = {(n1, n2) for n1, n2, _ in within}
    assert {(int(c1[i]), int(c2[j])) for i, j in zip(*np.nonzero(sure_in))} <= got
    assert not got & {(int(c1[i]), int(c2[j])) for i, j in zip(*np.nonzero(sure_out))}
    assert len(got) == plain["solver"]["tie_break"]["pairs_within"] and (opt[0], opt[1]) in got
    # ranked by least straight-line sliding from the starts (either assignment), as the tie-break: its pair first
    s1, s2 = gp[plain["start"]["1"]["node"]], gp[plain["start"]["2"]["node"]]
    def d(a, b):
        return np.linalg.norm(a - b)
    slide = [min(d(gp[a], s1) + d(gp[b], s2), d(gp[a], s2) + d(gp[b], s1)) for a, b, _ in within]
    assert slide == sorted(slide)
    assert [within[0][0], within[0][1]] == plain["solver"]["tie_break"]["nodes"]
    # beyond: every other pair, in increasing cost, none cheaper than the optimum
    assert len(within) + len(beyond) == np.isfinite(t).sum()
    costs = [J for *_, J in beyond]
    assert costs == sorted(costs) and costs[0] >= j_star - 1e-15


@pytest.mark.slow
def test_the_plan_is_reachable_within_the_slack_and_says_so(rplan, dmg5):
    rb = rplan["robot"]
    validate_document(rplan)
    assert rb["name"] == "yumi" and rb["tray_pose"]["position"] == [0.4, 0.0, 0.1]
    assert "within the tie-break slack" in rb["choice"]["rule"]
    assert rb["choice"]["slack"] == {"torque_Nm": SLACK_NM, "force_N": SLACK_N}
    # the chosen pair's torque and force errors, recomputed here, are within the slack of the optimum pair's
    gp = dmg5.grasp_points
    p_com, f_com = np.asarray(rplan["com"]), np.asarray(rplan["f_com_N"])
    n1, n2 = rplan["solver"]["tie_break"]["nodes"]
    o1, o2 = rplan["solver"]["result"]["node1"], rplan["solver"]["result"]["node2"]
    assert {rplan["targets"]["1"]["node"], rplan["targets"]["2"]["node"]} == {n1, n2}
    t, f = _errors(gp[n1], gp[n2], p_com, f_com)
    t_opt, f_opt = _errors(gp[o1], gp[o2], p_com, f_com)
    assert t <= t_opt + SLACK_NM + 1e-12 and f <= f_opt + SLACK_N + 1e-12
    assert rplan["solver"]["tie_break"]["torque_error_Nm"] == pytest.approx(t, abs=1e-12)
    assert rplan["solver"]["tie_break"]["force_error_N"] == pytest.approx(f, abs=1e-12)
    assert rb["choice"]["torque_error_gap_Nm"] == pytest.approx(t - t_opt, abs=1e-12)
    # an independent run of the joints on the plan reaches it with the margin recorded, and the checker agrees
    res = plan_joints(rplan)
    assert res.stats["joint_margin"]["value"] == pytest.approx(rb["joint_margin"]["value"], abs=1e-9)
    assert check_joints(rplan, res.to_dict()).ok
    assert rb["planner_pair"]["reachable"] is True
    # the paper tray has no node free at every angle: the planner's own directions, nothing gained
    assert rb["rotations"]["free_turns"] == [] and rb["rotations"]["variants"] == 1
    assert rb["rotations"]["margin_gain_rad"] == 0.0


def test_the_planner_passed_in_is_left_as_it_was(planner, rplan):
    plain = planner.plan(COM, MASS)
    before = dumps(plain, deterministic=True)
    nodes = {plain[k][g]["node"] for k in ("start", "targets") for g in ("1", "2")}
    nodes |= set(rplan["solver"]["tie_break"]["nodes"])      # the pair a reachable plan goes to
    angles = {n: planner.angle(n) for n in sorted(nodes)}
    rp = reachable_plan(planner, COM, MASS)
    assert {n: planner.angle(n) for n in angles} == angles
    assert all(a[1] != "reach" for a in angles.values())
    assert dumps(planner.plan(COM, MASS), deterministic=True) == before
    # and a second search gives the same plan: nothing of the first stayed behind
    assert rp["solver"]["tie_break"] == rplan["solver"]["tie_break"] and rp["targets"] == rplan["targets"]
    assert rp["robot"]["joint_margin"] == rplan["robot"]["joint_margin"]


def test_the_planner_hook_forces_the_pair_for_one_call(planner, dmg5):
    plain = planner.plan(COM, MASS)
    s1, s2 = plain["start"]["1"]["node"], plain["start"]["2"]["node"]
    pair = tuple(plain["solver"]["tie_break"]["solver_nodes"])      # the solver's optimum, not the tie-break's pair
    before = planner.angle(pair[0])
    forced = planner.plan(COM, MASS, targets=pair, target_angles={s1: 1.0, pair[0]: 0.5}, choice_note="a test's pair")
    validate_document(forced)
    tie = forced["solver"]["tie_break"]
    assert tie["nodes"] == list(pair) and tie["rule"] == "a test's pair"
    assert {forced["targets"]["1"]["node"], forced["targets"]["2"]["node"]} == set(pair)
    def untimed(r):
        return {k: v for k, v in r.items() if k != "time_s"}
    assert untimed(forced["solver"]["result"]) == untimed(plain["solver"]["result"])
    assert forced["start"] == plain["start"]                      # the starts keep their angles
    assert planner.angle(pair[0]) == before and planner.angle(s2) == (plain["start"]["2"]["angle"],
                                                                      plain["start"]["2"]["angle_rule"])


def test_a_tray_pose_out_of_reach_is_refused_naming_the_blocker(planner):
    pose = (1.5, 0.0, 0.1, 0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
    with pytest.raises(InfeasibleError, match="gripper 1's start grasp .* is out of reach .* no target pair"):
        reachable_plan(planner, COM, MASS, joints=JointsOptions(tray_pose=pose))


def test_cli_tray_pose_needs_robot():
    r = CliRunner().invoke(app, ["balance", "--com", "0.05", "0.02", "--tray-pose", "0.4", "0", "0.1", "0", "0", "0", "1"])
    assert r.exit_code == 2 and r.stderr.strip().startswith("dmgplan: error: --robot")
