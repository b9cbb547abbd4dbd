"""``dmgplan verify``: the re-check passes on real plans and catches tampered ones."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.io.validate import validate_document
from dmgplan.io.verify import verify_plan
from dmgplan.planning.planner import Planner, PlanOptions


@pytest.fixture(scope="module")
def plan(tray, dmg5):
    return Planner(tray, dmg5, [], PlanOptions()).plan([0.1097, -0.0596])


def test_real_plan_verifies(plan, tray, dmg5):
    rep = verify_plan(plan, dmg5, tray)
    assert rep["ok"], rep
    assert set(rep["checks"]) == {"paths_walk_dmg", "targets_in_regions", "samples_on_paths", "motion_collision_free",
                                  "timing", "wrench_profile"}
    validate_document(rep)


def _fails(doc, tray, dmg, check):
    rep = verify_plan(doc, dmg, tray)
    assert not rep["ok"] and not rep["checks"][check]["ok"], rep["checks"][check]
    return rep


def test_path_jump_is_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan)
    p = max(d["paths"], key=lambda q: len(q["nodes"]))
    nodes = p["nodes"]
    adj = {int(v) for u, v in dmg5.edges if u == nodes[0]} | {int(u) for u, v in dmg5.edges if v == nodes[0]}
    far = next(n for n in range(dmg5.n_nodes) if n not in adj and n != nodes[0])
    nodes[1] = far
    _fails(d, tray, dmg5, "paths_walk_dmg")


def test_sample_off_path_is_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan)
    s = d["trajectory"]["samples"]
    i = len(s) // 2
    s[i]["position"] = (np.asarray(s[i]["position"]) + [0.0, 0.02, 0.0]).tolist()
    _fails(d, tray, dmg5, "samples_on_paths")


def test_halved_torques_are_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan)
    d["wrench_profile"]["torque_Nm"] = [v / 2 for v in d["wrench_profile"]["torque_Nm"]]
    _fails(d, tray, dmg5, "wrench_profile")


def test_swapped_regions_are_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan)
    d["regions"] = {"1": plan["regions"]["2"], "2": plan["regions"]["1"]}
    _fails(d, tray, dmg5, "targets_in_regions")


def test_cli_exit_codes(plan, tmp_path, dmg5, dmg10):
    good = tmp_path / "plan.json"
    good.write_text(json.dumps(plan))
    dmg_file = tmp_path / "d5.json"
    dmg5.save(dmg_file)
    r = CliRunner().invoke(app, ["verify", str(good), "--dmg", str(dmg_file), "-q"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["ok"] is True
    bad = copy.deepcopy(plan)
    bad["wrench_profile"]["torque_Nm"] = [v / 2 for v in bad["wrench_profile"]["torque_Nm"]]
    badf = tmp_path / "bad.json"
    badf.write_text(json.dumps(bad))
    assert CliRunner().invoke(app, ["verify", str(badf), "--dmg", str(dmg_file), "-q"]).exit_code == 1
    other = tmp_path / "d10.json"
    dmg10.save(other)
    r = CliRunner().invoke(app, ["verify", str(good), "--dmg", str(other)])
    assert r.exit_code == 2 and "DMG" in r.output
