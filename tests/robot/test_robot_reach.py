"""Reachability-aware targets (``balance --robot yumi``): a reachable plan within the tie-break slack,
re-checked by an independent joints run and the checker; a tray pose out of reach refused."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.balance.tiebreak import DEFAULT_TIE_TOL  # noqa: E402
from dmgplan.check.joints import check_joints  # noqa: E402
from dmgplan.errors import InfeasibleError  # noqa: E402
from dmgplan.io.validate import validate_document  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import JointsOptions, plan_joints  # noqa: E402
from dmgplan.robot.reach import reachable_plan  # noqa: E402


@pytest.fixture(scope="module")
def planner(dmg5):
    return Planner(Tray.load(), dmg5)


@pytest.fixture(scope="module")
def rplan(planner):
    return reachable_plan(planner, (0.05, 0.02), 0.25)


@pytest.mark.slow
def test_the_plan_is_reachable_within_the_slack_and_says_so(rplan, planner):
    rb = rplan["robot"]
    validate_document(rplan)
    assert rb["name"] == "yumi" and rb["tray_pose"]["position"] == [0.4, 0.0, 0.1]
    w = rplan["weights"]
    assert "within the tie-break slack" in rb["choice"]["rule"]
    assert rb["choice"]["J"] <= rb["choice"]["J_optimum"] + DEFAULT_TIE_TOL * (w["alpha"] + w["beta"]) + 1e-15
    # an independent run of the joints on the plan reaches it with the margin recorded, and the checker agrees
    res = plan_joints(rplan)
    assert res.stats["joint_margin"]["value"] == pytest.approx(rb["joint_margin"]["value"], abs=1e-9)
    assert check_joints(rplan, res.to_dict()).ok
    assert rb["planner_pair"]["reachable"] is True
    # the planner is left as it was: its own plan is unchanged
    assert planner.plan((0.05, 0.02), 0.25)["targets"]["1"]["angle_rule"] != "reach"


def test_a_tray_pose_out_of_reach_is_refused_naming_the_blocker(planner):
    pose = (1.5, 0.0, 0.1, 0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
    with pytest.raises(InfeasibleError, match="gripper 1's start grasp .* is out of reach .* no target pair"):
        reachable_plan(planner, (0.05, 0.02), 0.25, joints=JointsOptions(tray_pose=pose))


def test_cli_tray_pose_needs_robot():
    r = CliRunner().invoke(app, ["balance", "--com", "0.05", "0.02", "--tray-pose", "0.4", "0", "0.1", "0", "0", "0", "1"])
    assert r.exit_code == 2 and r.stderr.strip().startswith("dmgplan: error: --robot")
