"""Reachability of plans on the bundled YuMi, and what reachability-aware targets gain, printed as markdown.

For N random COMs (fixed seed, uniform over x in [-0.12, 0.12] m, y in [-0.09, 0.09] m, 0.25 kg of
objects) on the paper tray at the 5 mm / 5 deg DMG:

1. the planner's own plan (``dmgplan balance``) and its joints (``dmgplan joints``) at the tray pose:
   reachable or not, its smallest joint-limit margin, the time of the joints;
2. the reachability-aware plan (``dmgplan balance --robot yumi``): reachable or not, its margin, its
   cost gap to the optimum, its time.

Printed: how many plans are reachable, how many become reachable with (2), the margin gained on
the plans both reach, the worst FK error, the peak joint speed (fraction of the limit), the times.

With ``--json FILE`` the rows (one per COM) and the summary are also written to FILE: docs/robot.md's
table is made from docs/data/bench_reach.json, written so, and tests/robot/test_robot_bench_reach.py
re-runs its first COMs and compares.

Usage::

    python benchmarks/bench_reach.py [--n 100] [--tray-pose X Y Z QX QY QZ QW] [--json FILE]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np


def run_rows(n: int, seed: int = 5, pose=None) -> tuple[list[dict], tuple[float, ...]]:
    """One row per random COM (see the module docstring) and the tray pose used."""
    from dmgplan.dmg.build import build_dmg
    from dmgplan.errors import InfeasibleError
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner
    from dmgplan.robot.joints import JointsOptions, RobotSpec, load_robot, plan_joints
    from dmgplan.robot.reach import reachable_plan
    from dmgplan.robot.yumi import DEFAULT_TRAY_POSE

    pose = pose or DEFAULT_TRAY_POSE
    tray = Tray.load()
    dmg = build_dmg(tray, 0.005, math.radians(5))
    planner = Planner(tray, dmg)
    rng = np.random.default_rng(seed)
    jopt = JointsOptions(tray_pose=pose)
    rows = []
    robot = None
    for _ in range(n):
        com = (float(rng.uniform(-0.12, 0.12)), float(rng.uniform(-0.09, 0.09)))
        row: dict = {"com": com}
        try:
            plan = planner.plan(com, 0.25)
        except InfeasibleError:
            rows.append({**row, "plan": False})
            continue
        row["plan"] = True
        robot = robot or load_robot(RobotSpec(), plan)
        t0 = time.perf_counter()
        try:
            res = plan_joints(plan, options=jopt, robot=robot)
            row.update(base=True, base_margin=res.stats["joint_margin"]["value"], fk=res.stats["position_error_m"],
                       fk_ang=res.stats["angle_error_rad"], speed=res.stats["peak_speed_ratio"])
        except InfeasibleError as exc:
            row.update(base=False, base_blocker=str(exc))
        row["joints_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            rp = reachable_plan(planner, com, 0.25, joints=jopt)
            row.update(reach=True, reach_margin=rp["robot"]["joint_margin"]["value"], gap=rp["robot"]["choice"]["J_gap"],
                       within=rp["robot"]["choice"]["rule"].startswith("largest"))
        except InfeasibleError as exc:
            row.update(reach=False, blocker=str(exc))
        row["reach_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows, pose


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--tray-pose", type=float, nargs=7, default=None)
    ap.add_argument("--json", default=None, help="also write the rows and the summary to this file")
    args = ap.parse_args()
    t_start = time.perf_counter()

    pose = tuple(args.tray_pose) if args.tray_pose else None
    rows, pose = run_rows(args.n, args.seed, pose)
    planned = [r for r in rows if r["plan"]]
    base = [r for r in planned if r["base"]]
    reach = [r for r in planned if r["reach"]]
    gained = [r for r in planned if r["reach"] and not r["base"]]
    both = [r for r in planned if r["reach"] and r["base"]]
    print(f"## Reachability on the bundled YuMi, tray pose {list(pose)}, {args.n} random COMs (seed {args.seed})\n")
    print("| quantity | value |\n|---|---|")
    print(f"| plans | {len(planned)} of {args.n} |")
    print(f"| reachable as planned (dmgplan joints) | {len(base)} |")
    print(f"| reachable with balance --robot yumi | {len(reach)} ({len(gained)} more; "
          f"{sum(r['within'] for r in reach)} within the tie-break slack) |")
    if both:
        g = [r["reach_margin"] - r["base_margin"] for r in both]
        print(f"| joint-limit margin gained (both reachable) | median {statistics.median(g):.3f} rad, mean "
              f"{statistics.mean(g):.3f} rad, min {min(g):.3f} rad, max {max(g):.3f} rad |")
    if gained:
        print(f"| margin of the plans made reachable | median {statistics.median(r['reach_margin'] for r in gained):.3f} rad, "
              f"min {min(r['reach_margin'] for r in gained):.3f} rad |")
        print(f"| smallest margin, as planned / with --robot | {min(r['base_margin'] for r in both):.3f} / "
              f"{min(r['reach_margin'] for r in both):.3f} rad |")
    if base:
        print(f"| worst FK error | {max(r['fk'] for r in base) * 1e3:.4f} mm, "
              f"{math.degrees(max(r['fk_ang'] for r in base)):.4f} deg |")
        print(f"| peak joint speed | {100 * max(r['speed'] for r in base):.1f} % of its limit |")
        print(f"| dmgplan joints time (in process) | median {statistics.median(r['joints_s'] for r in planned):.3f} s |")
    if reach:
        print(f"| balance --robot extra time | median {statistics.median(r['reach_s'] for r in planned):.2f} s |")
        print(f"| cost gap to the optimum | max {max(r['gap'] for r in reach):.3g} |")

    if args.json:
        import json
        import os
        import platform
        from pathlib import Path

        doc = {"n": args.n, "seed": args.seed, "tray_pose": list(pose), "mass_kg": 0.25, "tray": "paper_tray",
               "dmg": {"step_m": 0.005, "step_deg": 5.0},
               "measured_on": f"{platform.machine()} ({os.cpu_count()} CPUs, Python {platform.python_version()}), "
                              f"{time.strftime('%Y-%m-%d', time.gmtime())}, load {os.getloadavg()[0]:.1f}",
               "wall_s": time.perf_counter() - t_start, "rows": rows}
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
