"""``dmgplan verify PLAN --joints J``: the joint-space checks join verify's report; a joints document of
another plan is bad input (exit 2)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.core.jsonio import write_json  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402


def run(*args):
    r = CliRunner().invoke(app, [str(a) for a in args])
    return r.exit_code, r.stdout, r.stderr


@pytest.fixture(scope="module")
def files(tmp_path_factory, dmg5):
    d = tmp_path_factory.mktemp("verify_joints")
    tray = Tray.load()
    write_json(d / "plan.json", Planner(tray, dmg5).plan((0.05, 0.02), 0.25))
    write_json(d / "other.json", Planner(tray, dmg5).plan((-0.05, 0.03), 0.25))
    dmg5.save(d / "d.json")
    code, _, err = run("joints", d / "plan.json", "--out", d / "joints.json", "-q")
    assert code == 0, err
    return d


def test_joint_checks_join_the_report(files):
    code, out, err = run("verify", files / "plan.json", "--dmg", files / "d.json", "--joints", files / "joints.json", "-q")
    assert code == 0, err
    rep = json.loads(out)
    names = {k for k in rep["checks"] if k.startswith("joints: ")}
    assert {"joints: poses", "joints: limits", "joints: static_arm", "joints: plan"} <= names
    assert rep["ok"] and all(rep["checks"][k]["ok"] for k in names)
    assert rep["inputs"]["joints"].startswith("given")


def test_joints_of_another_plan_are_bad_input(files):
    code, _, err = run("verify", files / "other.json", "--dmg", files / "d.json", "--joints", files / "joints.json")
    assert code == 2 and err.count("\n") == 1 and "--joints" in err


def test_a_plan_is_not_a_joints_document(files):
    code, _, err = run("verify", files / "plan.json", "--dmg", files / "d.json", "--joints", files / "plan.json")
    assert code == 2 and "not a joints document" in err
