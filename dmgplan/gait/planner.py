"""The gait planner: limit-keeping slide sequences to a balanced grasp, as a ``dmgplan.gait/1`` document.

:class:`GaitPlanner` sets up the pruned product graph (:mod:`dmgplan.gait.space`) for a COM, finds
the goal pairs and searches (:mod:`dmgplan.gait.search`), then reports the gait as single-gripper
slides merged into maximal runs, timed with :func:`dmgplan.planning.trajectory.time_plan` and with
the wrench profile of :func:`dmgplan.planning.trajectory.wrench_profile` (docs/gaits.md,
docs/theory.md#tray-gaits).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from dmgplan.control.learning import sarsa_lambda
from dmgplan.control.mdp import closure_pruning_rule
from dmgplan.core import schemas
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.objects import object_obstacle
from dmgplan.dmg.samples import SlideSamples
from dmgplan.errors import InfeasibleError
from dmgplan.gait.options import GaitOptions
from dmgplan.gait.result import GaitPlan
from dmgplan.gait.search import (
    HEURISTIC,
    GaitGoal,
    GaitSearch,
    NeighbourhoodMDP,
    cost_matrix,
    goal_heuristic,
    goal_pairs,
    greedy_gait,
    lazy_astar,
)
from dmgplan.gait.space import GaitSpace, StandingGripper, TrayGaitMDP, pruned_mdp
from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force
from dmgplan.model.gripper import Limits
from dmgplan.model.objects import TrayObject
from dmgplan.model.tray import Tray
from dmgplan.planning.motion import gait_motion
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner, document_header, profile_json, trajectory_json
from dmgplan.planning.sweep import SWEEP_ANGLE, SWEEP_STEP
from dmgplan.planning.trajectory import time_plan, wrench_profile

SCHEMA = schemas.GAIT


# --------------------------------------------------------------------------------------------------
# the planner
# --------------------------------------------------------------------------------------------------
class GaitPlanner:
    """Plans limit-keeping gaits on one tray and DMG (docs/theory.md#tray-gaits).

    :meth:`plan` (COM (2,) or (3,) m in the tray frame, objects' mass kg) returns the
    ``dmgplan.gait/1`` document (docs/gaits.md): slides, runs, timed trajectory and wrench profile,
    every pose within the arms' force (N) and torque (N m) limits.

    Parameters
    ----------
    tray : Tray
    dmg : DMG
    objects : sequence of TrayObject
        Objects on the tray: obstacles (raised edge costs, as in the balance plan) and mass.
    options : GaitOptions
    start : sequence of 2 refs, optional
        Start grasps (node ids, labels or points, m); default the tray config's (nearest nodes).
    samples : SlideSamples, optional
        Reuse precomputed slide samples.
    """

    def __init__(self, tray: Tray, dmg: DMG, objects: Sequence[TrayObject] = (), options: GaitOptions | None = None,
                 start: Sequence[Any] | None = None, samples: SlideSamples | None = None):
        self.options = options or GaitOptions()
        self.options.check()
        o = self.options
        self.tray = tray
        self.dmg = dmg
        self.planner = Planner(tray, dmg, objects, PlanOptions(mode=o.mode, weights=o.weights, angle_rule=o.angle_rule,
                                                               motion=o.motion, spacing=o.spacing, regions=o.regions,
                                                               solver=o.target_solver, tie_tol=o.tie_tol),
                               start=start, samples=samples)
        self.limits = o.limits or tray.config.limits

    # ------------------------------------------------------------------ set-up
    def space(self, p_com, f_com) -> GaitSpace:
        """A fresh :class:`GaitSpace` for a COM (m) and force (N)."""
        obs = self.planner.obstacles
        standing = StandingGripper(lambda n: self.planner.angle(n)[0],
                                   lambda n, a: obs.gripper_obstacle(n, a, f"the other gripper at node {n}"))
        return GaitSpace(self.dmg, p_com, f_com, self.limits, obs, standing, self.options.check_spacing,
                         self.options.collisions)

    # ------------------------------------------------------------------ search
    def search(self, space: GaitSpace, start: tuple[int, int], goal: GaitGoal) -> GaitSearch:
        """Find a gait from ``start`` to a pair of ``goal`` in the pruned product graph.

        Raises
        ------
        InfeasibleError
            The start violates a limit, no safe gait exists (every slide from the start is pruned, or
            the reachable safe states hold no goal pair), the budget ran out, or SARSA learned none.
        """
        o = self.options
        t0 = time.perf_counter()
        start = (int(start[0]), int(start[1]))
        bad = space.exceeded(start)
        if bad:
            w = space.wrench(start)
            raise InfeasibleError(
                f"the start grasps (nodes {start[0]}, {start[1]}) already exceed {_describe(bad, w, self.limits)}; "
                "no gait can keep the limits from there (start elsewhere, or lighten the tray)", param="start")
        goal = self._safe_goals(space, goal)
        h, tables = goal_heuristic(self.dmg, goal, self.planner.obstacles.costs)
        if o.solver in ("astar", "dijkstra"):
            rule = closure_pruning_rule(space.held, space.maintained, keep_when_none_hold=False)
            res = lazy_astar(space, rule, start, goal.pairs, h if o.solver == "astar" else None, o.max_expansions)
            if res is None:
                raise InfeasibleError(self._why_none(space, start, h))
            states, actions, c = res
            return GaitSearch(states, actions, c, space.expanded, o.solver, True, time.perf_counter() - t0,
                              {"heuristic": HEURISTIC if o.solver == "astar" else None,
                               "collision_check": "lazy: the edge a state is reached by, when the state is popped"}, goal)
        mdp = pruned_mdp(space, TrayGaitMDP(space, start, goal.pairs))
        return self._sarsa(space, mdp, start, goal, h, tables, t0)

    def _safe_goals(self, space: GaitSpace, goal: GaitGoal) -> GaitGoal:
        """The goal pairs at which both arms are within their limits (the others cannot be reached)."""
        pairs = sorted(goal.pairs)
        a = np.array([p[0] for p in pairs])
        b = np.array([p[1] for p in pairs])
        w = grasp_wrenches(space.gp[a], space.gp[b], space.p_com, space.f_com)
        lim = self.limits
        ok = (w.force1 <= lim.force) & (w.force2 <= lim.force) & (w.torque <= lim.torque)
        if not ok.any():
            k = int(np.argmin(np.maximum(np.maximum(w.force1, w.force2) / lim.force, w.torque / lim.torque)))
            worst = {"force1_N": float(w.force1[k]), "force2_N": float(w.force2[k]), "torque_Nm": float(w.torque[k])}
            why = space.exceeded(pairs[k])
            raise InfeasibleError(
                f"no safe gait: every one of the {len(pairs)} balanced goal pairs itself exceeds a limit (the least loaded, "
                f"nodes {pairs[k][0]}, {pairs[k][1]}, exceeds {_describe(why, worst, lim)}); raise the limits or "
                "the goal tolerance, or use another mode", param="tolerance")
        if ok.all():
            return goal
        kept = frozenset(p for p, k in zip(pairs, ok.tolist()) if k)
        return GaitGoal(goal.kind, kept, goal.J_optimum, goal.J_max, goal.tolerance, goal.targets,
                        {**goal.solver, "pairs_over_limits": int((~ok).sum())})

    def _sarsa(self, space, mdp, start, goal, h, tables, t0) -> GaitSearch:
        o = self.options
        so = o.sarsa
        csr = cost_matrix(self.dmg, self.planner.obstacles.costs)
        from scipy.sparse.csgraph import dijkstra

        allowed = []
        for i in (1, 2):
            to_goal = tables[i - 1]
            from_start = dijkstra(csr, directed=False, indices=start[i - 1])
            allowed.append(from_start + to_goal <= to_goal[start[i - 1]] + so.radius + 1e-12)
        nb = NeighbourhoodMDP(mdp, allowed[0], allowed[1], h)
        ls = so.learning
        learn = sarsa_lambda(nb, so.episodes, ls, seed=o.seed, record=False)
        ro = greedy_gait(nb, learn.q, ls.max_steps)
        info = {"episodes": so.episodes, "max_steps": ls.max_steps, "alpha": ls.alpha, "gamma": ls.gamma,
                "lambda": ls.lam, "epsilon": ls.epsilon, "traces": ls.traces, "seed": o.seed,
                "neighbourhood_radius_m": so.radius,
                "neighbourhood_nodes": [int(allowed[0].sum()), int(allowed[1].sum())],
                "episodes_reaching_goal": int(learn.reached_goal.sum()),
                "shaping": "potential-based, potential = -heuristic (optimal policies unchanged)",
                "approximate": True}
        if not ro.reached_goal:
            raise InfeasibleError(
                f"SARSA(lambda) learned no gait to a balanced pair in {so.episodes} episodes (seed {o.seed}, "
                f"{info['episodes_reaching_goal']} episodes reached one; neighbourhood {info['neighbourhood_nodes']} "
                f"nodes); it is approximate: use the astar solver for the exact answer, or more episodes", param="solver")
        states, actions = list(ro.states), list(ro.actions)
        c = float(sum(a.cost for a in actions))
        return GaitSearch(states, actions, c, space.expanded, "sarsa", False, time.perf_counter() - t0, info, goal)

    def _why_none(self, space: GaitSpace, start, h) -> str:
        """The reason no safe gait exists, in one line."""
        slides = list(space.slides(1, start[0]) + space.slides(2, start[1]))
        kept = [a for a in slides if not space.prune_reasons(start, a)]
        names = {"force_arm1": "arm 1's force limit", "force_arm2": "arm 2's force limit", "torque": "the torque limit",
                 "collision": "the other gripper's body"}
        if slides and not kept:
            parts = []
            for g in (1, 2):
                mine = [a for a in slides if a.gripper == g]
                if not mine:
                    parts.append(f"gripper {g} has no edge")
                    continue
                cnt: dict[str, int] = {}
                for a in mine:
                    for r in space.prune_reasons(start, a):
                        cnt[r] = cnt.get(r, 0) + 1
                parts.append(f"gripper {g}'s {len(mine)} slides: " + ", ".join(f"{n} exceed {names[r]}" if r != "collision"
                                                                               else f"{n} hit {names[r]}"
                                                                               for r, n in cnt.items()))
            alone = [i for i in (1, 2) if space.alone(i, start[i - 1])["holds"]]
            release = ("letting go is pruned too (neither arm alone can carry the tray)" if not alone else
                       f"arm {alone[0]} alone could carry the tray, but regrasping after letting go is not modelled")
            return ("no safe gait: every slide from the start (nodes "
                    f"{start[0]}, {start[1]}) is pruned ({'; '.join(parts)}); {release}")
        if not math.isfinite(h(start)):
            return ("no safe gait: no goal pair can be reached from the start even without limits "
                    "(the goal nodes are outside the grippers' DMG components, or blocked)")
        p = space.pruned
        return (f"no safe gait: the {space.expanded} states reachable from the start (nodes {start[0]}, {start[1]}) by "
                "limit-keeping, collision-free slides hold no balanced pair (frontier exhausted; pruned actions: "
                f"{p['force_arm1']} over arm 1's force limit, {p['force_arm2']} over arm 2's, {p['torque']} over the "
                f"torque limit, {p['collision']} hitting the other gripper, {p['release']} letting go)")

    # ------------------------------------------------------------------ the gait
    def plan(self, com=None, mass: float | None = None) -> GaitPlan:
        """Plan a gait for a COM; returns the ``dmgplan.gait/1`` document (docs/gaits.md, section 6) as a
        :class:`~dmgplan.gait.result.GaitPlan`.

        Parameters
        ----------
        com : array_like, shape (2,) or (3,), optional
            COM of tray plus objects (m, tray frame; z defaults to the tray's mid-plane); None to
            combine the tray's and the objects'.
        mass : float, optional
            Objects' mass (kg) added to the tray's own.

        Raises
        ------
        InputError
            Bad COM, mass or options.
        InfeasibleError
            The start violates a limit, or no safe gait exists (the message says why).
        """
        t0 = time.perf_counter()
        o = self.options
        pl = self.planner
        p_com, m_obj, m_tot = pl.total_com(com, mass)
        prob = pl.problem(p_com, m_tot)
        f_com = gravity_force(m_tot, self.tray.config.gravity)
        starts = dict(prob.start)
        start = (starts[1], starts[2])
        goal = goal_pairs(prob, o.goal, o.tolerance, o.target_solver, o.tie_tol, o.tolerances)
        space = self.space(p_com, f_com)
        found = self.search(space, start, goal)
        end = found.states[-1]
        d = self.dmg
        motion = gait_motion(pl, [(g, nodes) for g, nodes, _ in found.runs], starts,
                             [object_obstacle(ob) for ob in pl.objects])
        hits, segs = motion.hits, motion.segments
        blocked = [h for h in hits if h.kind != "slide"]
        if blocked:
            raise InfeasibleError(f"the gait's motion collides: {blocked[0].describe()}")
        start_pose = {g: (d.positions[n], d.normals[n], d.widths[n], pl.angle(n)[0]) for g, n in starts.items()}
        traj = time_plan(d, segs, start_pose, o.motion, o.spacing)
        lim = self.limits
        prof = wrench_profile(traj, p_com, f_com, lim.force, lim.torque)
        before, after = prob.evaluate(*start), prob.evaluate(*end)
        conds = {f"{i},g": space.alone(i, start[i - 1]) for i in (1, 2)}
        out = {
            **document_header(SCHEMA, self.tray, d, p_com, m_obj, m_tot, f_com, pl.weights, prob.regions),
            "limits": lim.to_dict(),
            "objects": [ob.to_dict() for ob in pl.objects],
            "start": {str(g): pl.grasp_json(n) for g, n in starts.items()},
            "goal": {"kind": goal.kind, "tolerance": goal.tolerance, "J_optimum": goal.J_optimum, "J_max": goal.J_max,
                     "pairs": len(goal.pairs), "pairs_within_limits": len(found.goal.pairs), "targets": list(goal.targets) if goal.targets else None,
                     "solver": goal.solver},
            "reached": {str(g): pl.grasp_json(end[g - 1], motion.goal_angles[g]) for g in (1, 2)},
            "balance": {"before": before, "after": after},
            "conditions": {"start": {"1,2": True, "1,g": conds["1,g"]["holds"], "2,g": conds["2,g"]["holds"]},
                           "alone": {str(i): {k: v for k, v in conds[f"{i},g"].items() if k != "holds"} for i in (1, 2)}},
            "search": self._search_json(found, space),
            "gait": self._gait_json(found),
            "collision_free": not hits,
            "collision_check": {"what": "every slide and in-place rotation of both grippers and the final poses, "
                                        "against every object and the other gripper's body",
                                "step_m": SWEEP_STEP, "angle_step_rad": SWEEP_ANGLE, "hits": [h.to_dict() for h in hits]},
            "trajectory": trajectory_json(traj, o.motion),
            "wrench_profile": profile_json(traj, prof, lim),
            "limit_violations": prof.violations,
            "plan_comparison": self._compare(p_com if com is not None else None, mass) if o.compare_plan else None,
        }
        out["compute_time_s"] = time.perf_counter() - t0
        return GaitPlan(out)

    def _search_json(self, found: GaitSearch, space: GaitSpace) -> dict:
        """The gait document's ``search`` block: solver, optimality, expansions, pruning counts."""
        o = self.options
        return {"solver": found.solver, "optimal": found.optimal, "expanded": found.expanded,
                "max_expansions": o.max_expansions, "time_s": found.time_s,
                "pruned": dict(space.pruned), "collision_checks": space.collision_checks,
                "collisions_checked": o.collisions, "check_spacing_m": o.check_spacing, "info": found.info}

    def _gait_json(self, found: GaitSearch) -> dict:
        """The gait document's ``gait`` block: its slides, its runs (one gripper each) and totals (m)."""
        d, obstacles, runs = self.dmg, self.planner.obstacles, found.runs
        return {
            "slides": [{"gripper": s.gripper, "edge": s.edge, "from": s.u, "to": s.v,
                        "length_m": float(d.lengths[s.edge]), "cost": s.cost} for s in found.slides],
            "runs": [{"gripper": g, "nodes": nodes, "positions": d.positions[nodes].tolist(),
                      "length_m": float(sum(d.lengths[s.edge] for s in sl)), "cost": float(sum(s.cost for s in sl)),
                      "slides": len(sl), "penalised_edges": _penalised(obstacles, d, [s.edge for s in sl])}
                     for g, nodes, sl in runs],
            "order": [g for g, _, _ in runs],
            "n_slides": len(found.slides), "n_runs": len(runs),
            "length_m": float(sum(d.lengths[s.edge] for s in found.slides)), "cost": found.cost,
            "states": [list(s) for s in found.states],
        }

    def _compare(self, com, mass) -> dict:
        """The balance plan's wrench peak and its violations of these limits (the plain two-slide plan)."""
        try:
            p = self.planner.plan(com, mass)
        except InfeasibleError as exc:
            return {"feasible": False, "error": str(exc)}
        lim = self.limits
        f = np.asarray(p["wrench_profile"]["force_N"], float).reshape(-1, 2)
        t = np.asarray(p["wrench_profile"]["torque_Nm"], float)
        bad = (f > lim.force).any(axis=1) | (t > lim.torque)
        return {"feasible": True, "order": p["order"], "paths": [{"gripper": q["gripper"], "nodes": q["nodes"],
                                                                   "length_m": q["length_m"]} for q in p["paths"]],
                "peak": {"force_N": f.max(axis=0).tolist(), "torque_Nm": float(t.max())},
                "limit_violations": int(bad.sum()),
                "first_violation_t": float(np.asarray(p["wrench_profile"]["t"])[bad][0]) if bad.any() else None}


def _penalised(obstacles, dmg: DMG, edges: list[int]) -> list[dict]:
    """Edges of a run whose slide hits an object on the tray (raised cost), as in the plan's paths."""
    return [{"edge": e, "u": int(dmg.edges[e, 0]), "v": int(dmg.edges[e, 1]), "obstacles": names}
            for e, names in obstacles.penalised(edges).items()]


def _describe(reasons: list[str], w: dict, lim: Limits) -> str:
    parts = []
    for r in reasons:
        if r == "torque":
            parts.append(f"the torque limit (|tau| = {w['torque_Nm']:.3g} N m > {lim.torque:.3g} N m)")
        else:
            i = r[-1]
            parts.append(f"arm {i}'s force limit (|f{i}| = {w[f'force{i}_N']:.3g} N > {lim.force:.3g} N)")
    return " and ".join(parts)


