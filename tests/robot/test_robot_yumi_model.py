"""The bundled YuMi URDF against the public YuMi description, and its tool offset.

The table below holds the description's numbers (facts), read from
OrebroUniversity/yumi, yumi_description/urdf/yumi.xacro, commit d2b5cd5dbc7a27061de5e7d877bfc683ea732750
(joints, in chain order from ``yumi_body``; angles of the limits in degrees as there), and the
gripper mounting of yumi_description/urdf/yumi.urdf.xacro (commit e3d5ac19b81428320342bdba13ffe41ba969f778)
and yumi_description/urdf/yumi_servo_gripper.xacro (same commit). The forward kinematics of the
table is evaluated here with plain 4x4 products, independently of the URDF file and of pinocchio.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan.robot import yumi  # noqa: E402
from dmgplan.robot.model import RobotModel  # noqa: E402

H = math.pi / 2
# joint, xyz (m), rpy (rad), lower, upper (deg), velocity (deg/s); every axis is z (0 0 1)
ARM = [
    ("1", None, None, -168.5, 168.5, 180),
    ("2", (0.03, 0.0, 0.1), (H, 0.0, 0.0), -143.5, 43.5, 180),
    ("7", (-0.03, 0.17283, 0.0), (-H, 0.0, 0.0), -168.5, 168.5, 180),
    ("3", (-0.04188, 0.0, 0.07873), (H, -H, 0.0), -123.5, 80, 180),
    ("4", (0.0405, 0.16461, 0.0), (-H, 0.0, 0.0), -290, 290, 400),
    ("5", (-0.027, 0.0, 0.10039), (H, 0.0, 0.0), -88, 138, 400),
    ("6", (0.027, 0.029, 0.0), (-H, 0.0, 0.0), -229, 229, 400),
]
SHOULDER = {"r": ((0.05355, -0.0725, 0.41492), (-0.9795, -0.5682, -2.3155)),
            "l": ((0.05355, 0.07250, 0.41492), (0.9781, -0.5716, 2.3180))}
GRIPPER_MOUNT = ((0.0, 0.0, 0.007), (0.0, 0.0, math.pi))    # yumi_link_7_* -> gripper_*_base
FINGER_JOINT = (0.0, -0.0065, 0.0837)                       # gripper base -> finger joint (finger_r)


def _rot(r, p, y):
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _T(xyz, rpy, theta=0.0):
    T = np.eye(4)
    T[:3, :3] = _rot(*rpy) @ _rot(0, 0, theta)
    T[:3, 3] = xyz
    return T


def table_fk(side: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Link 7 and the gripper base of arm ``side`` at joint values ``q`` (chain order), from the table."""
    T = np.eye(4)
    for k, (_, xyz, rpy, *_rest) in enumerate(ARM):
        if xyz is None:
            xyz, rpy = SHOULDER[side]
        T = T @ _T(xyz, rpy, q[k])
    return T, T @ _T(*GRIPPER_MOUNT)


@pytest.fixture(scope="module")
def robot():
    I4 = np.eye(4)
    return RobotModel(yumi.urdf_path(), ("gripper_r_base", "gripper_l_base"), (I4, I4))


def test_the_urdf_has_the_descriptions_joint_names_links_and_numbers():
    root = ET.parse(yumi.urdf_path()).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    links = {link.get("name") for link in root.iter("link")}
    assert {"yumi_body", "yumi_link_7_r", "yumi_link_7_l", "gripper_r_base", "gripper_l_base"} <= links
    for side in "rl":
        for name, xyz, rpy, lo, hi, vel in ARM:
            j = joints[f"yumi_joint_{name}_{side}"]
            if xyz is None:
                xyz, rpy = SHOULDER[side]
            o = j.find("origin")
            assert np.allclose([float(v) for v in o.get("xyz").split()], xyz, atol=1e-9)
            assert np.allclose([float(v) for v in o.get("rpy").split()], rpy, atol=1e-9)
            assert j.find("axis").get("xyz").split() == ["0", "0", "1"]
            lim = j.find("limit")
            assert float(lim.get("lower")) == pytest.approx(math.radians(lo), abs=1e-9)
            assert float(lim.get("upper")) == pytest.approx(math.radians(hi), abs=1e-9)
            assert float(lim.get("velocity")) == pytest.approx(math.radians(vel), abs=1e-9)


def test_chains_are_the_seven_arm_joints_in_chain_order(robot):
    for k, side in ((0, "r"), (1, "l")):
        assert robot.chains[k].joints == tuple(f"yumi_joint_{n}_{side}" for n in "1273456")
    assert robot.shared == ()
    assert robot.root == "yumi_body"


def test_fk_agrees_with_the_description_to_a_tenth_of_a_millimetre(robot):
    rng = np.random.default_rng(7)
    for _ in range(50):
        q1 = rng.uniform(robot.chains[0].lower, robot.chains[0].upper)
        q2 = rng.uniform(robot.chains[1].lower, robot.chains[1].upper)
        q = robot.full_q(q1, q2)
        for k, (side, qs) in enumerate((("r", q1), ("l", q2))):
            _, G = table_fk(side, qs)
            M = robot.tool_pose(q, k + 1)
            assert np.linalg.norm(M[:3, 3] - G[:3, 3]) < 1e-4
            assert np.allclose(M[:3, :3], G[:3, :3], atol=1e-6)


def test_tool_offset_from_the_gripper_mounting_and_the_finger_model():
    # contact 0.035 m beyond the palm face (trays/grippers/yumi.yaml: palm box from x = 0.050 - 0.030/2)
    assert yumi.bundled_reach() == pytest.approx(0.035)
    x, y, z, r, p, yaw = yumi.tool_offset(0.0025)
    assert (x, y) == (0.0025, 0.0)
    assert z == pytest.approx(GRIPPER_MOUNT[0][2] + FINGER_JOINT[2] + 0.035)    # 0.1257 m
    assert z == pytest.approx(0.1257)
    R = _rot(r, p, yaw)
    # grasp x (towards the palm) = -z of link 7; grasp z (finger 1's side) = +x of link 7
    assert np.allclose(R[:, 0], [0, 0, -1], atol=1e-12) and np.allclose(R[:, 2], [1, 0, 0], atol=1e-12)
    # finger_r sits on the gripper base's -x side, i.e. link 7's +x side (the base is turned by pi)
    Rb = _rot(*GRIPPER_MOUNT[1])
    assert np.allclose(Rb @ np.array([-1.0, 0, 0]), [1, 0, 0], atol=1e-12)


def test_plan_half_width_is_the_contacts_distance_to_the_grasp_point():
    plan = {"start": {"1": {"position": [0, 0, 0.005], "grasp_point": [0, 0, 0.0025], "normal": [0, 0, 1]}}}
    assert yumi.plan_half_width(plan) == pytest.approx(0.0025)
