"""Count plans with a colliding motion or a region violation, for random COMs and box objects.

For N random COMs (fixed seed) with 0-3 random boxes near the tray's rim, plans each case with the
dmgplan found on ``sys.path`` (run it with ``PYTHONPATH`` pointing at an old checkout to count
before a fix) and re-checks every plan with ``dmgplan.check.verify`` of *this* checkout. Prints a
table: plans made, plans that exit 1, plans that claim collision_free but fail the motion check,
plans with a target outside its region, and plans that fail any verify check (false alarms: the
world -- the case's boxes, COM and mass -- is given to verify, as a user would).

Usage: python benchmarks/verify_random.py [N] [--old PATH]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent.parent


STARTS = np.array([[-0.1285, 0.0], [0.1565, 0.0]])
"""The paper tray's start contacts (x, y, m): boxes are kept 35 mm away (a box inside a gripper's
start grasp is not a plannable scene)."""


def cases(n: int, seed: int = 11):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        com = [float(rng.uniform(-0.12, 0.12)), float(rng.uniform(-0.09, 0.09))]
        boxes = []
        for _ in range(int(rng.integers(0, 4))):
            side = rng.choice([-1.0, 1.0])
            x = side * float(rng.uniform(0.10, 0.16))
            y = float(rng.uniform(-0.10, 0.10))
            while np.min(np.linalg.norm(STARTS - [x, y], axis=1)) < 0.035:
                x = side * float(rng.uniform(0.10, 0.16))
                y = float(rng.uniform(-0.10, 0.10))
            s = rng.uniform(0.004, 0.02, 3)
            boxes.append([x, y, 0.005 + s[2] / 2, *s.tolist()])
        out.append({"com": com, "boxes": boxes})
    return out


PLAN = r"""
import json, sys
from dmgplan.model.tray import Tray
from dmgplan.dmg.cache import load_or_build
from dmgplan.model.objects import box_object
from dmgplan.planning.planner import Planner, PlanOptions
from dmgplan.errors import DmgplanError
tray = Tray.load()
dmg, _ = load_or_build(tray, 0.005)
for line in sys.stdin:
    c = json.loads(line)
    objs = [box_object(b[:3], b[3:], 0.0, name=f"box{i + 1}") for i, b in enumerate(c["boxes"])]
    try:
        print(json.dumps(Planner(tray, dmg, objs, PlanOptions()).plan(c["com"], 0.0).to_dict()))
    except DmgplanError as e:
        print(json.dumps({"error": str(e)}))
    sys.stdout.flush()
"""


def plan_all(cs, pythonpath: str | None):
    import os

    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    r = subprocess.run([sys.executable, "-c", PLAN], input="\n".join(json.dumps(c) for c in cs), text=True,
                       capture_output=True, env=env, check=True, cwd="/")
    return [json.loads(x) for x in r.stdout.splitlines()]


def false_alarm(plan: dict, report: dict) -> bool:
    """A check fails on a plan whose claims are honest: any failure when it says collision_free,
    anything but the motion check when it says collision_free: false (that failure is the claim)."""
    bad = {k for k, c in report["checks"].items() if not c["ok"]}
    return bool(bad) if plan.get("collision_free", True) else bad != {"motion_collision_free"}


def count(plans, cs):
    sys.path.insert(0, str(HERE))
    from dmgplan.check.verify import verify_plan
    from dmgplan.check.world import Box, World
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    dmg, _ = load_or_build(tray, 0.005)
    row = {"plans": 0, "exit 1": 0, "claims safe, motion collides": 0, "rotation collides": 0,
           "region violation": 0, "rotation or region": 0, "any check fails": 0, "false alarms": 0}
    fails: dict[str, int] = {}
    for p, c in zip(plans, cs):
        if "error" in p:
            row["exit 1"] += 1
            continue
        row["plans"] += 1
        boxes = [Box(f"box{i + 1}", np.asarray(b[:3]), np.asarray(b[3:]), np.eye(3)) for i, b in enumerate(c["boxes"])]
        rep = verify_plan(p, dmg, tray, World(tray, dmg, boxes, np.asarray(c["com"]), 0.0))
        ch = rep["checks"]
        bad_motion = p.get("collision_free", True) and not ch["motion_collision_free"]["ok"]
        row["claims safe, motion collides"] += bool(bad_motion)
        rot = ch["motion_collision_free"].get("while") in ("turning in place", "at rest")
        row["rotation collides"] += rot
        row["region violation"] += not ch["targets_in_regions"]["ok"]
        row["rotation or region"] += rot or not ch["targets_in_regions"]["ok"]
        row["any check fails"] += not rep["ok"]
        row["false alarms"] += bool(false_alarm(p, rep))
        for k, c in ch.items():
            if not c["ok"]:
                fails[k] = fails.get(k, 0) + 1
    print("failing checks:", fails, file=sys.stderr)
    return row


def main(argv):
    n = int(argv[1]) if len(argv) > 1 and not argv[1].startswith("-") else 200
    old = argv[argv.index("--old") + 1] if "--old" in argv else None
    cs = cases(n)
    rows = {}
    if old:
        rows["before (" + old + ")"] = count(plan_all(cs, f"{old}:{old}/cli"), cs)
    rows["after (this checkout)"] = count(plan_all(cs, str(HERE)), cs)
    keys = list(next(iter(rows.values())))
    print(f"{n} random COMs, 0-3 random boxes near the rim")
    print("| code | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for name, r in rows.items():
        print(f"| {name} | " + " | ".join(str(r[k]) for k in keys) + " |")


if __name__ == "__main__":
    main(sys.argv)
