"""How often ``grid+slsqp`` differs from ``grid`` on Problem 1 (which solver is the default).

For N COMs (fixed seed, the distribution of ``bench_balance.py``: the paper tray's reachable box,
COM height 2.5-52.5 mm, objects 0-0.4 kg) it solves Problem 1 with both solvers on the paper
tray's DMG and counts the COMs where the node pair or the cost ``J`` differ, and by how much
``J(grid+slsqp) - J(grid)`` (negative: SLSQP's refinement found a better node pair). Both solvers
snap to DMG node pairs; grid+slsqp's snap set contains the grid pair, so it can never be worse.

Usage::

    python benchmarks/bench_solvers.py [--rows 1000] [--dmg FILE]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def _coms(n: int, seed: int = 1) -> list[tuple[tuple[float, float, float], float]]:
    """The same COM rows as ``bench_balance._write_coms`` (values rounded as written to the CSV)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        x, y = round(rng.uniform(-0.126, 0.154), 5), round(rng.uniform(-0.09, 0.09), 5)
        z, m = round(0.0025 + rng.uniform(0.0, 0.05), 5), round(rng.uniform(0.0, 0.4), 4)
        rows.append(((x, y, z), m))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--dmg", default=None, help="DMG JSON (default: build or load the paper tray's from the cache)")
    args = ap.parse_args()

    from dmgplan.balance.solvers import solve
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.dmg.graph import DMG
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner, PlanOptions

    tray = Tray.load(None)
    dmg = DMG.load(args.dmg) if args.dmg else load_or_build(tray)[0]
    planner = Planner(tray, dmg, [], PlanOptions())
    diff_pair = diff_j = better = worse = 0
    dj: list[float] = []
    times = {"grid": [], "grid+slsqp": []}
    for com, mass in _coms(args.rows):
        p_com, _, m_tot = planner.total_com(com, mass)
        prob = planner.problem(p_com, m_tot)
        res = {}
        for s in times:
            t0 = time.perf_counter()
            res[s] = solve(prob, s)
            times[s].append(time.perf_counter() - t0)
        g, r = res["grid"], res["grid+slsqp"]
        d = r.J - g.J
        dj.append(d)
        diff_pair += (g.node1, g.node2) != (r.node1, r.node2)
        diff_j += d != 0.0 and abs(d) <= 1e-12 * max(1.0, abs(g.J))
        better += d < -1e-12 * max(1.0, abs(g.J))
        worse += d > 1e-12 * max(1.0, abs(g.J))
    n = args.rows
    print(f"| Problem 1 on {n} COMs (paper tray, 5 mm / 5 deg DMG) | value |")
    print("|---|---:|")
    print(f"| node pair differs (grid+slsqp vs grid) | {diff_pair} of {n} |")
    print(f"| J differs by round-off only (same pair, < 1e-12 relative) | {diff_j} of {n} |")
    print(f"| grid+slsqp better (J lower by > 1e-12 relative) | {better} of {n} |")
    print(f"| grid+slsqp worse | {worse} of {n} |")
    print(f"| min / max of J(grid+slsqp) - J(grid) | {min(dj):.3g} / {max(dj):.3g} |")
    for s, ts in times.items():
        print(f"| {s}: median solve time | {statistics.median(ts) * 1000:.2f} ms |")


if __name__ == "__main__":
    main()
