"""``dmgplan build`` / ``info`` / ``path`` (and the CLI's generic behaviour: --version, --help, errors)."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import typer
import yaml
from dmgplan_cli.main import app
from support import AUTHORS_DMG, DMGPLAN
from typer.testing import CliRunner

import dmgplan
from dmgplan.dmg.graph import DMG
from dmgplan.model.reader import bundled_dir

MESHES = bundled_dir() / "meshes"
PAPER_STL = MESHES / "dmg_tray.stl"
WALLED_OBJ = MESHES / "pybullet_tray" / "tray_textured4.obj"
_REF = AUTHORS_DMG
COARSE = ["--step", "20", "--angle-step", "20"]


def run(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


def _one_error_line(r, code: int = 2) -> str:
    """The result failed with ``code`` and exactly one ``dmgplan: error:`` line on stderr, no traceback."""
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("dmgplan: error: ")
    return lines[0]


@pytest.fixture(scope="module")
def paper(tmp_path_factory) -> Path:
    """The paper tray's DMG at 20 mm / 20 deg, built through the CLI."""
    out = tmp_path_factory.mktemp("paper") / "paper.dmg.json"
    r = run("build", "paper_tray", *COARSE, "--out", out)
    assert r.exit_code == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def walled(tmp_path_factory) -> Path:
    """The walled PyBullet tray's DMG at 20 mm / 20 deg (several components, one per wall)."""
    out = tmp_path_factory.mktemp("walled") / "walled.dmg.json"
    r = run("build", "pybullet_tray", "--step", "20", "--angle-step", "20", "--out", out, "--quiet")
    assert r.exit_code == 0, r.stderr
    return out


# ---------------------------------------------------------------------------- generic
def test_version():
    r = run("--version")
    assert r.exit_code == 0
    assert r.stdout.strip() == f"dmgplan {dmgplan.__version__}"


def _command_names() -> list[str]:
    group = typer.main.get_command(app)
    return sorted(group.list_commands(typer.Context(group)))  # commands are imported lazily


def test_my_commands_are_registered():
    assert {"build", "info", "path", "import-dmg"} <= set(_command_names())


@pytest.mark.parametrize("name", _command_names())
def test_every_command_has_help(name):
    r = run(name, "--help")
    assert r.exit_code == 0, r.output
    assert "Usage" in r.stdout and name in r.stdout


# ---------------------------------------------------------------------------- build
def test_build_summary_and_file(paper):
    d = json.loads(paper.read_text())
    assert d["schema"] == "dmgplan.dmg/1"
    assert d["resolution"]["step_m"] == pytest.approx(0.02)
    assert d["resolution"]["angle_step_rad"] == pytest.approx(math.radians(20))
    assert d["tray"]["name"] == "paper_tray" and d["tray"]["units"] == "mm" and len(d["tray"]["sha256"]) == 64
    assert d["gripper"]["name"] == "yumi"
    assert d["build"]["time_s"] > 0
    assert DMG.load(paper).n_nodes == len(d["nodes"]) > 0


def test_build_default_output_in_current_folder(tmp_path, monkeypatch, paper):
    monkeypatch.chdir(tmp_path)
    r = run("build", *COARSE)
    assert r.exit_code == 0, r.stderr
    assert r.stdout == ""
    out = tmp_path / "paper_tray.dmg.json"
    d = DMG.load(out)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    m = re.search(r"(\d+) nodes, (\d+) edges, (\d+) component\(s\) in ([\d.]+) s -> paper_tray\.dmg\.json", lines[0])
    assert m, lines[0]
    assert (int(m[1]), int(m[2]), int(m[3])) == (d.n_nodes, d.n_edges, d.n_components())
    assert d.equals(DMG.load(paper))  # deterministic: the same build twice
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic write left no temporary file


def test_build_output_permissions_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        r = run("build", *COARSE, "--out", tmp_path / "p.json", "-q")
    finally:
        os.umask(old)
    assert r.exit_code == 0, r.stderr
    assert stat.S_IMODE((tmp_path / "p.json").stat().st_mode) == 0o644  # not mkstemp's 0600


def test_build_to_stdout_and_quiet():
    r = run("build", *COARSE, "--out", "-")
    assert r.exit_code == 0
    assert json.loads(r.stdout)["schema"] == "dmgplan.dmg/1"
    assert "-> stdout" in r.stderr
    r = run("build", *COARSE, "--out", "-", "--quiet")
    assert r.exit_code == 0 and r.stderr == ""
    r = run("build", *COARSE, "--out", "-", "--no-progress")
    assert r.exit_code == 0 and len(r.stderr.strip().splitlines()) == 1  # not a TTY: no bar anyway


def test_build_options_are_recorded():
    r = run("build", *COARSE, "--slide-step", "5", "--rotation-weight", "0.01", "--out", "-", "-q")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["resolution"]["slide_step_m"] == pytest.approx(0.005)
    assert d["resolution"]["rotation_weight_m_per_rad"] == pytest.approx(0.01)
    pos = {n["id"]: np.array(n["position"]) for n in d["nodes"]}
    trans = np.array([np.linalg.norm(pos[e["v"]] - pos[e["u"]]) for e in d["edges"]])
    length = np.array([e["length"] for e in d["edges"]])
    assert np.all(length >= trans - 1e-12) and np.any(length > trans + 1e-6)


def test_build_bare_mesh_with_units_matches_the_config(paper):
    r = run("build", PAPER_STL, "--units", "mm", *COARSE, "--out", "-", "-q")
    assert r.exit_code == 0, r.stderr
    bare = DMG.from_dict(json.loads(r.stdout))
    assert bare.equals(DMG.load(paper))


def test_build_uses_the_config_resolution(tmp_path):
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    cfg["mesh"] = str(PAPER_STL)
    cfg["dmg"] = {"step": "25 mm", "angle_step": 30}
    p = tmp_path / "coarse.yaml"
    p.write_text(yaml.safe_dump(cfg))
    r = run("build", p, "--out", "-", "-q")
    assert r.exit_code == 0, r.stderr
    res = json.loads(r.stdout)["resolution"]
    assert res["step_m"] == pytest.approx(0.025) and res["angle_samples"] == 12
    r = run("build", p, "--step", "20", "--out", "-", "-q")  # the option wins
    assert json.loads(r.stdout)["resolution"]["step_m"] == pytest.approx(0.02)


def test_a_bare_config_step_is_refused_with_how_to_write_it(tmp_path):
    """In a metres config 'step: 5' would mean 5 m: the CLI refuses it and says how to write it."""
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    cfg["mesh"] = str(PAPER_STL)
    cfg["dmg"] = {"step": 5}
    p = tmp_path / "bare.yaml"
    p.write_text(yaml.safe_dump(cfg))
    r = run("build", p, "--out", "-", "-q")
    assert r.exit_code == 2 and r.stdout == ""
    assert "key 'dmg.step'" in r.stderr and "step_mm: 5" in r.stderr and "Traceback" not in r.stderr


def test_build_walled_obj_reports_repairs_and_scale():
    r = run("build", WALLED_OBJ, "--units", "m", "--scale", "0.5", "--step", "20", "--angle-step", "20", "--out", "-")
    assert r.exit_code == 0, r.stderr
    assert "separate parts" in r.stderr and "merged" in r.stderr  # what was repaired, on stderr
    d = json.loads(r.stdout)
    assert d["tray"]["scale"] == 0.5
    assert len(d["components"]) >= 4  # one per wall at least: a finger cannot slide over a sharp edge


def test_textured_obj_without_pillow(tmp_path):
    """The OBJ names a texture (.mtl -> tray.jpg); it must load when Pillow is missing."""
    out = tmp_path / "w.json"
    args = ["build", str(WALLED_OBJ), "--units", "m", "--scale", "0.5", "--step", "20", "--angle-step", "20",
            "--out", str(out), "-q"]
    code = f"import sys; sys.modules['PIL'] = None\nfrom dmgplan_cli.main import app\napp({args!r})\n"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    assert DMG.load(out).n_nodes > 0


def test_too_narrow_gripper_is_infeasible(tmp_path):
    g = yaml.safe_load((bundled_dir() / "grippers" / "yumi.yaml").read_text())
    g["max_opening"] = 0.010
    gp = tmp_path / "narrow.yaml"
    gp.write_text(yaml.safe_dump(g))
    line = _one_error_line(run("build", "paper_tray_tall", "--gripper", gp, *COARSE, "--out", tmp_path / "t.json"), code=1)
    assert "15 mm thick" in line and "max_opening" in line
    assert not (tmp_path / "t.json").exists()


def _bad_inputs(tmp: Path) -> dict[str, tuple[Path, list[str], str]]:
    (tmp / "empty.stl").write_bytes(b"")
    (tmp / "points.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
        "0 0 0\n0.1 0 0\n0 0.1 0\n")
    (tmp / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 2 4\nf 2 3 4\n")
    (tmp / "tray.xyz").write_text("0 0 0\n")
    (tmp / "garbage.stl").write_bytes(b"\x00\x01 not an stl at all")
    return {
        "empty file": (tmp / "empty.stl", ["--units", "m"], "empty"),
        "no faces": (tmp / "points.ply", ["--units", "m"], "no faces"),
        "NaN vertices": (tmp / "nan.obj", ["--units", "m"], "NaN"),
        "unknown extension": (tmp / "tray.xyz", [], ".xyz"),
        "missing file": (tmp / "nowhere.stl", [], "no such file"),
        "mm mesh without --units": (PAPER_STL, [], "--units"),
        "garbage": (tmp / "garbage.stl", ["--units", "mm"], "garbage.stl"),
        "bad unit": (PAPER_STL, ["--units", "furlong"], "unknown unit"),
        "bad angle step": (PAPER_STL, ["--units", "mm", "--angle-step", "7"], "does not divide 360"),
        "bad step": (PAPER_STL, ["--units", "mm", "--step", "0"], "--step"),
        "no such gripper": (PAPER_STL, ["--units", "mm", "--gripper", "nogripper"], "nogripper"),
    }


BAD_CASES = ["empty file", "no faces", "NaN vertices", "unknown extension", "missing file", "mm mesh without --units",
             "garbage", "bad unit", "bad angle step", "bad step", "no such gripper"]


@pytest.mark.parametrize("case", BAD_CASES)
def test_build_bad_input_is_one_line_exit_2(tmp_path, case):
    path, extra, needle = _bad_inputs(tmp_path)[case]
    out = tmp_path / "out.json"
    line = _one_error_line(run("build", path, *extra, "--out", out))
    assert needle in line, line
    assert not out.exists()


def test_build_broken_config_names_the_key(tmp_path):
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    cfg["mesh"] = str(PAPER_STL)
    cfg["limits"]["torque"] = "strong"
    p = tmp_path / "broken.yaml"
    p.write_text(yaml.safe_dump(cfg))
    line = _one_error_line(run("build", p, "--out", tmp_path / "o.json"))
    assert "key 'limits.torque': expected a finite number" in line


def test_build_unwritable_output(tmp_path):
    line = _one_error_line(run("build", *COARSE, "--out", tmp_path / "no" / "such" / "dir.json"))
    assert "does not exist" in line


# ---------------------------------------------------------------------------- info
def test_info_json_is_consistent(paper):
    r = run("info", paper, "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    d = DMG.load(paper)
    assert (s["nodes"], s["edges"], s["n_components"]) == (d.n_nodes, d.n_edges, len(set(d.component.tolist())))
    assert sum(c["nodes"] for c in s["components"]) == s["nodes"]
    assert all(abs(np.linalg.norm(c["normal"]) - 1) < 1e-9 for c in s["components"])
    hist = s["arcs"]["per_point"]
    assert sum(hist.values()) == s["points"]
    assert sum(int(k) * v for k, v in hist.items()) == s["nodes"]
    assert s["arcs"]["points_with_several_arcs"] == sum(v for k, v in hist.items() if int(k) > 1) >= 4  # corners
    lo, mean, hi = (s["arcs"]["length_deg"][k] for k in ("min", "mean", "max"))
    assert 0 <= lo <= mean <= hi < 360
    assert mean == pytest.approx(np.degrees(d.arc_lengths).mean())
    assert s["resolution"]["step_m"] == pytest.approx(0.02) and s["resolution"]["angle_step_deg"] == pytest.approx(20)
    assert s["build"]["time_s"] > 0
    assert s["tray"]["name"] == "paper_tray" and s["tray"]["sha256"] == json.loads(paper.read_text())["tray"]["sha256"]
    assert s["edge_length_m"]["min"] == pytest.approx(0.02)
    assert s["identity"] == d.identity()


def test_info_text(paper):
    r = run("info", paper)
    assert r.exit_code == 0, r.stderr
    s = json.loads(run("info", paper, "--json").stdout)
    text = r.stdout
    assert f"nodes       {s['nodes']} on {s['points']} points" in text
    assert f"edges       {s['edges']}," in text
    assert "components  1" in text and "normal (+0.000, +0.000, +1.000)" in text
    assert "step 20 mm, angle step 20 deg (18 angles)" in text
    assert "paper_tray" in text and "yumi" in text
    assert r.stderr == ""


def test_info_many_components(walled):
    s = json.loads(run("info", walled, "--json").stdout)
    assert s["n_components"] == len(s["components"]) >= 4
    text = run("info", walled).stdout
    assert f"components  {s['n_components']}" in text


def test_info_on_an_imported_dmg(tmp_path):
    from dmgplan.dmg.authors import load_authors_dmg

    p = load_authors_dmg(_REF).save(tmp_path / "ref.json")
    s = json.loads(run("info", p, "--json").stdout)
    assert (s["nodes"], s["edges"], s["n_components"]) == (84, 214, 1)
    assert s["points"] == 80 and s["arcs"]["per_point"] == {"1": 76, "2": 4}
    assert s["labelled"] is True
    text = run("info", p).stdout
    assert "nodes       84 on 80 points" in text


@pytest.mark.parametrize("content, needle", [
    ("not json", "not valid JSON"),
    ('{"nodes": []}', "not a dmgplan DMG"),
    ('{"schema": "dmgplan.dmg/99", "nodes": [], "edges": []}', "unknown schema"),
])
def test_info_bad_file(tmp_path, content, needle):
    p = tmp_path / "bad.json"
    p.write_text(content)
    assert needle in _one_error_line(run("info", p))
    assert "file not found" in _one_error_line(run("info", tmp_path / "none.json"))


# ---------------------------------------------------------------------------- path
def _ends(d: DMG) -> tuple[int, int]:
    """Two far-apart nodes: the left-most and the right-most contact points."""
    return int(np.argmin(d.positions[:, 0])), int(np.argmax(d.positions[:, 0]))


def test_path_without_obstacles(paper):
    d = DMG.load(paper)
    a, b = _ends(d)
    r = run("path", "--dmg", paper, "--from", a, "--to", b)
    assert r.exit_code == 0, r.stderr
    p = json.loads(r.stdout)
    assert p["nodes"][0] == a and p["nodes"][-1] == b and p["steps"] == len(p["nodes"]) - 1
    assert np.allclose(p["positions"], d.positions[p["nodes"]])
    # length and cost measured independently from the DMG file's edges
    edges = {tuple(sorted((e["u"], e["v"]))): e["length"] for e in json.loads(paper.read_text())["edges"]}
    total = sum(edges[tuple(sorted(uv))] for uv in zip(p["nodes"][:-1], p["nodes"][1:]))
    assert p["length_m"] == pytest.approx(total) == pytest.approx(p["cost"])
    assert p["length_m"] >= np.linalg.norm(d.positions[b] - d.positions[a]) - 1e-12
    assert p["penalised_edges"] == {} and p["obstacles"] == []
    assert "step(s)" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_path_null_path(paper):
    p = json.loads(run("path", "--dmg", paper, "--from", 3, "--to", 3, "-q").stdout)
    assert p["nodes"] == [3] and p["length_m"] == 0 and p["cost"] == 0 and p["edges"] == []


def test_path_obstacles_penalise_and_block(paper, tmp_path):
    d = DMG.load(paper)
    a, b = _ends(d)
    free = json.loads(run("path", "--dmg", paper, "--from", a, "--to", b, "-q").stdout)
    # a box over the whole tray: every slide hits it, so the path is the same, every edge penalised
    r = run("path", "--dmg", paper, "--from", a, "--to", b, "--obstacle-box", 0.014, 0, 0.0025, 0.6, 0.5, 0.4,
            "--penalty-factor", 50, "--out", tmp_path / "p.json")
    assert r.exit_code == 0, r.stderr
    assert r.stdout == ""
    p = json.loads((tmp_path / "p.json").read_text())
    assert p["nodes"] == free["nodes"]
    assert p["cost"] == pytest.approx(50 * free["length_m"]) and p["length_m"] == pytest.approx(free["length_m"])
    assert set(p["penalised_edges"]) == {str(e["index"]) for e in p["edges"]}
    assert all(v == ["box1"] for v in p["penalised_edges"].values())
    assert p["gripper"] == "yumi" and p["obstacles"][0]["name"] == "box1"
    assert "penalised edge(s)" in r.stderr
    # blocked: unreachable, exit 1, the message names the target and the reason
    line = _one_error_line(run("path", "--dmg", paper, "--from", a, "--to", b, "--obstacle-box", 0.014, 0, 0.0025,
                               0.6, 0.5, 0.4, "--block"), code=1)
    assert f"node {b}" in line and "blocked" in line


def test_path_far_and_several_obstacles(paper):
    d = DMG.load(paper)
    a, b = _ends(d)
    free = json.loads(run("path", "--dmg", paper, "--from", a, "--to", b, "-q").stdout)
    # negative coordinates are numbers, not options; a box 1 m above the tray touches nothing
    r = run("path", "--dmg", paper, "--from", a, "--to", b, "-q",
            "--obstacle-box", -0.05, -0.05, 1.0, 0.01, 0.01, 0.01,
            "--obstacle-box", 0.0, 0.0, -2.0, 0.1, 0.1, 0.1)
    assert r.exit_code == 0, r.stderr
    p = json.loads(r.stdout)
    assert [o["name"] for o in p["obstacles"]] == ["box1", "box2"]
    assert p["obstacles"][0]["center"] == [-0.05, -0.05, 1.0]
    assert p["penalised_edges"] == {} and p["cost"] == pytest.approx(free["cost"])


def test_path_gripper_option(paper, tmp_path):
    g = yaml.safe_load((bundled_dir() / "grippers" / "yumi.yaml").read_text())
    g["name"] = "slim"
    gp = tmp_path / "slim.yaml"
    gp.write_text(yaml.safe_dump(g))
    r = run("path", "--dmg", paper, "--from", 0, "--to", 5, "--obstacle-box", 0, 0, 1, 0.1, 0.1, 0.1, "--gripper", gp, "-q")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["gripper"] == "slim"


def test_path_other_component_is_unreachable(walled):
    d = DMG.load(walled)
    a = int(np.flatnonzero(d.component == 0)[0])
    b = int(np.flatnonzero(d.component == 1)[0])
    line = _one_error_line(run("path", "--dmg", walled, "--from", a, "--to", b), code=1)
    assert f"node {b}" in line and "component 1" in line


def test_path_by_label_on_an_imported_dmg(tmp_path):
    from dmgplan.dmg.authors import load_authors_dmg

    p = load_authors_dmg(_REF).save(tmp_path / "ref.json")
    r = run("path", "--dmg", p, "--from", "1:0", "--to", "795:0", "--obstacle-box", 0, 0, 1, 0.01, 0.01, 0.01)
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["labels"][0] == "1:0" and out["labels"][-1] == "795:0"
    assert out["gripper"] == "yumi" and "bundled 'yumi'" in r.stderr  # the imported DMG records no gripper


@pytest.mark.parametrize("args, needle", [
    (["--from", "0", "--to", "99999"], "out of range"),
    (["--from", "0", "--to", "7:0"], "no node with label"),
    (["--from", "0", "--to", "1", "--obstacle-box", "1", "2", "3"], "--object-box expects CX CY CZ SX SY SZ"),
    (["--from", "0", "--to", "1", "--obstacle-box", "0", "0", "0", "0", "1", "1"], "size must be positive"),
    (["--from", "0", "--to", "1", "--penalty-factor", "0.5"], "penalty factor"),
])
def test_path_bad_input(paper, args, needle):
    assert needle in _one_error_line(run("path", "--dmg", paper, *args))


# ---------------------------------------------------------------------------- as a real process
def test_build_info_path_as_subprocesses(tmp_path):
    exe = DMGPLAN
    out = tmp_path / "p.json"
    p = subprocess.run([exe, "build", *COARSE, "--out", str(out)], capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1 and "nodes" in p.stderr
    p = subprocess.run([exe, "info", str(out), "--json"], capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    n = json.loads(p.stdout)["nodes"]
    p = subprocess.run([exe, "path", "--dmg", str(out), "--from", "0", "--to", str(n - 1)],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["nodes"][-1] == n - 1
    p = subprocess.run([exe, "build", str(PAPER_STL), "--out", str(tmp_path / "x.json")],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 2 and p.stdout == "" and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "--units" in p.stderr


def test_build_curved_regions_keep_stderr_clean():
    """The L plate's hole wall is a curved region: trimesh's sampling warnings must not reach stderr."""
    r = run("build", "l_plate", "--step", "10", "--angle-step", "20", "--out", "-")  # 10 mm: trimesh would warn
    assert r.exit_code == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: built l_plate"), lines
