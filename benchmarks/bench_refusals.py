"""Refusals on random scenes before and after the complete motion search, with witnesses.

200 scenes (fixed seed) on the paper tray's default DMG (5 mm / 5 deg): a random COM and 0-3 boxes
(12 x 12 x 20 mm) standing near the rim, where the grippers work. For each scene the planner is
run; a scene counts as refused *before* when the preferred (tie-break) pair has no safe motion --
what the planner refused before it searched on -- and as refused *after* when no pair has one.
A motion whose only hits are slides over penalised edges starts the search too (bounded by its
default time limit, or by 50 pairs under ``DMGPLAN_DETERMINISTIC=1``); when that limit hits with no
safe pair, the plan is kept with ``collision_free: false`` and ``motion_search.exhaustive: false``:
such plans are counted apart, with the limit that stopped them and the pairs checked.
Plan times are wall-clock times of every scene's ``plan`` call (refusals included).
For every refusal left, the witness is re-derived here by brute force: every candidate pair, in
both assignments, is checked with the planner's motion check (:meth:`Planner._reach`), or the start
contact is shown to lie inside a box, or the start pose to overlap one (FCL, and confirmed with
the independent checker's separating-axis kernel).

Usage::

    python benchmarks/bench_refusals.py [--n 200] [--step 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np


def _scene(rng, lo, hi):
    from dmgplan.model.objects import box_object

    com = (rng.uniform(lo[0] + 0.03, hi[0] - 0.03), rng.uniform(lo[1] + 0.03, hi[1] - 0.03))
    boxes = []
    for i in range(int(rng.integers(0, 4))):
        side = int(rng.integers(0, 4))
        inset = rng.uniform(0.012, 0.03)
        if side < 2:
            x = lo[0] + inset if side == 0 else hi[0] - inset
            c = (x, rng.uniform(lo[1] + 0.01, hi[1] - 0.01))
        else:
            y = lo[1] + inset if side == 2 else hi[1] - inset
            c = (rng.uniform(lo[0] + 0.01, hi[0] - 0.01), y)
        boxes.append(box_object([c[0], c[1], hi[2] + 0.01], (0.012, 0.012, 0.02), 0.0, name=f"box{i + 1}"))
    return com, boxes


def _start_pose_overlaps(pl, n: int, box: dict) -> str:
    """Which of the gripper's boxes at node ``n`` (at its planned angle) overlap an axis-aligned box
    object, by the independent checker's separating-axis kernel (no FCL)."""
    from dmgplan.check.gripper import GripperBoxes
    from dmgplan.check.sat import boxes_overlap

    d = pl.dmg
    gb = GripperBoxes(pl.tray.config.gripper)
    C, R, H = gb.place(d.positions[[n]], d.normals[[n]], d.widths[[n]], [pl.angle(n)[0]])
    k = len(gb.names)
    hit = boxes_overlap(C[0], np.repeat(R, k, axis=0), H, np.repeat([box["center"]], k, axis=0),
                        np.repeat(np.eye(3)[None], k, axis=0), np.repeat([np.asarray(box["size"]) / 2], k, axis=0))
    names = [nm for nm, h in zip(gb.names, hit) if h]
    return "overlaps " + ", ".join(names) if names else "NO OVERLAP"


def _witness(pl, com, mass) -> str:
    from dmgplan.dmg.objects import object_obstacle
    from dmgplan.errors import UnreachableError

    p_com, _, m_tot = pl.total_com(com, mass)
    prob = pl.problem(p_com, m_tot)
    starts = dict(prob.start)
    d, geom = pl.dmg, pl.obstacles.geometry
    for g, n in starts.items():
        p = d.positions[n]
        for ob in pl.objects:
            b = ob.to_dict()["geometry"]
            if np.all(np.abs(p - np.asarray(b["center"])) <= np.asarray(b["size"]) / 2 + 1e-12):
                return f"start contact of gripper {g} inside {ob.name}"
            for o in object_obstacle(ob).objs:  # the start pose itself, where every motion begins
                if geom.poses_collide(d.positions[[n]], d.normals[[n]], d.widths[[n]], None, o,
                                      thetas=np.array([pl.angle(n)[0]]))[0]:
                    sat = _start_pose_overlaps(pl, n, b)
                    return f"gripper {g}'s start pose intersects {ob.name} (FCL; the checker's own SAT: {sat})"
    t0 = time.perf_counter()
    n = 0
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            if a == b:
                continue
            n += 1
            if time.perf_counter() - t0 > 600:
                return f"UNPROVEN: {n} pairs checked in 600 s, none safe"
            try:
                motion = pl._reach(prob, starts, (int(a), int(b)))[2]
            except UnreachableError:
                continue
            if motion.clean:
                return f"NOT A REFUSAL: pair ({a}, {b}) has a safe motion"
    return f"all {n} pairs checked, none has a safe motion"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--step", type=float, default=5.0, help="DMG step (mm)")
    args = ap.parse_args(argv)
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.errors import UnreachableError
    from dmgplan.model.tray import Tray
    from dmgplan.planning.options import PlanOptions
    from dmgplan.planning.planner import Planner

    tray = Tray.load()
    dmg, _ = load_or_build(tray, args.step / 1000.0, math.radians(5))
    lo, hi = tray.mesh.bounds
    rng = np.random.default_rng(2022)
    before = after = 0
    searched_t, gaps, rows, colliding, stopped, plan_t = [], [], [], [], [], []
    for k in range(args.n):
        com, boxes = _scene(rng, lo, hi)
        mass = float(rng.uniform(0.0, 0.4))
        pl = Planner(tray, dmg, boxes, PlanOptions())
        t0 = time.perf_counter()
        try:
            plan = pl.plan(com, mass)
        except UnreachableError as exc:
            plan_t.append(time.perf_counter() - t0)
            before += 1
            after += 1
            rows.append((k, com, len(boxes), str(exc), _witness(pl, com, mass)))
            continue
        plan_t.append(time.perf_counter() - t0)
        ms = plan.get("motion_search")
        if not plan["collision_free"]:  # kept with collision_free false: the search stopped at its limit
            colliding.append(k)
            if ms is not None and not ms["exhaustive"]:
                stopped.append((k, ms["stopped_by"], ms["pairs_checked"]))
            continue
        if ms is not None:
            before += 1
            searched_t.append(plan_t[-1])
            gaps.append(plan["balance"]["after"]["torque_error_Nm"])
            print(f"scene {k}: rescued, {ms['pairs_checked']} pairs checked in {searched_t[-1]:.1f} s, "
                  f"nodes {ms['nodes']}", flush=True)
    print(f"{args.n} scenes, DMG {args.step:g} mm ({dmg.n_nodes} nodes)")
    print(f"refused with the preferred pair only (before): {before}")
    print(f"refused after the complete motion search: {after}")
    print(f"planned with collision_free false (a slide over a penalised edge through a box): {len(colliding)} "
          f"(scenes {colliding}; of these, the search stopped at a limit (scene, limit, pairs checked): {stopped})")
    print(f"plan time, all {len(plan_t)} scenes: median {statistics.median(plan_t):.2f} s, max {max(plan_t):.2f} s")
    if searched_t:
        print(f"scenes the search rescued: {len(searched_t)}; plan time median {statistics.median(searched_t):.2f} s, "
              f"max {max(searched_t):.2f} s; |tau_e| of the kept pair median {statistics.median(gaps) * 1e3:.3f} mN m, "
              f"max {max(gaps) * 1e3:.3f} mN m")
    for k, com, nb, msg, wit in rows:
        print(f"- scene {k}: COM {np.round(com, 4).tolist()}, {nb} boxes: {msg[:90]}... witness: {wit}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
