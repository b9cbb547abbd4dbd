"""``dmgplan joints``: formats (JSON validated, CSV, ROS 2 bags read back), exit codes, nothing half-written."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.core.jsonio import read_json, write_json  # noqa: E402
from dmgplan.io.validate import validate_file  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory, dmg5):
    d = tmp_path_factory.mktemp("joints")
    write_json(d / "plan.json", Planner(Tray.load(), dmg5).plan((0.05, 0.02), 0.25))
    return d / "plan.json"


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def one_error_line(r, code) -> str:
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr + r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: "), lines
    return lines[0]


def test_json_out_validates_and_the_summary_gives_the_numbers(plan_file, tmp_path):
    r = run("joints", plan_file, "--out", tmp_path / "j.json")
    assert r.exit_code == 0, r.stderr
    validate_file(tmp_path / "j.json")
    doc = read_json(tmp_path / "j.json")
    assert doc["robot"]["name"] == "yumi" and doc["plan"]["tray"] == "paper_tray"
    assert "FK error" in r.stderr and "joint-limit margin" in r.stderr and "ms per sample" in r.stderr
    assert r.stdout == ""


def test_json_to_stdout_is_compact(plan_file):
    r = run("joints", plan_file, "-q")
    assert r.exit_code == 0
    assert "\n" not in r.stdout.strip() and json.loads(r.stdout)["schema"] == "dmgplan.joints/1"


def test_csv_has_one_column_per_joint(plan_file, tmp_path):
    r = run("joints", plan_file, "--format", "csv", "-q")
    assert r.exit_code == 0
    rows = list(csv.reader(io.StringIO("\n".join(x for x in r.stdout.splitlines() if not x.startswith("#")))))
    assert rows[0][:3] == ["t", "moving", "yumi_joint_1_r"] and len(rows[0]) == 16
    assert all(len(row) == 16 for row in rows)


@pytest.mark.parametrize("fmt", ["bag2", "mcap"])
def test_bags_hold_one_joint_trajectory_per_arm(plan_file, tmp_path, fmt):
    pytest.importorskip("rosbags")
    from rosbags.highlevel import AnyReader

    r = run("joints", plan_file, "--format", fmt, "--out", tmp_path / "bag", "-q")
    assert r.exit_code == 0, r.stderr
    doc = json.loads(run("joints", plan_file, "-q").stdout)
    with AnyReader([tmp_path / "bag"]) as reader:
        msgs = {c.topic: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    assert set(msgs) == {"/gripper1/joint_trajectory", "/gripper2/joint_trajectory"}
    for k in ("1", "2"):
        m = msgs[f"/gripper{k}/joint_trajectory"]
        assert list(m.joint_names) == doc["robot"]["joints"][k]
        assert len(m.points) == len(doc["samples"])
        q = np.array([p.positions for p in m.points])
        assert np.allclose(q, [s[f"q{k}"] for s in doc["samples"]])
        t = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in m.points]
        assert np.allclose(t, [s["t"] for s in doc["samples"]], atol=1e-9)


def test_unreachable_exits_1_and_writes_nothing(plan_file, tmp_path):
    out = tmp_path / "j.json"
    line = one_error_line(run("joints", plan_file, "--tray-pose", 2, 0, 0, 0, 0, 0, 1, "--out", out), 1)
    assert "gripper 1" in line and "trajectory sample 0" in line and "residual" in line and "position (" in line
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fmt", ["csv", "bag2"])
def test_unreachable_writes_no_csv_and_no_bag_folder(plan_file, tmp_path, fmt):
    out = tmp_path / ("j.csv" if fmt == "csv" else "bag")
    one_error_line(run("joints", plan_file, "--tray-pose", 2, 0, 0, 0, 0, 0, 1, "--format", fmt, "--out", out), 1)
    assert list(tmp_path.iterdir()) == []


def test_dmgplan_validate_checks_a_joints_document_against_its_schema(plan_file, tmp_path):
    r = run("joints", plan_file, "--out", tmp_path / "j.json", "-q")
    assert r.exit_code == 0, r.stderr
    ok = run("validate", tmp_path / "j.json")
    assert ok.exit_code == 0, ok.stderr
    doc = read_json(tmp_path / "j.json")
    doc["samples"][3]["q1"] = doc["samples"][3]["q1"][:-1] + ["x"]      # a joint value that is not a number
    del doc["robot"]["sha256"]
    write_json(tmp_path / "bad.json", doc)
    line = one_error_line(run("validate", tmp_path / "bad.json"), 2)
    assert "sha256" in line or "samples" in line


def test_bad_input_exits_2_in_one_line(plan_file, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    assert "not a valid URDF" in one_error_line(run("joints", plan_file, "--urdf", bad, "--ee1", "a", "--ee2", "b"), 2)
    assert "'nowhere' is not in" in one_error_line(run("joints", plan_file, "--ee1", "nowhere", "--ee2", "yumi_link_7_l"), 2)
    assert "--arms" in one_error_line(run("joints", plan_file, "--arms", "1=left", "2=left"), 2)
    assert "--ee1" in one_error_line(run("joints", plan_file, "--urdf", bad), 2)
    assert "--tcp1" in one_error_line(run("joints", plan_file, "--tcp1", 0, 0, 0.1), 2)
    gait_like = tmp_path / "dmg.json"
    gait_like.write_text('{"schema": "dmgplan.dmg/1"}')
    one_error_line(run("joints", gait_like), 2)


def test_tcp_and_arms_are_echoed(plan_file):
    r = run("joints", plan_file, "-q", "--arms", "1=left", "2=right", "--tray-pose", 0.4, 0, 0.1, 0, 0, -0.7071068, 0.7071068,
            "--tcp1", 0.0025, 0, 0.1257, 0, 1.5707963267948966, 0, "--tcp2", 0.0025, 0, 0.1257, 0, 1.5707963267948966, 0)
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["robot"]["ee"] == {"1": "yumi_link_7_l", "2": "yumi_link_7_r"}
    assert doc["robot"]["tools"]["1"][2] == pytest.approx(0.1257)
