"""The tamper corpus (tests/check/check_tamper_cases.py): every edited plan and gait is caught by
its check (exit 1) or refused as bad input (exit 2); none verifies."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from check_tamper_cases import gait_cases, l_plate_cases, plan_cases, violating_cases
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.check.verify import verify_plan
from dmgplan.check.world import Box, World
from dmgplan.errors import InputError
from dmgplan.gait.planner import GaitPlanner
from dmgplan.model.objects import box_object
from dmgplan.planning.planner import Planner, PlanOptions

AWAY = (-0.05, -0.06, 0.02)
"""Centre (m) of the base plan's box object, away from both paths."""


@pytest.fixture(scope="module")
def base(tray, dmg5):
    plan = Planner(tray, dmg5, [box_object(AWAY, (0.02, 0.02, 0.03), 0.0, name="box1")], PlanOptions()).plan([0.05, 0.02], 0.25).to_dict()
    gait = GaitPlanner(tray, dmg5).plan([0.05, 0.04], 0.35).to_dict()
    heavy = Planner(tray, dmg5, [], PlanOptions(mode="force")).plan([-0.03, 0.03], 0.3).to_dict()
    assert plan["collision_free"] and heavy["limit_violations"]
    return {"plan": plan, "gait": gait, "heavy": heavy}


def _world(tray, dmg, doc, spec):
    if not spec:
        return None
    if str(spec.get("objects", "")).startswith("on gripper"):
        g = spec["objects"][len("on gripper ")]
        p = np.asarray(doc["start"][g]["position"], float)
        objs = [Box("box1", p + [0.0, 0.0, 0.012], np.array([0.01, 0.01, 0.01]), np.eye(3))]
    elif spec.get("objects") == "moved onto gripper 2's path":
        p2 = next(p for p in doc["paths"] if p["gripper"] == 2)
        mid = np.asarray(p2["positions"][len(p2["positions"]) // 2], float)
        objs = [Box("box1", mid + [0.0, 0.0, 0.015], np.array([0.02, 0.02, 0.02]), np.eye(3))]
    else:
        objs = [Box.from_spec(o["geometry"], o["name"], "plan") for o in doc["objects"]]
    return World(tray, dmg, objs, np.asarray(doc["com"]), doc["mass"]["objects_kg"])


def run_case(doc, edit, spec, tray, dmg) -> tuple[int, list[str], str]:
    """(exit code, failed checks, message) of verify on an edited copy of ``doc``."""
    world = _world(tray, dmg, doc, spec)
    d = copy.deepcopy(doc)
    out = edit(d)
    d = d if out is None else out
    try:
        rep = verify_plan(d, dmg, tray, world)
    except InputError as exc:
        return 2, [], str(exc)
    bad = [k for k, c in rep["checks"].items() if not c["ok"]]
    return (0 if rep["ok"] else 1), bad, "; ".join(rep["checks"][k]["detail"] for k in bad)


def _all(base):
    return ([(c, "plan") for c in plan_cases(AWAY)] + [(c, "heavy") for c in violating_cases()]
            + [(c, "gait") for c in gait_cases()])


def test_the_corpus_is_large_enough():
    cases = plan_cases(AWAY) + violating_cases() + gait_cases()
    assert len(cases) >= 60 and len({c[0] for c in cases}) == len(cases)


def test_untampered_bases_verify(base, tray, dmg5):
    for name, doc in base.items():
        code, bad, msg = run_case(doc, lambda d: None, {}, tray, dmg5)
        assert code == 0, (name, bad, msg)
    code, bad, msg = run_case(base["plan"], lambda d: None, {"objects": "as planned", "com": 1, "mass": 1}, tray, dmg5)
    assert code == 0, (bad, msg)


@pytest.mark.parametrize("kind", ["plan", "heavy", "gait"])
def test_every_tampered_document_is_caught(base, tray, dmg5, kind):
    missed = []
    for (name, edit, spec, expect), k in _all(base):
        if k != kind:
            continue
        code, bad, msg = run_case(base[k], edit, spec, tray, dmg5)
        if expect == "input":
            if code != 2 or "internal error" in msg:
                missed.append((name, code, bad, msg[:200]))
        elif code != 1 or expect not in bad:
            missed.append((name, code, bad, msg[:200]))
    assert not missed, missed


def test_l_plate_cases_are_caught():
    import math

    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray

    t = Tray.load("l_plate")
    dmg = build_dmg(t, 0.01, math.radians(10))
    plan = Planner(t, dmg, [], PlanOptions()).plan([0.12, 0.12], 0.3).to_dict()
    assert run_case(plan, lambda d: None, {}, t, dmg)[0] == 0
    for name, edit, spec, expect in l_plate_cases():
        code, bad, msg = run_case(plan, edit, spec, t, dmg)
        assert code == 1 and expect in bad, (name, bad, msg)


def test_malformed_plans_exit_2_on_the_command_line(base, tmp_path, dmg5):
    """Through the CLI: exit 2, one line naming the JSON path or the problem, never an internal error."""
    dmg_file = tmp_path / "d5.json"
    dmg5.save(dmg_file)
    runner = CliRunner()
    seen = 0
    for name, edit, _, expect in plan_cases(AWAY):
        if expect != "input":
            continue
        d = copy.deepcopy(base["plan"])
        out = edit(d)
        f = tmp_path / "bad.json"
        f.write_text(json.dumps(d if out is None else out))
        r = runner.invoke(app, ["verify", str(f), "--dmg", str(dmg_file), "-q"])
        assert r.exit_code == 2 and "internal error" not in r.output and "Traceback" not in r.output, (name, r.output)
        assert len(r.output.strip().splitlines()) == 1, (name, r.output)
        seen += 1
    assert seen >= 16
