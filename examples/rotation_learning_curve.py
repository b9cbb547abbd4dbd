"""Ball rotation by 180 degrees (Manipulation Gaits, Fig. 5): the learning curve.

SARSA(lambda) with Dyna-style model-based updates over the pruned grasp MDP: 40 episodes of at
most 15 steps, averaged over 18 runs. Prints the curve, writes it as CSV and, when matplotlib is
installed (pip install dmgplan[viz]), as PNG.

    python examples/rotation_learning_curve.py [--csv curve.csv] [--png curve.png]
"""

from __future__ import annotations

import argparse

from mg_experiments import (
    ball_rotation_mdp,
    format_sequence,
    plot_learning_curve,
    rotation_learning_curve,
    write_learning_curve_csv,
)

from dmgplan.control.learning import shortest_path
from dmgplan.errors import InputError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--max-steps", type=int, default=15)
    ap.add_argument("--runs", type=int, default=18)
    ap.add_argument("--planning-steps", type=int, default=10, help="model-based updates per step (0: off)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", default="rotation_learning_curve.csv", help="CSV output path")
    ap.add_argument("--png", default="rotation_learning_curve.png", help="PNG output path (needs matplotlib)")
    args = ap.parse_args(argv)

    mdp = ball_rotation_mdp()
    print("an optimal rotation gait (exact solver):")
    for line in format_sequence(mdp, shortest_path(mdp).actions):
        print("  " + line)
    curve = rotation_learning_curve(episodes=args.episodes, max_steps=args.max_steps, runs=args.runs,
                                    seed=args.seed, planning_steps=args.planning_steps)
    print(f"\nsteps per episode, mean of {args.runs} runs (optimal {curve.optimal}):")
    for ep, mean, std in zip(curve.episode, curve.mean, curve.std):
        print(f"  {ep:3d}  {mean:5.2f} +- {std:4.2f}  {'#' * int(round(mean))}")
    print(f"greedy policy after learning: {curve.greedy_steps.tolist()} steps per run")
    print(f"unsafe actions executed: {curve.unsafe_actions}")
    print(f"wrote {write_learning_curve_csv(curve, args.csv)}")
    try:
        print(f"wrote {plot_learning_curve(curve, args.png)}")
    except InputError as exc:
        print(f"no PNG: {exc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
