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
    assert "dmgplan: tray: assumed gripper: yumi (none given); mass 0.972 kg" in err  # the mesh's order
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
    assert "assumed gripper: yumi (none given); mass 0.972 kg" in err  # what the verdict rests on is said too
    code, _, err = run("balance", "--com", 0.0, 0.0, "--mass", 100, *COARSE, "-o", plates / "h.json", "--strict")
    assert code == 1 and "beyond what the two arms can carry" in err and not (plates / "h.json").exists()


def test_a_plan_for_an_impossible_load_says_so_itself(tmp_path):
    """--mass 100 without --strict: the document says it is not a plan to execute, and verify checks that claim."""
    code, _, err = run("balance", "--com", 0.0, 0.0, "--mass", 100, *COARSE, "-o", tmp_path / "h.json")
    assert code == 0 and err.count("the load (100.186 kg, 982.49 N) is beyond what the two arms can carry") == 1, err
    assert "WARNING: not a plan to execute" in err
    plan = json.loads((tmp_path / "h.json").read_text())
    # 100.186 kg x 9.80665 m/s^2 = 982.49 N, each arm >= 491.24 N against 4.90 N
    assert plan["beyond_capacity"].startswith("the load (100.186 kg, 982.49 N)") and "491.24 N" in plan["beyond_capacity"]
    assert run("validate", tmp_path / "h.json")[0] == 0
    code, out, _ = run("verify", tmp_path / "h.json")
    assert json.loads(out)["checks"]["claims"]["ok"]
    code, out, _ = run("verify", tmp_path / "h.json", "--mass", 0.1)   # a light world: the claim no longer holds
    assert code == 1 and "says the load is beyond the arms' capacity" in json.loads(out)["checks"]["claims"]["detail"]
    assert run("balance", "--com", 0.0, 0.0, "--mass", 0.1, *COARSE, "-o", tmp_path / "ok.json", "-q")[0] == 0
    assert "beyond_capacity" not in json.loads((tmp_path / "ok.json").read_text())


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
    # no objects' mass: a COM 36 mm from the paper tray's own (x 14 mm) has no load to put it there
    code, _, err = run(*cmd, "--com", 0.05, 0.0, *extra, "-o", tmp_path / "w")
    assert code == 0 and err.count("the objects' mass is 0 but the COM [0.05, 0.0, 0.0025] m differs from the "
                                   "tray's own COM [0.014, 0.0, 0.0025] m") == 1, err
    code, _, err = run(*cmd, "--com", 0.014, 0.0, *extra, "-o", tmp_path / "v")
    assert code == 0 and "objects' mass is 0" not in err, err


def test_a_box_without_a_mass_is_said(tmp_path):
    code, _, err = run("balance", "--mode", "force", "--com", 0.02, 0.0, "--object-box", 0.0, -0.05, 0.03, 0.04, 0.04, 0.05,
                       *COARSE, "-o", tmp_path / "p.json")
    assert code == 0, err
    assert "box1 weigh(s) 0 kg" in err and "the objects' mass is 0 but the COM [0.02, 0.0, 0.0025] m" in err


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


def test_every_output_records_what_was_assumed(plates):
    """A bare mesh's defaults are in every document made on it: estimate, placement, verify report, joints, a
    simulated log's header; each said once on stderr."""
    tray = ["--tray", plates / "plate_mm.stl", "--units", "mm"]
    code, _, err = run("simulate", *tray, "--com", 0.02, 0.01, "--mass", 0.05, "--samples", 20, "-o", plates / "log.csv")
    assert code == 0 and err.count("assumed gripper: yumi") == 1, err
    header = [x for x in (plates / "log.csv").read_text().splitlines() if x.startswith("#")]
    assert any(x.startswith("# assumed: gripper: yumi (none given)") and "0.972 kg" in x for x in header)
    code, _, err = run("estimate", plates / "log.csv", *tray, "-o", plates / "e.json")
    assert code == 0 and err.count("assumed gripper: yumi") == 1, err
    assumed = json.loads((plates / "e.json").read_text())["assumed"]
    assert assumed[0] == "gripper: yumi (none given)" and any("0.972 kg" in a for a in assumed)
    code, _, err = run("place", *tray, "--size", 0.03, 0.03, 0.03, "--mass", 0.01, "--grid-step", 40, "--step", 20,
                       "-o", plates / "pl.json")
    assert code == 0, err
    assert "at 20 mm / 5 deg (assumed DMG angle step: 5 deg, none given)" in err   # the DMG's own default, said
    assert json.loads((plates / "pl.json").read_text())["tray"]["assumed"] == assumed
    code, _, err = run("balance", *tray, "--com", 0.02, 0.01, *COARSE, "-o", plates / "p.json", "-q")
    assert code == 0, err
    code, _, err = run("verify", plates / "p.json", *tray, "-o", plates / "v.json")
    assert code == 0 and err.count("assumed gripper: yumi") == 1, err
    assert json.loads((plates / "v.json").read_text())["assumed"] == assumed
    code, _, err = run("validate", plates / "e.json", plates / "pl.json", plates / "v.json")
    assert code == 0, err


def test_joints_record_the_robot_defaults_they_assumed(plates, tmp_path):
    pytest.importorskip("pinocchio")
    code, _, err = run("balance", "--com", 0.05, 0.02, "--mass", 0.25, *COARSE, "-o", tmp_path / "p.json", "-q")
    assert code == 0, err
    code, _, err = run("joints", tmp_path / "p.json", "-o", tmp_path / "j.json")
    assert code == 0, err
    said = [x for x in err.splitlines() if "assumed" in x]
    assert len(said) == 1 and "robot: yumi (bundled; none given)" in said[0]
    assert "tray pose: position [0.4, 0.0, 0.1] m, quaternion [0.0, 0.0, 0.7071, 0.7071]" in said[0]
    doc = json.loads((tmp_path / "j.json").read_text())
    assert doc["assumed"][0] == "robot: yumi (bundled; none given)" and len(doc["assumed"]) == 4
    code, _, err = run("joints", tmp_path / "p.json", "--tray-pose", 0.4, 0, 0.1, 0, 0, 0.7071, 0.7071, "--arms", "1=right",
                       "2=left", "-o", tmp_path / "j2.json")
    assert code == 0, err
    assert not any(a.startswith(("tray pose", "arms")) for a in json.loads((tmp_path / "j2.json").read_text())["assumed"])
    assert run("validate", tmp_path / "j.json", tmp_path / "j2.json")[0] == 0


def test_the_com_rule_in_verify_and_estimate(tmp_path):
    """verify --com and estimate --prior/--truth: the same warning and refusal as balance, naming the flag."""
    assert run("balance", "--com", 0.05, 0.02, *COARSE, "-o", tmp_path / "p.json", "-q")[0] == 0
    code, _, err = run("verify", tmp_path / "p.json", "--com", 0.3, 0.0, "-o", tmp_path / "v.json")
    assert "lies 136 mm outside the tray's footprint" in err
    code, _, err = run("verify", tmp_path / "p.json", "--com", 0.05, 0.02, 0.5)
    assert code == 2 and "--com: the COM [0.05, 0.02, 0.5] m is far outside the tray" in err
    code, _, err = run("verify", tmp_path / "p.json", "--mass", -1)
    assert code == 2 and "--mass must be a finite number >= 0 kg, got -1" in err
    assert run("simulate", "--com", 0.04, -0.03, "--mass", 0.3, "--samples", 20, "-o", tmp_path / "l.csv", "-q")[0] == 0
    code, _, err = run("estimate", tmp_path / "l.csv", "--prior", 0.3, 0.0, 0.0025, "-o", tmp_path / "e.json")
    assert code == 0 and "--prior: the COM [0.3, 0.0, 0.0025] m lies 136 mm outside the tray's footprint" in err
    code, _, err = run("estimate", tmp_path / "l.csv", "--truth", 0.05, 0.02, 0.5, "-o", tmp_path / "e.json")
    assert code == 2 and "--truth: the COM [0.05, 0.02, 0.5] m is far outside the tray" in err


@pytest.mark.parametrize("args, said", [
    (["balance", "--com", 0.0, 0.0, "--mass", -1], "--mass must be a finite number >= 0 kg, got -1"),
    (["gait", "--com", 0.0, 0.0, "--mass", -1], "--mass must be a finite number >= 0 kg, got -1"),
    (["simulate", "--com", 0.0, 0.0, "--mass", -1], "--mass must be a finite number >= 0 kg, got -1"),
    (["verify", "PLAN", "--mass", -1], "--mass must be a finite number >= 0 kg, got -1"),
    (["place", "--size", 0.06, 0.06, 0.08, "--mass", -1], "--mass must be a finite number > 0 kg, got -1"),
    (["balance", "--com", 0.0, 0.0, "--object-box", 0, 0, 0.02, 0.04, 0.04, 0.04, "--object-mass", -1],
     "--object-mass must be a finite number >= 0 kg, got -1"),
    (["balance", "--com", 0.0, 0.0, "--object", "OBJECT"], "ob.yaml: key 'mass' must be a finite number >= 0 kg, got -1"),
    (["build", "TRAY"], "tray.yaml: key 'mass' must be a finite number > 0 kg, got -1"),
])
def test_one_wording_for_a_bad_mass(tmp_path, args, said):
    (tmp_path / "ob.yaml").write_text("mass: -1\nbox: {size: [0.04, 0.04, 0.04]}\n")
    (tmp_path / "tray.yaml").write_text("mesh: plate_mm.stl\nunits: mm\nmass: -1\n")
    trimesh.creation.box((300, 200, 6)).export(tmp_path / "plate_mm.stl")
    (tmp_path / "plan.json").write_text('{"schema": "dmgplan.plan/1"}')
    subst = {"PLAN": tmp_path / "plan.json", "OBJECT": tmp_path / "ob.yaml", "TRAY": tmp_path / "tray.yaml"}
    code, _, err = run(*[subst.get(a, a) if isinstance(a, str) else a for a in args], *COARSE[:2] if args[0] == "build" else [],
                       "-o", tmp_path / "out")
    assert code == 2 and said in err and len(err.strip().splitlines()) == 1, err


def test_a_misspelt_config_key_gets_a_suggestion(tmp_path):
    trimesh.creation.box((300, 200, 6)).export(tmp_path / "plate_mm.stl")
    (tmp_path / "tray.yaml").write_text("mesh: plate_mm.stl\nunits: mm\nmas: 0.5\n")
    code, _, err = run("build", tmp_path / "tray.yaml")
    assert code == 2 and "unknown key 'mas' (did you mean 'mass'?" in err
