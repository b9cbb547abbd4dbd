"""Benchmark of the beyond-the-paper features on the paper tray's default DMG, as markdown.

1. Robust targets: for 5 anisotropic COM covariances (fixed COMs and seeds), the rms torque error of
   the robust targets (``balance --com-cov``) and of the mean-only targets (``balance``), measured by
   sampling 4,000 COMs from each covariance (the sampled truth), next to the closed form.
2. Least sliding: over 100 random COMs (fixed seed, an object of 0.25 kg), the sliding (total path
   length and Algorithm 1 cost) of the optimum and of ``--torque-tolerance 0.02``, and how often the
   start grasps already satisfy the tolerance (zero sliding).
3. Placement: the time to evaluate every placement of a 60 x 60 x 80 mm box on the 5 mm grid
   (median of 3), without and with an object already on the tray.

Usage::

    python benchmarks/bench_beyond.py [--section 1|2|3] [--coms 100] [--step MM]

The DMG comes from the cache (``$DMGPLAN_CACHE``), built on the first run. Timings depend on the
machine and its load (printed).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

COVARIANCES = [  # (1-sigma along, 1-sigma across (m), angle of the long axis (deg), COM (m))
    (0.020, 0.0015, 45.0, (0.05, 0.02)),
    (0.020, 0.0015, -45.0, (0.05, 0.02)),
    (0.015, 0.003, 30.0, (-0.03, 0.04)),
    (0.025, 0.002, 90.0, (0.02, -0.03)),
    (0.010, 0.001, 0.0, (-0.05, -0.02)),
]
MASS = 0.25


def _cov(long_m, across_m, deg):
    a = math.radians(deg)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    S = np.zeros((3, 3))
    S[:2, :2] = R @ np.diag([long_m ** 2, across_m ** 2]) @ R.T
    return S


def _sampled_rms(gp, nodes, X, f):
    p1, p2 = gp[nodes[0]], gp[nodes[1]]
    pr = p2 - p1
    r1 = (X - p1) @ pr / (pr @ pr)
    ra = (X - p1) - r1[:, None] * pr
    return math.sqrt(float(np.mean(np.sum(np.cross(ra, f) ** 2, axis=1))))


def robust_section(tray, dmg) -> None:
    from dmgplan.planning.planner import Planner, PlanOptions

    print("## 1. Robust targets: rms torque error, sampled truth (4,000 COMs per covariance)\n")
    print("| sigma along / across (mm) | angle | COM (mm) | mean-only rms (N m) | robust rms (N m) | ratio | "
          "robust closed form (N m) | robust rms offset (mm) | mean-only rms offset (mm) |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    ratios = []
    for k, (lo, ac, deg, com) in enumerate(COVARIANCES):
        S = _cov(lo, ac, deg)
        plan = Planner(tray, dmg, [], PlanOptions(com_cov=S)).plan(com, MASS)
        mean = Planner(tray, dmg, [], PlanOptions()).plan(com, MASS)
        X = np.random.default_rng(k).multivariate_normal(plan["com"], S, size=4000)
        f = np.asarray(plan["f_com_N"])
        W = float(np.linalg.norm(f))
        gp = dmg.grasp_points
        rob = _sampled_rms(gp, [plan["targets"][g]["node"] for g in "12"], X, f)
        mo = _sampled_rms(gp, [mean["targets"][g]["node"] for g in "12"], X, f)
        ratios.append(rob / mo)
        print(f"| {lo * 1e3:g} / {ac * 1e3:g} | {deg:g} | ({com[0] * 1e3:g}, {com[1] * 1e3:g}) | {mo:.4f} | {rob:.4f} | "
              f"{rob / mo:.2f} | {plan['robust']['targets']['torque_error_rms_Nm']:.4f} | {rob / W * 1e3:.1f} | "
              f"{mo / W * 1e3:.1f} |")
    print(f"\nrobust / mean-only rms: mean {statistics.mean(ratios):.2f}, worst {max(ratios):.2f}\n")


def tolerance_section(tray, dmg, n: int, T: float = 0.02) -> None:
    from dmgplan.planning.planner import Planner, PlanOptions
    from dmgplan.planning.tolerance import Tolerances

    rng = np.random.default_rng(13)
    coms = np.c_[rng.uniform(-0.08, 0.08, n), rng.uniform(-0.06, 0.06, n)]
    opt_pl = Planner(tray, dmg, [], PlanOptions())
    tol_pl = Planner(tray, dmg, [], PlanOptions(tolerances=Tolerances(T)))
    L0, L1, C0, C1, zero, exh, te = [], [], [], [], 0, 0, []
    t0 = time.perf_counter()
    for c in coms:
        a = opt_pl.plan(c, MASS)
        b = tol_pl.plan(c, MASS)
        L0.append(sum(p["length_m"] for p in a["paths"]))
        L1.append(sum(p["length_m"] for p in b["paths"]))
        C0.append(sum(p["cost"] for p in a["paths"]))
        C1.append(b["tolerance"]["sliding_cost_m"])
        zero += b["tolerance"]["zero_sliding"]
        exh += b["tolerance"]["exhaustive"]
        te.append(b["balance"]["after"]["torque_error_Nm"])
    el = time.perf_counter() - t0
    L0, L1 = np.array(L0) * 1e3, np.array(L1) * 1e3
    print(f"## 2. Least sliding at T = {T} N m over {n} random COMs (x in +-80 mm, y in +-60 mm, {MASS} kg object)\n")
    print("| | optimum | within T | saved |")
    print("|---|---:|---:|---:|")
    print(f"| mean sliding (mm) | {L0.mean():.1f} | {L1.mean():.1f} | {L0.mean() - L1.mean():.1f} "
          f"({100 * (1 - L1.sum() / L0.sum()):.0f} %) |")
    print(f"| median sliding (mm) | {np.median(L0):.1f} | {np.median(L1):.1f} | {np.median(L0 - L1):.1f} |")
    print(f"| mean Algorithm 1 cost (m) | {np.mean(C0):.4f} | {np.mean(C1):.4f} | {np.mean(C0) - np.mean(C1):.4f} |")
    print(f"\nzero sliding suffices for {zero} of {n} COMs; never more sliding than the optimum: "
          f"{bool(np.all(np.array(C1) <= np.array(C0) + 1e-9))}; proven least (bound) in {exh} of {n}; "
          f"largest end torque error {max(te):.4f} N m; {el:.1f} s for {2 * n} plans\n")


def place_section(tray, dmg, step: float) -> None:
    from dmgplan.model.objects import box_object
    from dmgplan.planning.place import PlaceProblem, place

    print(f"## 3. Placement: every centre of a 60 x 60 x 80 mm, 0.3 kg box on the {step * 1e3:g} mm grid\n")
    print("| case | grid centres | feasible | median time (s) | min (s) |")
    print("|---|---:|---:|---:|---:|")
    for name, objs in (("no object", []), ("one object on the tray",
                                            [box_object((0.08, 0.05, 0.03), (0.05, 0.04, 0.05), 0.15)])):
        ts = []
        for _ in range(3):
            t0 = time.perf_counter()
            doc = place(PlaceProblem.create(tray, dmg, (0.06, 0.06, 0.08), 0.3, objs, step=step))
            ts.append(time.perf_counter() - t0)
        c = doc["counts"]
        print(f"| {name} | {sum(c.values())} | {c['ok']} | {statistics.median(ts):.2f} | {min(ts):.2f} |")
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--section", type=int, choices=(1, 2, 3))
    ap.add_argument("--coms", type=int, default=100)
    ap.add_argument("--step", type=float, default=5.0, help="placement grid step (mm)")
    args = ap.parse_args()
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    dmg, cached = load_or_build(tray)
    print(f"paper tray, DMG {dmg.n_nodes} nodes ({'cache' if cached else 'built'}); load average "
          f"{os.getloadavg()[0]:.1f}\n")
    if args.section in (None, 1):
        robust_section(tray, dmg)
    if args.section in (None, 2):
        tolerance_section(tray, dmg, args.coms)
    if args.section in (None, 3):
        place_section(tray, dmg, args.step / 1000)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
