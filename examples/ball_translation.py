"""Ball translation (Manipulation Gaits, Table 1): learn the regrasp with SARSA(lambda).

Learns over the grasp MDP of Figure 4 with and without the pruning rule and prints the greedy
sequence in the paper's notation and how many unsafe actions (actions that let go of every
wrench-closure condition, dropping the ball) learning executed.

    python examples/ball_translation.py [--episodes 60] [--runs 18] [--seed 0] [--ascii]
"""

from __future__ import annotations

import argparse

import numpy as np
from mg_experiments import TABLE1, ball_translation_mdp, format_sequence, translation_experiment


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=60, help="learning episodes per run (default 60)")
    ap.add_argument("--runs", type=int, default=18, help="independent runs for the counts (default 18)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first run (default 0)")
    ap.add_argument("--ascii", action="store_true", help="print Phi_g instead of Φg")
    args = ap.parse_args(argv)

    mdp = ball_translation_mdp(pruned=True)
    for pruned in (True, False):
        results = [translation_experiment(pruned=pruned, episodes=args.episodes, seed=args.seed + i)
                   for i in range(args.runs)]
        first = results[0]
        title = "with the pruning rule" if pruned else "without pruning"
        print(f"== {title}: {args.runs} runs of {args.episodes} episodes")
        print(f"greedy sequence after learning (run seed {args.seed}):")
        if first.reached_goal:
            for line in format_sequence(mdp, first.sequence, ascii=args.ascii):
                print("  " + line)
        else:
            print(f"  does not reach the goal: {' '.join(first.labels) or '(no action)'}")
        unsafe = np.array([r.unsafe_actions for r in results])
        found = sum(r.labels == TABLE1 for r in results)
        print(f"runs whose greedy policy is Table 1: {found}/{args.runs}")
        print(f"unsafe actions executed while learning: total {unsafe.sum()}, "
              f"per run mean {unsafe.mean():.1f} (min {unsafe.min()}, max {unsafe.max()})")
        goals = np.array([r.learning.reached_goal.sum() for r in results])
        print(f"episodes that reached the goal: mean {goals.mean():.1f} of {args.episodes}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
