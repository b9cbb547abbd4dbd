"""Two more robots than YuMi (Baxter and TALOS, shipped as data by example-robot-data), the checker's
own URDF chain evaluation against pinocchio, and the checker on good and tampered joints documents."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from dmgplan.check.joints import Urdf, chain_fk, check_joints  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot import yumi  # noqa: E402
from dmgplan.robot.joints import JointsOptions, RobotSpec, plan_joints  # noqa: E402


def _robots_dir() -> Path | None:
    """example-robot-data's ``share/example-robot-data/robots`` folder (the package ships data only)."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        parts = Path(f).parts
        if "example-robot-data" in parts and "robots" in parts:
            k = parts.index("robots")
            return Path(dist.locate_file(Path(*parts[:k + 1]))).resolve()
    return None


ROBOTS = _robots_dir()
H = math.pi / 2
# robot: URDF (under example-robot-data's robots folder), end-effectors of gripper 1 and 2, tool offset, tray pose
OTHERS = {
    "baxter": ("baxter_description/urdf/baxter.urdf", ("right_gripper", "left_gripper"), (0, 0, 0, 0, H, 0),
               (0.5, 0.0, 0.1, 0, 0, math.sqrt(0.5), math.sqrt(0.5))),
    "talos": ("talos_data/robots/talos_reduced.urdf", ("gripper_right_base_link", "gripper_left_base_link"),
              (0, 0, 0, 0, -H, 0), (0.5, 0.0, 0.3, 0, 0, math.sqrt(0.5), math.sqrt(0.5))),
}
needs_robots = pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")


@pytest.fixture(scope="module")
def main_plan(dmg5):
    return Planner(Tray.load(), dmg5).plan((0.05, 0.02), 0.25)


@pytest.fixture(scope="module")
def yumi_doc(main_plan):
    return plan_joints(main_plan).to_dict()


@pytest.mark.parametrize("name", ["yumi", "baxter", "talos"])
def test_own_chain_evaluation_agrees_with_pinocchio(name):
    if name == "yumi":
        path, ee = yumi.urdf_path(), ("gripper_r_base", "gripper_l_base")
    else:
        if ROBOTS is None:
            pytest.skip("example-robot-data is not installed")
        path, ee = ROBOTS / OTHERS[name][0], OTHERS[name][1]
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    urdf = Urdf.parse(path)
    rng = np.random.default_rng(11)
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    for _ in range(20):
        q = rng.uniform(lo, hi)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        values = {model.names[j]: np.array([q[model.joints[j].idx_q]]) for j in range(1, model.njoints)}
        for frame in ee:
            M = data.oMf[model.getFrameId(frame)]
            F = chain_fk(urdf, frame, values, 1)[0]
            assert np.linalg.norm(F[:3, 3] - M.translation) < 1e-9
            assert np.allclose(F[:3, :3], M.rotation, atol=1e-9)


@needs_robots
@pytest.mark.parametrize("name", ["baxter", "talos"])
def test_any_urdf_with_two_end_effectors_follows_the_main_plan(name, main_plan):
    rel, ee, tool, pose = OTHERS[name]
    spec = RobotSpec(robot=None, urdf=str(ROBOTS / rel), ee=ee, tools=(tool, tool))
    res = plan_joints(main_plan, spec, JointsOptions(tray_pose=pose))
    doc = res.to_dict()
    assert res.stats["position_error_m"] < 5e-4 and res.stats["angle_error_rad"] < math.radians(0.5)
    report = check_joints(main_plan, doc)
    assert report.ok, report.to_dict()
    if name == "talos":
        # the torso is on both chains: held fixed and reported
        assert set(doc["robot"]["fixed_joints"]) == {"torso_1_joint", "torso_2_joint"}
        assert doc["robot"]["joints"]["1"][0] == "arm_right_1_joint" and len(doc["robot"]["joints"]["1"]) == 7
        assert not set(doc["robot"]["fixed_joints"]) & set(doc["robot"]["joints"]["1"] + doc["robot"]["joints"]["2"])
        from dmgplan.robot.formats import joints_csv

        assert "# held fixed (on both chains): torso_1_joint = 0, torso_2_joint = 0" in joints_csv(doc)
    else:
        assert doc["robot"]["joints"]["1"] == ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1",
                                               "right_w2"]


def test_the_checker_accepts_the_yumi_document(main_plan, yumi_doc):
    r = check_joints(main_plan, yumi_doc)
    assert r.ok, r.to_dict()
    assert {c["name"] for c in r.checks} == {"plan", "urdf", "chains", "limits", "speeds", "accelerations", "static_arm",
                                                "poses", "sampling"}


def _failed(plan, doc, **kw) -> set[str]:
    return {c["name"] for c in check_joints(plan, doc, **kw).checks if not c["ok"]}


def test_the_checker_catches_tampering(main_plan, yumi_doc, dmg5, tmp_path):
    d = copy.deepcopy(yumi_doc)
    d["samples"][5]["q1"][3] += 0.01                         # a joint off: the pose is missed (and the arm jumps)
    assert "poses" in _failed(main_plan, d)
    d = copy.deepcopy(yumi_doc)
    lim = d["robot"]["limits"]["2"]["upper"][1]
    for s in d["samples"]:
        s["q2"][1] = lim + 0.01                             # beyond yumi_joint_2_l's limit
    assert "limits" in _failed(main_plan, d)
    d = copy.deepcopy(yumi_doc)
    i = next(i for i, s in enumerate(d["samples"]) if s["moving"] == 1 and i > 0)
    d["samples"][i]["q2"][0] += 1e-6                        # the static arm moves
    assert "static_arm" in _failed(main_plan, d)
    d = copy.deepcopy(yumi_doc)
    for s in d["samples"]:
        s["t"] *= 0.01                                      # 100 times faster
    assert "speeds" in _failed(main_plan, d)
    d = copy.deepcopy(yumi_doc)
    d["robot"]["accel_limit"] = 0.01                        # a limit the timing was not made for
    assert _failed(main_plan, d) == {"accelerations"}
    other = Planner(Tray.load(), dmg5).plan((-0.04, 0.03), 0.25)
    assert "plan" in _failed(other, yumi_doc)
    assert "poses" in _failed(main_plan, yumi_doc, tray_pose=(0.41, 0, 0.1, 0, 0, math.sqrt(0.5), math.sqrt(0.5)))
    edited = tmp_path / "yumi.urdf"
    edited.write_text(yumi.urdf_path().read_text().replace('xyz="0.03 0 0.1"', 'xyz="0.031 0 0.1"', 1))
    assert {"urdf", "poses"} <= _failed(main_plan, yumi_doc, urdf_path=edited)


@needs_robots
@pytest.mark.parametrize("name", ["baxter", "talos"])
def test_ik_round_trips_on_random_reachable_poses_of_other_robots(name):
    from dmgplan.robot.ik import ArmSolver
    from dmgplan.robot.model import RobotModel, xyz_rpy_matrix

    rel, ee, tool, _pose = OTHERS[name]
    robot = RobotModel(ROBOTS / rel, ee, [xyz_rpy_matrix(tool)] * 2)
    urdf = Urdf.parse(ROBOTS / rel)
    rng = np.random.default_rng(5)
    for k in (1, 2):
        ch = robot.chains[k - 1]
        solver = ArmSolver(robot, k)
        for _ in range(8):
            q_true = robot.full_q(*(rng.uniform(0.9 * c.lower, 0.9 * c.upper) for c in robot.chains))
            T = robot.tool_pose(q_true, k)
            sols = solver.first_solutions(robot.rest.copy(), T)
            assert sols, "a pose made by FK must be solvable"
            q = robot.full_q(*(sols[0] if j == k else robot.rest[robot.chains[j - 1].idx] for j in (1, 2)))
            # checked with the own chain evaluation, not the solver's kinematics
            values = {robot.model.names[j]: np.array([q[robot.model.joints[j].idx_q]])
                      for j in range(1, robot.model.njoints) if robot.model.joints[j].nq == 1}
            F = chain_fk(urdf, ee[k - 1], values, 1)[0] @ xyz_rpy_matrix(tool)
            assert np.linalg.norm(F[:3, 3] - T[:3, 3]) < 1e-5
            assert math.acos(max(-1.0, min(1.0, (np.trace(F[:3, :3].T @ T[:3, :3]) - 1) / 2))) < 1e-4
            assert np.all(sols[0] >= ch.lower - 1e-12) and np.all(sols[0] <= ch.upper + 1e-12)
