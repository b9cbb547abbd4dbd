"""A DMG's identity covers what a plan depends on; commands refuse a DMG made for another tray,
and with --dmg alone plan on the tray the DMG names."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.identity import check_dmg_matches
from dmgplan.errors import InputError
from dmgplan.model.tray import Tray


@pytest.fixture(scope="module")
def tall():
    t = Tray.load("paper_tray_tall")
    return t, build_dmg(t, 0.02, math.radians(20))


def _edited(dmg, edit):
    d = dmg.to_dict()
    edit(d)
    return DMG.from_dict(d)


def test_identity_survives_a_json_round_trip_and_a_copy(dmg10, tmp_path):
    dmg10.save(tmp_path / "d.json")
    assert DMG.load(tmp_path / "d.json").identity() == dmg10.identity() == dataclasses.replace(dmg10).identity()


@pytest.mark.parametrize("what", ["gripper boxes 0.5 m away", "widths 50 mm", "a normal", "the resolution",
                                  "the mesh hash", "an edge angle", "the clearance"])
def test_identity_covers_what_a_plan_depends_on(dmg10, what):
    def edit(d):
        if what == "gripper boxes 0.5 m away":
            for b in d["gripper"]["boxes"]:
                b["center"][0] += 0.5
        elif what == "widths 50 mm":
            for nd in d["nodes"]:
                nd["width"] = 0.05
        elif what == "a normal":
            d["nodes"][3]["normal"] = [0.0, 0.6, 0.8]
        elif what == "the resolution":
            d["resolution"]["slide_step_m"] = 0.001
        elif what == "the mesh hash":
            d["tray"]["sha256"] = "0" * 64
        elif what == "an edge angle":
            d["edges"][0]["angle"] += 0.1
        else:
            d["gripper"]["clearance"] = 0.002
    assert _edited(dmg10, edit).identity() != dmg10.identity()


def test_a_dmg_for_another_mesh_or_gripper_is_refused(tray, dmg10, tall):
    check_dmg_matches(tray, dmg10)
    with pytest.raises(InputError, match="paper_tray_tall.*not for the tray given, paper_tray"):
        check_dmg_matches(tray, tall[1])
    moved = _edited(dmg10, lambda d: d["gripper"]["boxes"][2]["center"].__setitem__(0, 0.55))
    with pytest.raises(InputError, match="gripper"):
        check_dmg_matches(tray, moved)


def test_commands_refuse_another_trays_dmg_and_take_the_dmgs_tray(tall, tmp_path):
    f = tmp_path / "tall.dmg.json"
    tall[1].save(f)
    runner = CliRunner()
    for cmd in (["balance", "paper_tray", "--com", "0.05", "0.02"], ["gait", "paper_tray", "--com", "0.05", "0.02"],
                ["place", "paper_tray", "--size", "0.06", "0.06", "0.08", "--mass", "0.3"]):
        r = runner.invoke(app, [*cmd, "--dmg", str(f), "-q"])
        assert r.exit_code == 2 and "paper_tray_tall" in r.output and "paper_tray" in r.output, (cmd, r.output)
        assert len(r.output.strip().splitlines()) == 1
    r = runner.invoke(app, ["balance", "--com", "0.05", "0.02", "--dmg", str(f), "-q", "--out", str(tmp_path / "p.json")])
    assert r.exit_code == 0, r.output
    plan = json.loads((tmp_path / "p.json").read_text())
    assert plan["tray"]["name"] == "paper_tray_tall" and plan["tray"]["mass_kg"] == pytest.approx(Tray.load("paper_tray_tall").config.mass)
    r = runner.invoke(app, ["verify", str(tmp_path / "p.json"), "--dmg", str(f), "-q"])
    assert r.exit_code == 0, r.output


def test_a_plan_does_not_verify_against_a_dmg_with_moved_gripper_boxes(tray, dmg10, tmp_path):
    from dmgplan.planning.planner import Planner, PlanOptions

    plan = Planner(tray, dmg10, [], PlanOptions()).plan([0.05, 0.02], 0.25)
    moved = _edited(dmg10, lambda d: [b["center"].__setitem__(0, b["center"][0] + 0.5) for b in d["gripper"]["boxes"]])
    f, p = tmp_path / "moved.json", tmp_path / "plan.json"
    moved.save(f)
    doc = copy.deepcopy(plan.to_dict())
    doc["dmg"]["identity"] = moved.identity()  # even with the identity edited to match: another gripper
    p.write_text(json.dumps(doc))
    r = CliRunner().invoke(app, ["verify", str(p), "--dmg", str(f), "-q"])
    assert r.exit_code == 2 and "gripper" in r.output, r.output


def test_the_l_plates_hole_is_not_surface():
    """A contact over the L-plate's 80 mm hole (centre at the origin) is 40 mm from any face."""
    from dmgplan.check.sat import point_triangle_distance

    t = Tray.load("l_plate")
    d = point_triangle_distance(np.array([[0.0, 0.0, 0.005], [0.1, 0.0, 0.005]]), t.mesh.triangles)
    assert d[0] == pytest.approx(0.04, abs=1e-3) and d[1] < 1e-9
