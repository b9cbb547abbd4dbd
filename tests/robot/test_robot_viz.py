"""``dmgplan show joints.json --out robot.gif`` and ``dmgplan show plan.json --out plan.rrd [--joints J]``."""

from __future__ import annotations

import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("matplotlib")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.core.jsonio import write_json  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import plan_joints  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory, dmg10):
    d = tmp_path_factory.mktemp("robotviz")
    plan = Planner(Tray.load(), dmg10).plan((0.05, 0.02), 0.25)
    write_json(d / "plan.json", plan)
    write_json(d / "joints.json", plan_joints(plan).to_dict())
    return d


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.slow
def test_robot_gif_draws_both_arms_over_time(files, tmp_path):
    from PIL import Image

    out = tmp_path / "robot.gif"
    r = run("show", files / "joints.json", "--out", out, "--fps", 5)
    assert r.exit_code == 0, r.stderr
    assert "animated" in r.stderr and "(joints)" in r.stderr
    with Image.open(out) as im:
        assert im.n_frames >= 2 and im.size == (600, 500)


def test_rerun_recordings_with_and_without_arms(files, tmp_path):
    pytest.importorskip("rerun")
    a, b = tmp_path / "plan.rrd", tmp_path / "arms.rrd"
    assert run("show", files / "plan.json", "--out", a, "-q").exit_code == 0
    r = run("show", files / "plan.json", "--out", b, "--joints", files / "joints.json")
    assert r.exit_code == 0, r.stderr
    assert "with its arms" in r.stderr
    for p in (a, b):
        assert p.read_bytes()[:4] == b"RRF2"
    assert b.stat().st_size > a.stat().st_size
    # the entities each recording logs, by the paths its chunks name (read as bytes): the tray mesh, both gripper
    # bodies, the wrench profile as time series (the force on each gripper, the torque) and, with the joints, both arms
    common = (b"world/tray", b"world/gripper1", b"world/gripper2", b"wrench/force1", b"wrench/force2", b"wrench/torque")
    plain, arms = a.read_bytes(), b.read_bytes()
    assert all(e in plain and e in arms for e in common)
    assert b"world/arm1" in arms and b"world/arm2" in arms and b"world/arm" not in plain
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_joints_option_needs_an_rrd(files, tmp_path):
    r = run("show", files / "joints.json", "--out", tmp_path / "x.gif", "--joints", files / "joints.json")
    assert r.exit_code == 2 and "--joints goes with --out plan.rrd" in r.stderr


def test_the_arms_drawn_are_the_joint_origins_of_the_urdf(files):
    # each arm's polyline: its chain's joint origins root to tip, then the tool point, evaluated here by the
    # checker's own URDF chain evaluation (xml + numpy), not by pinocchio
    import numpy as np

    from dmgplan.check.joints import Urdf, _homogeneous, chain_fk
    from dmgplan.core.jsonio import read_json
    from dmgplan.viz.robot import arm_frames

    doc = read_json(files / "joints.json")
    urdf = Urdf.parse(doc["robot"]["urdf"])
    i = len(doc["samples"]) // 2
    s = doc["samples"][i]
    (arms, tools), = arm_frames(doc, np.array([s["t"]]))
    values = {n: np.array([v]) for k in ("1", "2") for n, v in zip(doc["robot"]["joints"][k], s[f"q{k}"], strict=True)}
    for k, arm in zip(("1", "2"), arms, strict=True):
        chain = urdf.chain(doc["robot"]["ee"][k])
        want = [chain_fk(urdf, j.child, values, 1)[0][:3, 3] for j in chain if j.movable]
        tool = doc["robot"]["tools"][k]
        T = chain_fk(urdf, doc["robot"]["ee"][k], values, 1)[0] @ _homogeneous(tool[:3], tool[3:])
        assert np.allclose(arm, np.array(want + [T[:3, 3]]), atol=1e-9)
        assert np.allclose(tools[int(k) - 1], T, atol=1e-9)
