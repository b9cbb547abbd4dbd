"""Benchmark of tray gaits (``dmgplan gait``): gait length, states expanded and time (a table, not a test).

For each case the DMG is built once (or read from the cache; not timed), then
:meth:`dmgplan.gait.planner.GaitPlanner.plan` is timed in process (median of ``--repeat`` runs; ``search``
is the product-graph search alone, ``plan`` also sets up the goal set and heuristic, times the
trajectory and computes the wrench profile). ``cli`` is the wall-clock time of the whole
``dmgplan gait ... --dmg FILE`` command in a fresh process (interpreter start and imports included),
median of ``--repeat`` runs, for the 10 mm cases. ``plan viol.`` is the number of poses of the
two-slide balance plan that exceed a limit. Run::

    python benchmarks/bench_gait.py            # markdown table on stdout
    python benchmarks/bench_gait.py --quick    # 10 mm / 20 mm cases only

Target: the paper tray at 10 mm DMG resolution in under 2 s (the command, end to end).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# (label, step mm, com (m), mode, goal, solver, limits (N, N m) or None, slow)
CASES = [
    ("default start, torque", 10, (0.05, 0.04), "torque", "balanced", "astar", None, False),
    ("default start, torque", 10, (0.05, 0.04), "torque", "balanced", "dijkstra", None, False),
    ("force balancing, plan's targets", 10, (-0.03, 0.03), "force", "targets", "astar", None, False),
    ("force balancing, plan's targets", 10, (-0.03, 0.03), "force", "targets", "dijkstra", None, False),
    ("force balancing, plan's targets", 10, (-0.03, 0.03), "force", "targets", "sarsa", None, False),
    ("torque limit 0.035 N m", 10, (0.06, 0.0), "torque", "targets", "astar", (4.903325, 0.035), False),
    ("force balancing", 20, (-0.06, 0.0), "force", "balanced", "astar", None, False),
    ("force balancing", 20, (-0.06, 0.0), "force", "balanced", "sarsa", None, False),
    ("default start, torque", 5, (0.05, 0.04), "torque", "balanced", "astar", None, True),
    ("default start, torque", 5, (0.05, 0.04), "torque", "balanced", "dijkstra", None, True),
]

MASS = 0.35


def _cli(exe: str, dmg_file: Path, com, mode, goal, solver, limits, repeat: int) -> float:
    args = [exe, "gait", "--com", *map(str, com), "--mass", str(MASS), "--mode", mode, "--goal", goal,
            "--solver", solver, "--dmg", str(dmg_file), "--quiet", "--out", str(dmg_file.with_name("bench-gait.json"))]
    if limits:
        args += ["--limit-force", str(limits[0]), "--limit-torque", str(limits[1])]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = subprocess.run(args, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if p.returncode != 0:
            return math.nan
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the 5 mm cases")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()

    from dmgplan.dmg.cache import load_or_build
    from dmgplan.errors import InfeasibleError
    from dmgplan.gait.options import GaitOptions
    from dmgplan.gait.planner import GaitPlanner
    from dmgplan.model.gripper import Limits
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    exe = str(Path(sys.executable).parent / "dmgplan")
    tmp = Path(tempfile.mkdtemp(prefix="bench_gait_"))
    dmgs = {}
    print(f"# dmgplan gait benchmark ({platform.node()}, {os.cpu_count()} CPUs, Python {platform.python_version()}); "
          f"objects {MASS} kg on the paper tray\n")
    print("| case | DMG | solver | slides | runs | length (mm) | expanded | search (s) | plan (s) | cli (s) | peak tau (N m) | plan viol. |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, step, com, mode, goal, solver, limits, slow in CASES:
        if slow and a.quick:
            continue
        if step not in dmgs:
            dmg, _ = load_or_build(tray, step / 1000, math.radians(step))
            f = tmp / f"paper{step}.dmg.json"
            dmg.save(f)
            dmgs[step] = (dmg, f)
        dmg, f = dmgs[step]
        lim = Limits(*limits) if limits else None
        opts = GaitOptions(mode=mode, goal=goal, solver=solver, limits=lim, compare_plan=True)
        times, r = [], None
        try:
            for _ in range(a.repeat if solver != "sarsa" else 1):
                t0 = time.perf_counter()
                r = GaitPlanner(tray, dmg, options=opts).plan(list(com), MASS)
                times.append(time.perf_counter() - t0)
        except InfeasibleError as exc:
            print(f"| {label} | {step} mm | {solver} | infeasible: {exc} |||||||||")
            continue
        cli = _cli(exe, f, com, mode, goal, solver, limits, a.repeat) if step == 10 and solver == "astar" else math.nan
        g, s = r["gait"], r["search"]
        pc = r["plan_comparison"] or {}
        print(f"| {label} | {step} mm | {solver} | {g['n_slides']} | {g['n_runs']} | {g['length_m'] * 1000:.1f} | "
              f"{s['expanded']} | {s['time_s']:.3f} | {statistics.median(times):.3f} | "
              f"{'-' if math.isnan(cli) else f'{cli:.2f}'} | {r['wrench_profile']['peak']['torque_Nm']:.3f} | "
              f"{pc.get('limit_violations', '-')} |")


if __name__ == "__main__":
    main()
