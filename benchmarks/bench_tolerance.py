"""Tolerance mode against exhaustive Algorithm 1: sliding and time on 50 cases.

Random COMs (fixed seed), torque tolerances of 5-30 mN m and, in half the cases, regions that
overlap at a corner of the paper tray, on its 10 mm DMG (small enough for the exhaustive search).
For each case :func:`dmgplan.planning.tolerance.least_sliding_pair` is compared with running
Algorithm 1 on every qualifying pair (errors, arm limits and d_min restated here). Prints a line per
case and a summary: cases where the sliding differs (should be 0), pairs checked (how many needed
more than 200), and times.

Usage::

    python benchmarks/bench_tolerance.py [--n 50] [--step 10] [--no-exhaustive]

``--no-exhaustive`` times tolerance mode alone (for DMGs too fine for the exhaustive search).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np


def _exhaustive(pl, prob, tol_t):
    from dmgplan.planning.ordering import find_in_hand_paths

    lim = pl.tray.config.limits
    gp = pl.dmg.grasp_points
    s = dict(prob.start)
    best, n = math.inf, 0
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            pr = gp[b] - gp[a]
            if a == b or np.linalg.norm(pr) < prob.weights.d_min:
                continue
            r1 = (prob.p_com - gp[a]) @ pr / (pr @ pr)
            ra = prob.p_com - (r1 * gp[b] + (1 - r1) * gp[a])
            W = np.linalg.norm(prob.f_com)
            t = float(np.linalg.norm(np.cross(ra, prob.f_com)))
            if t > tol_t or max(abs(1 - r1), abs(r1)) * W > lim.force or t > lim.torque:
                continue
            n += 1
            angles = {(g, m): pl.angle(m)[0] for g in (1, 2) for m in (s[1], s[2], a, b)}
            alt, _ = find_in_hand_paths(pl.finder, s, (int(a), int(b)), angles, "cost", prob.regions)
            if alt.feasible:
                best = min(best, alt.total_cost)
    return best, n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--step", type=float, default=10.0)
    ap.add_argument("--no-exhaustive", action="store_true", help="time tolerance mode alone")
    args = ap.parse_args(argv)
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.errors import InfeasibleError
    from dmgplan.geometry.polygons import Region
    from dmgplan.model.tray import Tray
    from dmgplan.planning.options import PlanOptions
    from dmgplan.planning.planner import Planner
    from dmgplan.planning.tolerance import Tolerances, least_sliding_pair

    tray = Tray.load()
    dmg, _ = load_or_build(tray, args.step / 1000.0, math.radians(10))
    rng = np.random.default_rng(7)
    corner = {1: Region.rectangle(-0.136, 0.02, 0.164, 0.1), 2: Region.rectangle(-0.136, -0.1, -0.06, 0.1)}
    diff, checks, t_fast, t_slow, rows = 0, [], [], [], 0
    for k in range(args.n):
        regions = corner if k % 2 else None
        com = (rng.uniform(-0.1, 0.12), rng.uniform(-0.07, 0.07))
        tol_t = float(rng.uniform(0.005, 0.03))
        pl = Planner(tray, dmg, [], PlanOptions(regions=regions))
        p_com, _, m_tot = pl.total_com(com, 0.3)
        prob = pl.problem(p_com, m_tot)
        t0 = time.perf_counter()
        try:
            ch = least_sliding_pair(prob, pl.finder, lambda n, pl=pl: pl.angle(n)[0], Tolerances(torque=tol_t),
                                    tray.config.limits)
            fast = ch.cost
        except InfeasibleError:
            ch, fast = None, math.inf
        t_fast.append(time.perf_counter() - t0)
        checks.append(ch.checked if ch is not None else 0)
        rows += 1
        head = f"case {k:2d}: regions {'corner' if regions else 'tray'}, tol {tol_t * 1e3:.1f} mN m"
        if args.no_exhaustive:
            print(f"{head}: sliding {fast:.4f} m, {checks[-1]} checked, {t_fast[-1]:.2f} s", flush=True)
            continue
        t0 = time.perf_counter()
        slow, n = _exhaustive(pl, prob, tol_t)
        t_slow.append(time.perf_counter() - t0)
        if ch is not None and ch.zero_sliding:
            slow = 0.0
        diff += not ((fast == slow) or abs(fast - slow) < 1e-9)
        print(f"{head}, {n} qualifying pairs: sliding {fast:.4f} m vs exhaustive {slow:.4f} m, "
              f"{checks[-1]} checked, {t_fast[-1]:.2f} s vs {t_slow[-1]:.2f} s", flush=True)
    summary = (f"\n{rows} cases: pairs checked median {statistics.median(checks):.0f}, max {max(checks)}, "
               f"more than 200 in {sum(c > 200 for c in checks)}; time median {statistics.median(t_fast):.2f} s "
               f"(max {max(t_fast):.2f} s)")
    if not args.no_exhaustive:
        summary += (f"; sliding differs from the exhaustive search in {diff}; exhaustive time median "
                    f"{statistics.median(t_slow):.2f} s (max {max(t_slow):.2f} s)")
    print(summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
