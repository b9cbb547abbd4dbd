"""Print the tamper corpus table: each edited plan or gait, the check that caught it, the exit code.

The cases are tests/check/check_tamper_cases.py (the test suite runs the same corpus,
tests/check/test_check_tamper.py). Usage: python benchmarks/verify_tamper.py [--markdown]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE / "tests" / "check"))


def main(argv) -> int:
    from check_tamper_cases import gait_cases, l_plate_cases, plan_cases, violating_cases
    from test_check_tamper import AWAY, run_case

    from dmgplan.dmg.build import build_dmg
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.gait.planner import GaitPlanner
    from dmgplan.model.objects import box_object
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner, PlanOptions

    tray = Tray.load()
    dmg, _ = load_or_build(tray, 0.005, math.radians(5))
    bases = {"plan": Planner(tray, dmg, [box_object(AWAY, (0.02, 0.02, 0.03), 0.0, name="box1")], PlanOptions()).plan([0.05, 0.02], 0.25),
             "heavy": Planner(tray, dmg, [], PlanOptions(mode="force")).plan([-0.03, 0.03], 0.3),
             "gait": GaitPlanner(tray, dmg).plan([0.05, 0.04], 0.35)}
    lp = Tray.load("l_plate")
    lp_dmg = build_dmg(lp, 0.01, math.radians(10))
    bases["l_plate"] = Planner(lp, lp_dmg, [], PlanOptions()).plan([0.12, 0.12], 0.3)
    rows = [(c, "l_plate") for c in l_plate_cases()] + [(c, "plan") for c in plan_cases(AWAY)] + [(c, "heavy") for c in violating_cases()] + [(c, "gait") for c in gait_cases()]
    print("| # | case | expected | caught by | exit |")
    print("|---:|---|---|---|---:|")
    missed = 0
    for i, ((name, edit, spec, expect), kind) in enumerate(rows, start=1):
        t, d = (lp, lp_dmg) if kind == "l_plate" else (tray, dmg)
        code, bad, msg = run_case(bases[kind], edit, spec, t, d)
        caught = "bad input: " + msg.split(": ", 1)[-1][:70] if code == 2 else ", ".join(bad)
        ok = (code == 2) if expect == "input" else (code == 1 and expect in bad)
        missed += not ok
        print(f"| {i} | {name} | {expect} | {caught} | {code}{'' if ok else ' MISSED'} |")
    print(f"\n{len(rows)} cases, {len(rows) - missed} caught as expected, {missed} missed")
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
