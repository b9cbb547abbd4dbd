"""Robot-frame output (dmgplan.io.export, ``dmgplan export``): poses in the base frame, CSV, YAML, GLB."""

from __future__ import annotations

import csv
import io
import math
import subprocess

import numpy as np
import pytest
import yaml
from dmgplan_cli.main import app
from scipy.spatial.transform import Rotation
from support import AUTHORS_DMG, DMGPLAN
from typer.testing import CliRunner

from dmgplan.core.jsonio import read_json, write_json
from dmgplan.errors import InputError
from dmgplan.io import export
from dmgplan.model.tray import Tray
from dmgplan.planning.planner import Planner

# a tray pose in the robot base frame: 45 cm in front, 20 cm up, turned 30 deg about z and tilted 10 deg about x
POSE_XYZ = np.array([0.45, -0.05, 0.2])
POSE_ROT = Rotation.from_euler("zx", [30, 10], degrees=True)
POSE = [*POSE_XYZ, *POSE_ROT.as_quat()]


@pytest.fixture(scope="module")
def files(tmp_path_factory, dmg10):
    d = tmp_path_factory.mktemp("export")
    tray = Tray.load()
    dmg = dmg10
    dmg.save(d / "dmg.json")
    plan = Planner(tray, dmg).plan((0.05, 0.03), 0.25)
    write_json(d / "plan.json", plan)
    return {"dir": d, "tray": tray, "dmg": dmg, "dmg_json": d / "dmg.json", "plan_json": d / "plan.json",
            "plan": read_json(d / "plan.json")}


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def one_error_line(r, code=2) -> str:
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr + r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: "), lines
    return lines[0]


def expected_poses(plan, xyz, rot: Rotation):
    """Both grippers' poses per sample, computed here from the convention of docs/dmg.md.

    The grippers on the top face of the plate (n = +z): gripper x = (cos t, sin t, 0), z = n,
    y = z x x; the gripper that does not move holds its last pose.
    """
    T_bt = np.eye(4)
    T_bt[:3, :3], T_bt[:3, 3] = rot.as_matrix(), xyz
    state = {g: (plan["start"][str(g)]["position"], plan["start"][str(g)]["angle"]) for g in (1, 2)}
    out = []
    for s in plan["trajectory"]["samples"]:
        state[s["gripper"]] = (s["position"], s["angle"])
        row = []
        for g in (1, 2):
            p, th = state[g]
            x = np.array([math.cos(th), math.sin(th), 0.0])
            z = np.array([0.0, 0.0, 1.0])
            T_tg = np.eye(4)
            T_tg[:3, :3] = np.column_stack([x, np.cross(z, x), z])
            T_tg[:3, 3] = p
            row.append(T_bt @ T_tg)
        out.append(row)
    return np.array(out)     # (T, 2, 4, 4)


# ---------------------------------------------------------------------------- poses
def test_base_frame_poses_equal_T_base_tray_times_T_tray_gripper(files):
    plan = files["plan"]
    assert all(np.allclose(plan[k][g]["normal"], [0, 0, 1]) for k in ("start", "targets") for g in "12")
    table = export.plan_poses(plan, POSE)
    exp = expected_poses(plan, POSE_XYZ, POSE_ROT)
    assert len(table) == len(plan["trajectory"]["samples"]) == len(exp)
    np.testing.assert_allclose(table.positions, exp[:, :, :3, 3], atol=1e-12)
    np.testing.assert_allclose(table.rotations, exp[:, :, :3, :3], atol=1e-12)
    R_q = Rotation.from_quat(table.quaternions.reshape(-1, 4)).as_matrix().reshape(exp[:, :, :3, :3].shape)
    np.testing.assert_allclose(R_q, exp[:, :, :3, :3], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(table.quaternions, axis=-1), 1.0, atol=1e-12)
    assert np.all(table.quaternions[..., 3] >= 0)
    np.testing.assert_array_equal(table.moving, [s["gripper"] for s in plan["trajectory"]["samples"]])


def test_identity_pose_reproduces_the_tray_frame(files):
    plan = files["plan"]
    table = export.plan_poses(plan)
    for i, s in enumerate(plan["trajectory"]["samples"]):
        np.testing.assert_allclose(table.positions[i, s["gripper"] - 1], s["position"], atol=1e-15)
    # the end of the trajectory is the plan's targets, the start its starts
    for g in (1, 2):
        np.testing.assert_allclose(table.positions[0, g - 1], plan["start"][str(g)]["position"], atol=1e-15)
        np.testing.assert_allclose(table.positions[-1, g - 1], plan["targets"][str(g)]["position"], atol=1e-15)
        z = table.rotations[-1, g - 1][:, 2]
        np.testing.assert_allclose(z, plan["targets"][str(g)]["normal"], atol=1e-12)
    np.testing.assert_allclose(table.tray_positions, table.positions, atol=1e-15)


def test_quaternion_input(files):
    # rounded quaternions are normalised; far-from-unit ones are refused
    T = export.pose_matrix([0, 0, 0, 0, 0, 0.7071, 0.7071])
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    for bad in ([0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0.5, 0.5], [0, 0, 0, 0, 0, 1]):
        with pytest.raises(InputError):
            export.pose_matrix(bad)
    with pytest.raises(InputError, match="not a plan"):
        export.plan_poses({"schema": "dmgplan.dmg/1"})


def test_normals_from_the_mesh_when_the_faces_differ(files):
    # a plan whose gripper 1 ends on another face (normals differ) and whose samples record none:
    # the normal at each sample comes from the tray mesh (the top face here)
    plan = read_json(files["plan_json"])
    plan["targets"]["1"] = dict(plan["targets"]["1"], normal=[0.0, 0.0, -1.0])
    table = export.plan_poses(plan, tray=files["tray"])
    moving1 = table.moving == 1
    np.testing.assert_allclose(table.rotations[moving1, 0][:, :, 2], np.tile([0, 0, 1.0], (moving1.sum(), 1)), atol=1e-12)
    # samples that record their normal are used as given (a normal no face of the tray has)
    tilted = [0.0, 0.6, 0.8]
    plan["trajectory"]["samples"] = [dict(s, normal=tilted) for s in plan["trajectory"]["samples"]]
    table = export.plan_poses(plan)
    moving1 = table.moving == 1
    assert moving1.any()
    np.testing.assert_allclose(table.rotations[moving1, 0][:, :, 2], np.tile(tilted, (moving1.sum(), 1)), atol=1e-12)


# ---------------------------------------------------------------------------- CLI: csv, yaml
def test_cli_csv(files, tmp_path):
    out = tmp_path / "poses.csv"
    r = run("export", files["plan_json"], "--format", "csv", "--tray-pose", *POSE, "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "robot base frame" in r.stderr
    text = out.read_text()
    rows = list(csv.DictReader(ln for ln in io.StringIO(text) if not ln.startswith("#")))
    assert list(rows[0]) == export.CSV_COLUMNS
    table = export.plan_poses(files["plan"], POSE)
    assert len(rows) == len(table)
    for i, row in enumerate(rows):
        assert float(row["t"]) == pytest.approx(table.t[i], abs=1e-9)
        assert int(row["moving"]) == table.moving[i]
        for g in (1, 2):
            p = [float(row[f"p{g}{a}"]) for a in "xyz"]
            q = [float(row[f"q{g}{a}"]) for a in "xyzw"]
            np.testing.assert_allclose(p, table.positions[i, g - 1], atol=1e-9)
            np.testing.assert_allclose(q, table.quaternions[i, g - 1], atol=1e-9)
            assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-9
    assert text.startswith("# dmgplan export: dmgplan.poses/1; frame base")
    # stdout by default, same text
    r2 = run("export", files["plan_json"], "--tray-pose", *POSE, "-q")
    assert r2.exit_code == 0 and r2.stdout == text and r2.stderr == ""


def test_cli_yaml(files, tmp_path):
    out = tmp_path / "poses.yaml"
    r = run("export", files["plan_json"], "--tray-pose", *POSE, "--out", out)   # format from the suffix
    assert r.exit_code == 0, r.stderr
    doc = yaml.safe_load(out.read_text())
    assert doc["schema"] == "dmgplan.poses/1" and doc["frame"] == "base"
    np.testing.assert_allclose(doc["tray_pose"]["position"], POSE_XYZ, atol=1e-9)
    exp = expected_poses(files["plan"], POSE_XYZ, POSE_ROT)
    assert len(doc["samples"]) == len(exp)
    for s, e in zip(doc["samples"], exp):
        for g in (1, 2):
            gr = s["grippers"][str(g)]
            np.testing.assert_allclose(gr["position"], e[g - 1][:3, 3], atol=1e-9)
            np.testing.assert_allclose(Rotation.from_quat(gr["quaternion"]).as_matrix(), e[g - 1][:3, :3], atol=1e-8)
    # identity pose: the tray frame
    r = run("export", files["plan_json"], "--format", "yaml", "-q")
    doc = yaml.safe_load(r.stdout)
    assert doc["frame"] == "tray"
    s0 = files["plan"]["trajectory"]["samples"][0]
    np.testing.assert_allclose(doc["samples"][0]["grippers"][str(s0["gripper"])]["position"], s0["position"], atol=1e-12)


def test_cli_errors(files, tmp_path):
    assert "unit quaternion" in one_error_line(run("export", files["plan_json"], "--tray-pose", 0, 0, 0, 0, 0, 0.5, 0.5))
    assert "--tray-pose expects" in one_error_line(run("export", files["plan_json"], "--tray-pose", 0, 0, 0, 1))
    assert "glb" in one_error_line(run("export", files["plan_json"], "--format", "glb", "--out", tmp_path / "p.glb"))
    assert "exports as glb" in one_error_line(run("export", files["dmg_json"], "--format", "csv"))
    assert "--out" in one_error_line(run("export", files["dmg_json"]))
    assert "--format must be" in one_error_line(run("export", files["plan_json"], "--format", "xml"))
    write_json(tmp_path / "x.json", {"schema": "nope/1"})
    assert "nope/1" in one_error_line(run("export", tmp_path / "x.json"))
    assert "not found" in one_error_line(run("export", tmp_path / "missing.json"))


# ---------------------------------------------------------------------------- glb
def test_glb_loads_back(files, tmp_path):
    import trimesh

    out = tmp_path / "dmg.glb"
    r = run("export", files["dmg_json"], "--format", "glb", "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "tray mesh" in r.stderr
    data = out.read_bytes()
    assert data[:4] == b"glTF"
    scene = trimesh.load(out)
    assert isinstance(scene, trimesh.Scene)
    dmg, tray = files["dmg"], files["tray"]
    assert set(scene.geometry) == {"tray", "nodes_component_0", "arcs", "edges"}
    np.testing.assert_allclose(scene.geometry["tray"].bounds, tray.mesh.bounds, atol=1e-6)
    nodes = scene.geometry["nodes_component_0"]
    assert len(nodes.vertices) == 42 * dmg.n_nodes       # one icosphere (subdivision 1) per node
    centres = np.asarray(nodes.vertices).reshape(dmg.n_nodes, 42, 3).mean(axis=1)
    np.testing.assert_allclose(centres, dmg.positions, atol=1e-6)
    assert len(scene.geometry["edges"].entities) >= 1
    # deterministic bytes, and --no-tray leaves the mesh out
    r = run("export", files["dmg_json"], "--out", tmp_path / "again.glb", "-q")
    assert r.exit_code == 0 and (tmp_path / "again.glb").read_bytes() == data
    r = run("export", files["dmg_json"], "--out", tmp_path / "bare.glb", "--no-tray", "-q")
    assert r.exit_code == 0
    assert "tray" not in trimesh.load(tmp_path / "bare.glb").geometry


def test_glb_components_get_their_own_mesh(files, tmp_path):
    import trimesh

    from dmgplan.dmg.authors import load_authors_dmg

    ref = load_authors_dmg(AUTHORS_DMG)
    info = export.export_glb(ref, tmp_path / "ref.glb", files["tray"], fans=False, edges=False)
    assert info["geometries"] == sorted(["tray"] + [f"nodes_component_{c}" for c in np.unique(ref.component)])
    scene = trimesh.load(tmp_path / "ref.glb")
    total = sum(len(g.vertices) for k, g in scene.geometry.items() if k.startswith("nodes_"))
    assert total == 42 * ref.n_nodes


def test_export_subprocess(files, tmp_path):
    cmd = [DMGPLAN, "export", str(files["plan_json"]),
           "--format", "yaml", "--tray-pose", *map(str, POSE), "--out", str(tmp_path / "p.yaml")]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    in_process = run("export", files["plan_json"], "--format", "yaml", "--tray-pose", *POSE, "-q").stdout
    assert (tmp_path / "p.yaml").read_text() == in_process
    bad = subprocess.run(cmd[:2] + [str(files["dmg_json"]), "--format", "csv"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
