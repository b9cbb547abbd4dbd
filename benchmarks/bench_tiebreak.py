"""The tie-break's torque error as the DMG gets finer: |tau_e| of the kept pair at 10, 5, 3 and 2 mm.

For 20 COMs (fixed seed) on the paper tray, solves Problem 1 (grid) on the DMG at each step and
applies the least-sliding tie-break two ways:

- ``cost slack``: the rule with an absolute cost slack, ``J <= J* + 1e-6 (alpha + beta)``, minimising
  ``J + 1e-2 (alpha + beta) D`` (``D`` the squared distances from the starts), restated here;
- ``physical slack``: :func:`dmgplan.balance.tiebreak.least_sliding_within_slack` (torque within
  1 mN m and force within 0.05 N of the optimum pair's).

Prints a markdown table of |tau_e| (mN m) per COM and step, and counts the COMs where a finer DMG
keeps a pair whose torque error exceeds a coarser DMG's by more than the torque slack.

Usage::

    python benchmarks/bench_tiebreak.py [--n 20] [--steps 10 5 3 2]
"""

from __future__ import annotations

import argparse
import math

import numpy as np


def _cost_slack_pair(prob, J_star):
    """The absolute-cost-slack rule (tol 1e-6, motion weight 1e-2 per unit alpha + beta)."""
    from dmgplan.balance.cost import pair_cost_matrix

    w = prob.weights
    scale = w.alpha + w.beta
    gp = prob.dmg.grasp_points
    c1, c2 = prob.candidates[1], prob.candidates[2]
    P1, P2 = gp[c1], gp[c2]
    s1, s2 = gp[prob.start[1]], gp[prob.start[2]]
    J = pair_cost_matrix(P1, P2, prob.p_com, w, prob.f_com)
    D = np.minimum(((P1 - s1) ** 2).sum(1)[:, None] + ((P2 - s2) ** 2).sum(1)[None, :],
                   ((P1 - s2) ** 2).sum(1)[:, None] + ((P2 - s1) ** 2).sum(1)[None, :])
    score = np.where(J <= J_star + 1e-6 * scale, J + 1e-2 * scale * D, np.inf)
    i, j = divmod(int(np.argmin(score)), len(c2))
    return int(c1[i]), int(c2[j])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--steps", type=float, nargs="+", default=[10, 5, 3, 2], help="DMG steps (mm)")
    args = ap.parse_args(argv)
    from dmgplan.balance.problem import BalanceProblem
    from dmgplan.balance.solvers import solve
    from dmgplan.balance.tiebreak import TieSlack, least_sliding_within_slack
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    rng = np.random.default_rng(22)
    coms = [(rng.uniform(-0.1, 0.13), rng.uniform(-0.07, 0.07), rng.uniform(0.0, 0.4)) for _ in range(args.n)]
    slack = TieSlack()
    rows = {k: [] for k in range(args.n)}
    for step in args.steps:
        dmg, _ = load_or_build(tray, step / 1000.0, math.radians(5))
        print(f"step {step:g} mm: {dmg.n_nodes} nodes", flush=True)
        for k, (x, y, m) in enumerate(coms):
            prob = BalanceProblem.create(dmg, tray, (x, y), mass_total=tray.config.mass + m, mode="torque")
            res = solve(prob, "grid")
            old = prob.evaluate(*_cost_slack_pair(prob, res.J))["torque_error_Nm"]
            kept = least_sliding_within_slack(prob, (res.node1, res.node2), slack)
            rows[k].append((res.torque_error_Nm, old, kept.torque_error_Nm, kept.sliding_m))
    head = " | ".join(f"{s:g} mm opt / cost / phys" for s in args.steps)
    print(f"\n| COM (m), objects kg | {head} |")
    print("|---|" + "---|" * len(args.steps))
    worse_old = worse_new = 0
    for k, (x, y, m) in enumerate(coms):
        cells = " | ".join(f"{a * 1e3:.2f} / {b * 1e3:.2f} / {c * 1e3:.2f}" for a, b, c, _ in rows[k])
        print(f"| ({x:.3f}, {y:.3f}), {m:.2f} | {cells} |")
        for i in range(len(args.steps)):
            for j in range(i + 1, len(args.steps)):  # j finer than i
                worse_old += rows[k][j][1] > rows[k][i][1] + slack.torque
                worse_new += rows[k][j][2] > rows[k][i][2] + slack.torque
    for name, col in (("optimum", 0), ("cost slack", 1), ("physical slack", 2)):
        med = [np.median([rows[k][i][col] for k in rows]) * 1e3 for i in range(len(args.steps))]
        mx = [max(rows[k][i][col] for k in rows) * 1e3 for i in range(len(args.steps))]
        print(f"{name}: median |tau_e| (mN m) per step {np.round(med, 3).tolist()}, max {np.round(mx, 3).tolist()}")
    print(f"(COM, coarser step, finer step) where the finer keeps a pair worse by more than {slack.torque * 1e3:g} mN m: "
          f"cost slack {worse_old}, physical slack {worse_new}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
