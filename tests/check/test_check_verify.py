"""``dmgplan verify``: the check passes on real plans and catches tampered ones."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.check.verify import CHECKS, verify_plan
from dmgplan.io.validate import validate_document
from dmgplan.planning.planner import Planner, PlanOptions


@pytest.fixture(scope="module")
def plan(tray, dmg5):
    return Planner(tray, dmg5, [], PlanOptions()).plan([0.1097, -0.0596])


def test_real_plan_verifies(plan, tray, dmg5):
    rep = verify_plan(plan, dmg5, tray)
    assert rep["ok"], rep
    assert list(rep["checks"]) == list(CHECKS)
    validate_document(rep)


def _fails(doc, tray, dmg, check):
    rep = verify_plan(doc, dmg, tray)
    assert not rep["ok"] and not rep["checks"][check]["ok"], rep["checks"][check]
    return rep


def test_path_jump_is_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan.to_dict())
    p = max(d["paths"], key=lambda q: len(q["nodes"]))
    nodes = p["nodes"]
    adj = {int(v) for u, v in dmg5.edges if u == nodes[0]} | {int(u) for u, v in dmg5.edges if v == nodes[0]}
    far = next(n for n in range(dmg5.n_nodes) if n not in adj and n != nodes[0])
    nodes[1] = far
    _fails(d, tray, dmg5, "paths_walk_dmg")


def test_sample_off_path_is_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan.to_dict())
    s = d["trajectory"]["samples"]
    i = len(s) // 2
    s[i]["position"] = (np.asarray(s[i]["position"]) + [0.0, 0.02, 0.0]).tolist()
    _fails(d, tray, dmg5, "samples_on_paths")


def test_halved_torques_are_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan.to_dict())
    d["wrench_profile"]["torque_Nm"] = [v / 2 for v in d["wrench_profile"]["torque_Nm"]]
    _fails(d, tray, dmg5, "wrench_profile")


def test_swapped_regions_are_caught(plan, tray, dmg5):
    d = copy.deepcopy(plan.to_dict())
    d["regions"] = {"1": plan["regions"]["2"], "2": plan["regions"]["1"]}
    _fails(d, tray, dmg5, "targets_in_regions")


def test_cli_exit_codes(plan, tmp_path, dmg5, dmg10):
    good = tmp_path / "plan.json"
    good.write_text(json.dumps(plan.to_dict()))
    dmg_file = tmp_path / "d5.json"
    dmg5.save(dmg_file)
    r = CliRunner().invoke(app, ["verify", str(good), "--dmg", str(dmg_file), "-q"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["ok"] is True
    bad = copy.deepcopy(plan.to_dict())
    bad["wrench_profile"]["torque_Nm"] = [v / 2 for v in bad["wrench_profile"]["torque_Nm"]]
    badf = tmp_path / "bad.json"
    badf.write_text(json.dumps(bad))
    assert CliRunner().invoke(app, ["verify", str(badf), "--dmg", str(dmg_file), "-q"]).exit_code == 1
    other = tmp_path / "d10.json"
    dmg10.save(other)
    r = CliRunner().invoke(app, ["verify", str(good), "--dmg", str(other)])
    assert r.exit_code == 2 and "DMG" in r.output


# ---------------------------------------------------------------------------- property: exit 1 or verified
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from dmgplan.errors import DmgplanError  # noqa: E402
from dmgplan.model.objects import box_object  # noqa: E402

_box = st.tuples(st.sampled_from([-1.0, 1.0]), st.floats(0.09, 0.17), st.floats(-0.11, 0.11),
                 st.floats(0.003, 0.03), st.floats(0.003, 0.03), st.floats(0.003, 0.03))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(com=st.tuples(st.floats(-0.12, 0.12), st.floats(-0.09, 0.09)), boxes=st.lists(_box, max_size=3))
def test_every_plan_exits_1_or_verifies(tray, dmg10, com, boxes):
    """Random boxes near the rim and in the grasp bands, random COMs: each plan either exits 1 or
    passes every check of verify (blocking: a plan never crosses an object)."""
    objs = [box_object((s * x, y, 0.005 + sz / 2), (sx, sy, sz), 0.0, name=f"box{i + 1}")
            for i, (s, x, y, sx, sy, sz) in enumerate(boxes)]
    dmg = dmg10
    try:
        plan = Planner(tray, dmg, objs, PlanOptions(block=True)).plan(list(com), 0.1)
    except DmgplanError as exc:
        assert exc.exit_code == 1
        return
    rep = verify_plan(plan, dmg, tray)
    assert rep["ok"] and plan["collision_free"], {k: c["detail"] for k, c in rep["checks"].items() if not c["ok"]}
