"""No false alarms: random plans (random COMs, 0-3 random boxes near the rim), verified against
the world they were planned in, fail no check -- except the motion check of a plan that itself
says collision_free: false. benchmarks/verify_random.py runs 200 of them."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from support import ROOT

from dmgplan.check.verify import verify_plan
from dmgplan.check.world import Box, World
from dmgplan.errors import DmgplanError
from dmgplan.model.objects import box_object
from dmgplan.planning.planner import Planner, PlanOptions

sys.path.insert(0, str(ROOT / "benchmarks"))
from verify_random import cases, false_alarm  # noqa: E402


@pytest.mark.slow
def test_random_plans_raise_no_false_alarm(tray, dmg5):
    made = 0
    for c in cases(40, seed=23):
        objs = [box_object(b[:3], b[3:], 0.0, name=f"box{i + 1}") for i, b in enumerate(c["boxes"])]
        try:
            plan = Planner(tray, dmg5, objs, PlanOptions()).plan(c["com"], 0.0).to_dict()
        except DmgplanError as exc:
            assert exc.exit_code == 1
            continue
        made += 1
        boxes = [Box(f"box{i + 1}", np.asarray(b[:3]), np.asarray(b[3:]), np.eye(3)) for i, b in enumerate(c["boxes"])]
        rep = verify_plan(plan, dmg5, tray, World(tray, dmg5, boxes, np.asarray(c["com"]), 0.0))
        assert not false_alarm(plan, rep), {k: v["detail"] for k, v in rep["checks"].items() if not v["ok"]}
    assert made >= 30
