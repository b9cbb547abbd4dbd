"""A tray config's own placement for the robot (its ``robot`` block): read in the file's units, used by
``joints`` and ``balance --robot`` where the user places nothing, recorded with where it came from, and
always overridden by a given tray pose (or arms)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.check.joints import check_joints  # noqa: E402
from dmgplan.core.jsonio import read_json, write_json  # noqa: E402
from dmgplan.dmg.build import build_dmg  # noqa: E402
from dmgplan.errors import ConfigError  # noqa: E402
from dmgplan.io.validate import validate_file  # noqa: E402
from dmgplan.model.config import load_tray, resolve_tray  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import JointsOptions, RobotSpec, placed, plan_joints  # noqa: E402
from dmgplan.robot.path import matrix_tray_pose, tray_pose_matrix  # noqa: E402

# trays/l_plate.yaml's block, {xyz: [240, 0, 250] mm, rpy: [0, 0, -45] deg}, by hand: a turn of -45 deg
# about z is the quaternion (0, 0, -sin 22.5 deg, cos 22.5 deg)
L_PLATE_POSE = (0.24, 0.0, 0.25, 0.0, 0.0, -math.sin(math.radians(22.5)), math.cos(math.radians(22.5)))
DEFAULT_POSE = ("0.4", "0", "0.1", "0", "0", "0.7071068", "0.7071068")


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def l_plan(tmp_path_factory):
    """A plan on the L plate (COM 10 mm off the middle of its bounds, 0.25 kg) at its default resolution."""
    t = Tray.load("l_plate")
    dmg = build_dmg(t, 0.010, math.radians(10))
    c = t.mesh.bounds.mean(axis=0) + 0.01
    path = tmp_path_factory.mktemp("placement") / "plan.json"
    write_json(path, Planner(t, dmg).plan((c[0], c[1]), 0.25))
    return path


def test_the_robot_block_is_read_in_the_files_units_and_degrees():
    p = load_tray("l_plate").robot
    assert p.arms == ("right", "left")
    c, s = math.cos(math.radians(-45)), math.sin(math.radians(-45))
    want = np.array([[c, -s, 0, 0.24], [s, c, 0, 0.0], [0, 0, 1, 0.25], [0, 0, 0, 1]])
    np.testing.assert_allclose(p.tray_pose, want, atol=1e-12)
    np.testing.assert_allclose(matrix_tray_pose(p.tray_pose), L_PLATE_POSE, atol=1e-12)
    assert p.source == str(resolve_tray("l_plate"))
    assert load_tray("paper_tray").robot is None      # placed by the robot's default pose


@pytest.mark.parametrize("block, words", [
    ({"tray_pose": {"xyz": [0, 0, 0]}, "reach": 1}, "unknown key 'robot.reach'"),
    ({"arms": ["right", "right"]}, "key 'robot.arms'"),
    ({"arms": "right"}, "key 'robot.arms'"),
    ({"tray_pose": {"xyz": [0, 0]}}, "key 'robot.tray_pose.xyz'"),
])
def test_a_bad_robot_block_names_its_key(tmp_path, block, words):
    src = resolve_tray("l_plate")
    data = yaml.safe_load(src.read_text())
    data["mesh"] = str(src.parent / data["mesh"])
    data["robot"] = block
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=words.replace(".", r"\.")):
        load_tray(tmp_path / "t.yaml")


def test_a_pose_matrix_gives_back_its_quaternion():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    for R in Rotation.random(50, random_state=4):
        T = np.eye(4)
        T[:3, :3] = R.as_matrix()
        T[:3, 3] = rng.uniform(-1, 1, 3)
        got = np.array(matrix_tray_pose(T))
        q = R.as_quat()   # scipy: x y z w
        q = -q if q[3] < 0 else q
        np.testing.assert_allclose(got[:3], T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(got[3:], q, atol=1e-9)
        np.testing.assert_allclose(tray_pose_matrix(got), T, atol=1e-9)


def test_joints_takes_the_configs_placement_and_records_it(l_plan, tmp_path):
    r = run("joints", l_plan, "--out", tmp_path / "j.json")
    assert r.exit_code == 0, r.stderr
    assert "assumed tray pose 0.24 0 0.25" in r.stderr and "arms 1=right 2=left" in r.stderr
    assert "from the robot block of the bundled tray config l_plate.yaml" in r.stderr
    validate_file(tmp_path / "j.json")
    doc = read_json(tmp_path / "j.json")
    tp = doc["tray_pose"]
    assert tp["source"] == "tray config" and tp["config"] == str(resolve_tray("l_plate"))
    assert tp["arms"] == {"1": "right", "2": "left"}
    np.testing.assert_allclose(tp["position"] + tp["quaternion"], L_PLATE_POSE, atol=1e-9)
    # the independent checker, told the hand-derived pose (not the document's), accepts every sample
    rep = check_joints(read_json(l_plan), doc, tray_pose=L_PLATE_POSE)
    assert all(c["ok"] for c in rep.checks), [c for c in rep.checks if not c["ok"]]
    # the library does the same for a caller who places nothing
    res = plan_joints(read_json(l_plan))
    assert res.to_dict()["tray_pose"]["source"] == "tray config"


def test_a_given_tray_pose_always_wins(l_plan, tmp_path):
    # at the robot's default pose the plate's gripper-1 end faces the left arm: out of reach, so the
    # config's pose was not used
    r = run("joints", l_plan, "--tray-pose", *DEFAULT_POSE, "--out", tmp_path / "d.json")
    assert r.exit_code == 1 and "gripper 1" in r.stderr and not (tmp_path / "d.json").exists()
    r = run("joints", l_plan, "--tray-pose", 0.25, 0, 0.25, *L_PLATE_POSE[3:], "-q")
    assert r.exit_code == 0, r.stderr
    import json

    tp = json.loads(r.stdout)["tray_pose"]
    assert tp["source"] == "given" and "config" not in tp and tp["position"] == [0.25, 0.0, 0.25]


def test_given_arms_place_the_tray_at_the_robots_default(l_plan):
    import json

    r = run("joints", l_plan, "--arms", "1=left", "2=right", "-q")
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["tray_pose"]["source"] == "default" and doc["tray_pose"]["position"] == [0.4, 0.0, 0.1]
    assert doc["robot"]["ee"] == {"1": "yumi_link_7_l", "2": "yumi_link_7_r"}


def test_a_urdf_is_not_placed_by_a_yumi_placement():
    p = load_tray("l_plate").robot
    spec, opt = placed(RobotSpec(robot=None, urdf="robot.urdf", ee=("a", "b")), JointsOptions(), p)
    assert opt.tray_pose == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0) and opt.placement.source == "default"
    spec, opt = placed(RobotSpec(), JointsOptions(), p)
    assert spec.arms == ("right", "left") and opt.placement.source == "tray config"
    assert placed(spec, opt, None) == (spec, opt)     # resolved once


def test_balance_robot_plans_at_the_configs_placement_and_records_it(tmp_path):
    c = Tray.load("l_plate").mesh.bounds.mean(axis=0) + 0.01
    r = run("balance", "--tray", "l_plate", "--com", c[0], c[1], "--mass", 0.25, "--robot", "yumi",
            "--out", tmp_path / "p.json")
    assert r.exit_code == 0, r.stderr
    assert "assumed tray pose 0.24 0 0.25" in r.stderr
    validate_file(tmp_path / "p.json")
    tp = read_json(tmp_path / "p.json")["robot"]["tray_pose"]
    assert tp["source"] == "tray config" and tp["config"] == str(resolve_tray("l_plate"))
    np.testing.assert_allclose(tp["position"] + tp["quaternion"], L_PLATE_POSE, atol=1e-9)
    # the plan's motion is reachable at that pose, by a joints run that reads the same block
    r = run("joints", tmp_path / "p.json", "-q")
    assert r.exit_code == 0, r.stderr
    # a given pose wins here too: at the default one the plate's start grasp is out of reach
    r = run("balance", "--tray", "l_plate", "--com", c[0], c[1], "--mass", 0.25, "--robot", "yumi",
            "--tray-pose", *DEFAULT_POSE, "--out", tmp_path / "q.json")
    assert r.exit_code == 1 and "start grasp" in r.stderr and not (tmp_path / "q.json").exists()


def test_a_plan_of_another_tray_than_its_config_holds_now_is_refused(l_plan, tmp_path):
    # the plan names a config that places its tray for the robot, but the config's mesh is not the plan's
    src = resolve_tray("l_plate")
    data = yaml.safe_load(src.read_text())
    data["mesh"] = str(src.parent / "meshes" / "handle_tray.stl")
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(data))
    plan = read_json(l_plan)
    plan["tray"] = {**plan["tray"], "config": str(tmp_path / "t.yaml")}
    write_json(tmp_path / "plan.json", plan)
    r = run("joints", tmp_path / "plan.json", "-q")
    assert r.exit_code == 2 and "another tray" in r.stderr and "--tray-pose" in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    # a given pose needs no placement
    r = run("joints", tmp_path / "plan.json", "--tray-pose", *L_PLATE_POSE, "-q")
    assert r.exit_code == 0, r.stderr


def test_verify_checks_the_joints_against_the_configs_placement_not_the_documents(l_plan, tmp_path):
    import json

    assert run("joints", l_plan, "--out", tmp_path / "j.json", "-q").exit_code == 0
    r = run("verify", l_plan, "--joints", tmp_path / "j.json", "--out", tmp_path / "v.json")
    assert r.exit_code == 0, r.stderr
    rep = read_json(tmp_path / "v.json")
    assert rep["inputs"]["tray_pose"].startswith("the tray config's robot block")
    # joints solved 10 mm off the config's pose, whose document claims the config's placement: caught
    r = run("joints", l_plan, "--tray-pose", 0.25, 0, 0.25, *L_PLATE_POSE[3:], "-q")
    doc = json.loads(r.stdout)
    doc["tray_pose"].update(source="tray config", config=str(resolve_tray("l_plate")))
    write_json(tmp_path / "k.json", doc)
    r = run("verify", l_plan, "--joints", tmp_path / "k.json", "-q")
    assert r.exit_code == 1
    # and the user's pose wins: checked against the pose it was solved at, it holds
    r = run("verify", l_plan, "--joints", tmp_path / "k.json", "--tray-pose", 0.25, 0, 0.25, *L_PLATE_POSE[3:],
            "--out", tmp_path / "w.json")
    assert r.exit_code == 0, r.stderr
    assert read_json(tmp_path / "w.json")["inputs"]["tray_pose"] == "given (--tray-pose)"
    assert run("verify", l_plan, "--tray-pose", *L_PLATE_POSE).exit_code == 2   # a pose without joints
