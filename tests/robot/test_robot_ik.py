"""IK and joint trajectories on the bundled YuMi: round trips, a pose on a joint limit, continuity,
limits, timing, re-sampling, an unreachable tray pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan.errors import InfeasibleError, InputError  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot import yumi  # noqa: E402
from dmgplan.robot.ik import ArmSolver, IkOptions  # noqa: E402
from dmgplan.robot.joints import JointsOptions, plan_joints  # noqa: E402
from dmgplan.robot.model import RobotModel, xyz_rpy_matrix  # noqa: E402
from dmgplan.robot.path import resample_plan  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    T = xyz_rpy_matrix(yumi.tool_offset(0.0025))
    return RobotModel(yumi.urdf_path(), (yumi.EE["right"], yumi.EE["left"]), (T, T))


@pytest.fixture(scope="module")
def main_plan(dmg5):
    """The README's main plan: COM (0.05, 0.02) m, 0.25 kg of objects."""
    return Planner(Tray.load(), dmg5).plan((0.05, 0.02), 0.25)


@pytest.fixture(scope="module")
def result(main_plan):
    return plan_joints(main_plan)


def _angle(R):
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))


def test_ik_round_trips_on_random_reachable_poses(robot):
    rng = np.random.default_rng(3)
    for k in (1, 2):
        ch = robot.chains[k - 1]
        solver = ArmSolver(robot, k, IkOptions())
        for _ in range(10):
            q_true = robot.full_q(*(rng.uniform(0.8 * c.lower, 0.8 * c.upper) for c in robot.chains))
            T = robot.tool_pose(q_true, k)
            sols = solver.first_solutions(robot.rest.copy(), T)
            assert sols, "a pose made by FK must be solvable"
            q = robot.rest.copy()
            q[ch.idx] = sols[0]
            M = robot.tool_pose(q, k)
            assert np.linalg.norm(M[:3, 3] - T[:3, 3]) < 1e-5
            assert _angle(M[:3, :3].T @ T[:3, :3]) < 1e-4
            assert np.all(sols[0] >= ch.lower - 1e-12) and np.all(sols[0] <= ch.upper + 1e-12)


def test_random_restarts_reach_poses_the_middle_and_rest_starts_miss_and_keep_the_largest_margin(robot):
    # poses made by FK of random configurations (so a solution exists) near the joint limits
    rng = np.random.default_rng(7)
    ch = robot.chains[0]
    single, restarted = ArmSolver(robot, 1, IkOptions(restarts=0)), ArmSolver(robot, 1, IkOptions())
    missed = 0
    for _ in range(30):
        q1 = rng.uniform(ch.lower + 0.02 * (ch.upper - ch.lower), ch.upper - 0.02 * (ch.upper - ch.lower))
        T = robot.tool_pose(robot.full_q(q1, robot.rest[robot.chains[1].idx]), 1)
        few, many = single.first_solutions(robot.rest.copy(), T), restarted.first_solutions(robot.rest.copy(), T)
        assert many, "every pose made by FK is reached with the random restarts"
        margins = [float(np.min(ch.margin(q))) for q in many]
        assert margins == sorted(margins, reverse=True)                 # largest joint-limit margin first
        for q in many:                                                   # each one a solution of the pose
            M = robot.tool_pose(robot.full_q(q, robot.rest[robot.chains[1].idx]), 1)
            assert np.linalg.norm(M[:3, 3] - T[:3, 3]) < 1e-5
        missed += not few
        if few:
            assert margins[0] >= float(np.min(ch.margin(few[0]))) - 1e-12
    assert missed >= 1      # the two fixed starts alone leave some of these poses unsolved


def test_a_pose_with_a_joint_on_its_limit_is_reached_within_the_limits(robot):
    ch = robot.chains[0]
    q1 = 0.3 * (ch.lower + ch.upper) / 2 + np.array([0.2, -0.5, 0.3, -0.6, 0.4, 0.5, 0.2])
    q1[1] = ch.upper[1]                      # yumi_joint_2_r on its upper limit (43.5 deg)
    q_true = robot.full_q(q1, robot.rest[robot.chains[1].idx])
    T = robot.tool_pose(q_true, 1)
    q0 = q_true.copy()
    q0[ch.idx] = q1 + 0.05                   # warm start near it, as along a path
    qa, ep, ea = ArmSolver(robot, 1).solve(q0, T, 200)
    assert ep < 1e-5 and ea < 1e-4
    assert np.all(qa <= ch.upper + 1e-12) and np.all(qa >= ch.lower - 1e-12)


def test_a_pose_reached_on_a_joint_limit_is_moved_off_it_in_the_null_space(robot):
    # the same pose, solved from the configuration that reaches it with yumi_joint_2_r on its limit: the
    # arm's seventh joint leaves a self-motion, along which the solver moves the joint off the limit (pushing
    # that joint alone along the null space for 2000 steps gets it 0.027 rad off, no more)
    ch = robot.chains[0]
    q1 = 0.3 * (ch.lower + ch.upper) / 2 + np.array([0.2, -0.5, 0.3, -0.6, 0.4, 0.5, 0.2])
    q1[1] = ch.upper[1]
    q_true = robot.full_q(q1, robot.rest[robot.chains[1].idx])
    assert float(np.min(ch.margin(q1))) == 0.0
    T = robot.tool_pose(q_true, 1)
    qa, ep, ea = ArmSolver(robot, 1).solve(q_true, T, 200)
    M = robot.tool_pose(robot.full_q(qa, robot.rest[robot.chains[1].idx]), 1)
    assert np.linalg.norm(M[:3, 3] - T[:3, 3]) < 1e-5 and _angle(M[:3, :3].T @ T[:3, :3]) < 1e-4
    assert float(np.min(ch.margin(qa))) > 0.01     # this pose's self-motion allows about 0.027 rad (found by hand)
    # without the push (a zone of zero) the solver stops at once, on the limit
    qb, _, _ = ArmSolver(robot, 1, IkOptions(limit_zone=0.0)).solve(q_true, T, 200)
    assert float(np.min(ch.margin(qb))) == 0.0


def test_resampled_poses_are_at_most_1_mm_and_1_degree_apart(main_plan):
    path = resample_plan(main_plan)
    for k in (0, 1):
        P = path.poses[:, k]
        d = np.linalg.norm(np.diff(P[:, :3, 3], axis=0), axis=1)
        a = [_angle(P[i, :3, :3].T @ P[i + 1, :3, :3]) for i in range(len(P) - 1)]
        assert d.max() <= 1e-3 + 1e-12 and max(a) <= math.radians(1) + 1e-12
    # every plan sample is one of the re-sampled instants, with its pose
    for i, s in enumerate(main_plan["trajectory"]["samples"]):
        j = np.flatnonzero(path.plan_index == i)[-1]
        assert np.allclose(path.poses[j, s["gripper"] - 1, :3, 3], s["position"], atol=1e-12)
        assert path.t[j] == pytest.approx(s["t"])


def test_main_plan_fk_reproduces_every_pose(result):
    assert result.stats["position_error_m"] < 5e-4
    assert result.stats["angle_error_rad"] < math.radians(0.5)
    r = result.robot
    for i in range(0, len(result), 7):
        q = r.full_q(result.q1[i], result.q2[i])
        for k in (1, 2):
            M, T = r.tool_pose(q, k), result.targets[i, k - 1]
            assert np.linalg.norm(M[:3, 3] - T[:3, 3]) < 5e-4


def test_main_plan_is_continuous_within_limits_and_one_arm_at_a_time(result):
    r = result.robot
    for k, q in ((0, result.q1), (1, result.q2)):
        ch = r.chains[k]
        assert np.all(q >= ch.lower) and np.all(q <= ch.upper)
        assert np.max(np.abs(np.diff(q, axis=0))) < 0.05      # 1 mm / 1 deg apart: no branch flip
        dt = np.diff(result.t)
        v = np.abs(np.diff(q, axis=0))
        assert np.all(v <= ch.velocity * np.maximum(dt, 0)[:, None] + 1e-12)
    for i in range(1, len(result)):
        static = result.q2 if result.moving[i] == 1 else result.q1
        assert np.array_equal(static[i], static[i - 1])
    assert result.stats["joint_margin"]["value"] > 0.1
    assert np.all(np.diff(result.t) >= 0)


def test_document_names_everything(result):
    d = result.to_dict()
    assert d["schema"] == "dmgplan.joints/1"
    assert d["robot"]["urdf"] == str(yumi.urdf_path()) and len(d["robot"]["sha256"]) == 64
    assert d["robot"]["joints"]["1"][0] == "yumi_joint_1_r" and d["robot"]["joints"]["2"][-1] == "yumi_joint_6_l"
    assert d["tray_pose"]["position"] == list(yumi.DEFAULT_TRAY_POSE[:3])
    assert len(d["samples"]) == len(result) and len(d["samples"][0]["q1"]) == 7


def test_an_unreachable_tray_pose_is_refused_naming_gripper_and_sample(main_plan):
    with pytest.raises(InfeasibleError, match=r"gripper 1 .*cannot reach trajectory sample 0 .*residual"):
        plan_joints(main_plan, options=JointsOptions(tray_pose=(2.0, 0, 0.1, 0, 0, 0, 1)))


def test_a_bad_tray_pose_is_an_input_error(main_plan):
    with pytest.raises(InputError, match="unit quaternion"):
        plan_joints(main_plan, options=JointsOptions(tray_pose=(0.4, 0, 0.1, 0, 0, 0, 2)))


def test_a_path_that_starts_as_a_failed_one_gets_its_failure_without_being_solved(monkeypatch):
    """A straight path of gripper 1 pushed away from the robot 5 mm a pose fails where the arm runs out
    of reach (sample K). A later path of the same gripper from the same configuration whose first K + 1
    poses are those, bit for bit, gets the same failure with no IK iteration; one that differs by 1 nm
    before K, or stops before K, is solved (and a path solved whole is not solved again); the results are
    what a solver on a fresh robot computes."""
    T = xyz_rpy_matrix(yumi.tool_offset(0.0025))

    def fresh():
        return RobotModel(yumi.urdf_path(), (yumi.EE["right"], yumi.EE["left"]), (T, T))

    robot = fresh()
    q0 = robot.rest.copy()
    sols = ArmSolver(robot, 1).first_solutions(q0, robot.tool_pose(robot.full_q(
        0.5 * (robot.chains[0].lower + robot.chains[0].upper), robot.rest[robot.chains[1].idx]), 1))
    q0[robot.chains[0].idx] = sols[0]
    P0 = robot.tool_pose(q0, 1)
    away = np.r_[P0[:2, 3], 0.0] / np.linalg.norm(P0[:2, 3])

    def pose(d):
        M = P0.copy()
        M[:3, 3] += d * away
        return M

    out = [pose(0.005 * i) for i in range(200)]
    calls = []
    solve = ArmSolver.solve

    def counted(self, *a, **k):
        calls.append(1)
        return solve(self, *a, **k)

    monkeypatch.setattr(ArmSolver, "solve", counted)
    path, fail = ArmSolver(robot, 1).track(q0, out)
    assert path is None and 0 < fail.index < 199 and calls
    K = fail.index
    back = out[:K + 1] + [pose(0.005 * (K - i)) for i in range(1, 20)]  # the same first poses, then back
    calls.clear()
    assert ArmSolver(robot, 1).track(q0, back) == (None, fail) and not calls
    assert ArmSolver(fresh(), 1).track(q0, back) == (None, fail) and calls  # solved anew: the same failure
    nudged = list(back)
    nudged[K - 1] = nudged[K - 1].copy()
    nudged[K - 1][0, 3] += 1e-9
    calls.clear()
    ArmSolver(robot, 1).track(q0, nudged)
    assert calls
    calls.clear()
    path, none = ArmSolver(robot, 1).track(q0, out[:K])
    assert calls and none is None and path.shape == (K, len(robot.chains[0].idx))
    calls.clear()
    again, none = ArmSolver(robot, 1).track(q0, out[:K])  # solved whole before: its values, a copy
    assert not calls and none is None and np.array_equal(again, path) and again is not path
    again[:] = 0.0
    assert np.array_equal(ArmSolver(robot, 1).track(q0, out[:K])[0], path) and not calls
    assert np.array_equal(ArmSolver(fresh(), 1).track(q0, out[:K])[0], path) and calls
    calls.clear()
    calls.clear()
    ArmSolver(robot, 2).track(q0, [robot.tool_pose(q0, 2)] + out[1:K + 1])  # the other gripper: its own failures
    assert calls
