"""Rotation directions chosen by reachability (dmgplan.robot.reach.DirectionRank through the planner's
``motion_rank`` hook), against an oracle that turns the plan's rotations the other way round itself.

The bundled trays have no node free at every angle, so the DMG is the paper tray's with one plan's path
nodes widened to the full circle (as in tests/planning/test_rotation_directions.py; the suite's verify is
off for the same reason). The oracle rewrites the planner's own plan: each in-place rotation (a run of
samples of one gripper at one contact point) is replaced by the same number of equal steps as the planner
would take (5 deg at most) the other way round; each combination is solved by ``plan_joints``.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan.errors import InfeasibleError  # noqa: E402
from dmgplan.io.validate import validate_document  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import JointsOptions, RobotSpec, load_robot, plan_joints  # noqa: E402
from dmgplan.robot.reach import DirectionRank  # noqa: E402

COM, MASS = (0.066, -0.049), 0.25
STEP = math.radians(5)          # the planner's rotation sample spacing (docs/theory.md#along-the-plan)


@pytest.fixture(autouse=True)
def _unchecked(monkeypatch, _verify_every_plan):
    monkeypatch.setattr(Planner, "plan", Planner.plan.__wrapped__)


@pytest.fixture(scope="module")
def free_planner(dmg5):
    tray = Tray.load()
    plain = Planner(tray, dmg5).plan(COM, MASS)
    k = dmg5.resolution.angle_samples
    start, end = np.array(dmg5.arc_start), np.array(dmg5.arc_end)
    for p in plain["paths"]:
        for n in p["nodes"]:
            start[n], end[n] = 0.0, 2 * math.pi * (k - 1) / k
    return Planner(tray, dataclasses.replace(dmg5, arc_start=start, arc_end=end))


def _runs(samples) -> list[tuple[int, int, float]]:
    """``(first, last, turn)`` of every in-place rotation: sample indices (``first`` the sample before it
    starts) and the signed turn (rad), the steps taken the short way and summed."""
    out, i = [], 1
    while i < len(samples):
        a, b = samples[i - 1], samples[i]
        if a["gripper"] == b["gripper"] and np.allclose(a["position"], b["position"], atol=1e-12) \
                and abs((b["angle"] - a["angle"] + math.pi) % (2 * math.pi) - math.pi) > 1e-12:
            j, turn = i, 0.0
            while j < len(samples) and samples[j]["gripper"] == a["gripper"] and \
                    np.allclose(samples[j]["position"], a["position"], atol=1e-12) and \
                    abs(step := (samples[j]["angle"] - samples[j - 1]["angle"] + math.pi) % (2 * math.pi) - math.pi) > 1e-12:
                turn += step
                j += 1
            out.append((i - 1, j - 1, turn))
            i = j
        else:
            i += 1
    return out


def _reversed(plan, which) -> dict:
    """The plan document with the rotation runs numbered ``which`` turned the other way round."""
    doc = copy.deepcopy(dict(plan))
    old = doc["trajectory"]["samples"]
    new, last = [], 0
    for k, (i0, i1, turn) in enumerate(_runs(old)):
        new += old[last:i0 + 1]
        last = i1 + 1
        if k not in which:
            new += old[i0 + 1:i1 + 1]
            continue
        other = turn - math.copysign(2 * math.pi, turn)
        n = math.ceil(abs(other) / STEP - 1e-9)
        t0, t1 = old[i0]["t"], old[i1]["t"]
        for j in range(1, n + 1):
            new.append({**old[i0], "t": t0 + (t1 - t0) * j / n, "angle": (old[i0]["angle"] + other * j / n) % (2 * math.pi)})
    new += old[last:]
    doc["trajectory"]["samples"] = new
    return doc


def _margin(doc, robot):
    try:
        return plan_joints(doc, robot=robot).stats["joint_margin"]["value"]
    except InfeasibleError:
        return None


@pytest.mark.slow
def test_the_directions_with_the_largest_margin_are_kept_and_recorded(free_planner):
    own = free_planner.plan(COM, MASS)
    robot = load_robot(RobotSpec(), own)
    runs = _runs(own["trajectory"]["samples"])
    assert len(runs) >= 2
    oracle = {}
    for r in range(len(runs) + 1):
        for which in itertools.combinations(range(len(runs)), r):
            oracle[which] = _margin(_reversed(own, set(which)), robot)
    reached = {w: m for w, m in oracle.items() if m is not None}
    assert reached, "the oracle reaches no direction combination"
    best = max(reached.values())

    rank = DirectionRank(RobotSpec(), JointsOptions(), robot)
    plan = free_planner.plan(COM, MASS, motion_rank=rank)
    block = rank.block(plan)
    chosen = [t["turn_rad"] for t in block["free_turns"]]
    got = _runs(plan["trajectory"]["samples"])
    assert [g[2] for g in got] == pytest.approx(chosen, abs=1e-9)          # the block says what the plan turns
    assert plan_joints(plan, robot=robot).stats["joint_margin"]["value"] == pytest.approx(best, abs=1e-9)
    assert block["planner_directions"]["joint_margin"] == pytest.approx(oracle[()], abs=1e-9)
    assert block["margin_gain_rad"] == pytest.approx(best - oracle[()], abs=1e-9)
    assert block["variants_reached"] == len(reached) and block["variants"] == len(oracle)
    flipped = tuple(k for k, (a, b) in enumerate(zip(runs, got)) if abs(a[2] - b[2]) > 1e-9)
    assert oracle[flipped] == pytest.approx(best, abs=1e-9)
    validate_document(plan.with_blocks(robot={"name": "yumi", "urdf": "", "sha256": "", "tray_pose": {
        "position": [0, 0, 0], "quaternion": [0, 0, 0, 1]}, "joint_margin": {"value": best, "joint": ""},
        "choice": {"rule": "", "J": 0.0, "J_optimum": 0.0, "J_gap": 0.0}, "planner_pair": {"reachable": True},
        "rotations": block}))
