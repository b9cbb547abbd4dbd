"""A newcomer's own tray: a 300 x 200 x 6 mm plate in millimetres, a minimal YAML, assumed defaults,
impossible loads, the one COM rule (each case run as a user would, through the CLI)."""

from __future__ import annotations

import json

import pytest
import trimesh
from dmgplan_cli.main import app
from typer.testing import CliRunner

COARSE = ["--step", "20", "--angle-step", "20"]


def run(*args):
    r = CliRunner().invoke(app, [str(a) for a in args])
    return r.exit_code, r.stdout, r.stderr


@pytest.fixture
def plates(tmp_path):
    trimesh.creation.box((300, 200, 6)).export(tmp_path / "plate_mm.stl")
    trimesh.creation.box((0.3, 0.2, 0.006)).export(tmp_path / "plate_m.stl")
    return tmp_path


def test_balance_takes_units_and_scale(plates):
    code, out, err = run("balance", plates / "plate_mm.stl", "--units", "mm", "--com", 0.05, 0.02, *COARSE,
                         "--out", plates / "p.json")
    assert code == 0, err
    plan = json.loads((plates / "p.json").read_text())
    # the tray's own mass from the volume: 0.3 x 0.2 x 0.006 m^3 x 2700 kg/m^3 = 0.972 kg
    assert plan["tray"]["mass_kg"] == pytest.approx(0.972, rel=1e-6)
    # --scale 0.001 on a metres plate read in mm is the same plate
    code, _, err = run("gait", "--tray", plates / "plate_mm.stl", "--units", "m", "--scale", 0.001, "--com", 0.0, 0.0,
                       *COARSE, "--out", plates / "g.json")
    assert code == 0, err


def test_assumed_defaults_are_said_once_and_recorded(plates):
    code, _, err = run("balance", plates / "plate_mm.stl", "-u", "mm", "--com", 0.01, 0.0, *COARSE,
                       "--out", plates / "p.json")
    assert code == 0, err
    line = [x for x in err.splitlines() if "assumed" in x]
    assert len(line) == 1
    for word in ("gripper: yumi", "0.972 kg", "aluminium", "regions", "start grasps", "4.90 N"):
        assert word in line[0]
    assumed = json.loads((plates / "p.json").read_text())["tray"]["assumed"]
    assert len(assumed) == 5 and assumed[0].startswith("gripper: yumi")
    code, _, err = run("build", plates / "plate_mm.stl", "--units", "mm", *COARSE, "--out", plates / "d.json")
    assert code == 0 and "assumed gripper: yumi" in err


def test_a_minimal_yaml_gets_the_mesh_defaults_and_all_missing_keys_at_once(plates):
    (plates / "tray.yaml").write_text("mesh: plate_mm.stl\nunits: mm\n")
    code, _, err = run("balance", "--tray", plates / "tray.yaml", "--com", 0.01, 0.0, *COARSE, "-o", plates / "p.json")
    assert code == 0, err
    assert "assumed mass 0.972 kg" in err
    (plates / "bad.yaml").write_text("units: mm\nlimits: {force: 4}\nregions: {1: {rect: [-150, -100, 0, 100]}}\n")
    code, _, err = run("build", plates / "bad.yaml")
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    for key in ("'mesh'", "'regions.2'", "'limits.torque'"):
        assert key in err


def test_a_load_no_grasp_pair_can_carry(plates):
    # 0.972 kg plate + 0.25 kg: 1.222 kg x 9.80665 = 11.98 N > 2 x 4.90 N (two YuMi arms)
    args = ("balance", plates / "plate_m.stl", "--com", 0.05, 0.02, "--mass", 0.25, *COARSE, "-o", plates / "p.json")
    code, _, err = run(*args)
    assert code == 0 and "beyond what the two arms can carry in any grasp pair" in err
    assert "11.98 N" in err and "not a plan to execute" in err
    code, _, err = run(*args, "--strict")
    assert code == 1 and err.strip().splitlines()[-1].startswith("dmgplan: error: the load (1.222 kg")
    code, _, err = run("balance", "--com", 0.0, 0.0, "--mass", 100, *COARSE, "-o", plates / "h.json", "--strict")
    assert code == 1 and "beyond what the two arms can carry" in err


@pytest.mark.parametrize("cmd", [["balance"], ["gait"], ["simulate", "--samples", "3"]])
def test_one_com_rule_everywhere(cmd, tmp_path):
    """Off the footprint: the same warning everywhere; far off: the same refusal everywhere."""
    extra = [] if cmd[0] == "simulate" else COARSE
    code, _, err = run(*cmd, "--com", 0.3, 0.0, "--mass", 0.2, *extra, "-o", tmp_path / "x")
    assert "lies 136 mm outside the tray's footprint" in err, err
    code, _, err = run(*cmd, "--com", 0.05, 0.02, 0.5, "--mass", 0.2, *extra, "-o", tmp_path / "y")
    assert code == 2 and "far outside the tray" in err
    code, _, err = run(*cmd, "--com", 0.05, 0.02, "--mass", -1, *extra, "-o", tmp_path / "z")
    assert code == 2 and "--mass must be a finite number >= 0 kg, got -1" in err


def test_a_box_without_a_mass_is_said(tmp_path):
    code, _, err = run("balance", "--mode", "force", "--com", 0.02, 0.0, "--object-box", 0.0, -0.05, 0.03, 0.04, 0.04, 0.05,
                       *COARSE, "-o", tmp_path / "p.json")
    assert code == 0, err
    assert "box1 weigh(s) 0 kg" in err


def test_a_dmg_records_what_its_build_assumed(plates):
    """build on a bare mesh: the DMG lists every assumed default, info shows it, a plan on it carries it."""
    code, _, err = run("build", plates / "plate_mm.stl", "--units", "mm", "--angle-step", 20, "-o", plates / "d.json")
    assert code == 0, err
    said = [x for x in err.splitlines() if "assumed" in x]
    assert len(said) == 1 and "DMG step: 5 mm (none given)" in said[0] and "angle step" not in said[0]
    assumed = json.loads((plates / "d.json").read_text())["tray"]["assumed"]
    assert assumed[0] == "gripper: yumi (none given)" and assumed[-1] == "DMG step: 5 mm (none given)"
    assert any("0.972 kg" in a for a in assumed) and any("4.90 N" in a for a in assumed) and len(assumed) == 6
    code, out, _ = run("info", plates / "d.json")
    assert code == 0
    lines = out.splitlines()
    first = next(i for i, x in enumerate(lines) if x.startswith("assumed "))
    assert [x.strip() for x in lines[first:first + 6]] == ["assumed     " + assumed[0], *assumed[1:]]
    code, out, _ = run("info", plates / "d.json", "--json")
    assert json.loads(out)["assumed"] == assumed
    code, _, err = run("balance", "--dmg", plates / "d.json", "--com", 0.01, 0.0, "-o", plates / "p.json")
    assert code == 0, err
    assert "assumed gripper: yumi" in err
    plan = json.loads((plates / "p.json").read_text())
    assert plan["dmg"]["assumed"] == assumed
    code, _, err = run("validate", plates / "p.json", plates / "d.json")
    assert code == 0, err


def test_a_dmg_of_a_full_yaml_assumes_nothing(tmp_path):
    code, _, err = run("build", "paper_tray", *COARSE, "-o", tmp_path / "d.json")
    assert code == 0 and "assumed" not in err
    assert "assumed" not in json.loads((tmp_path / "d.json").read_text())["tray"]
    code, out, _ = run("info", tmp_path / "d.json")
    assert "assumed" not in out
