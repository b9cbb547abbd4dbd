"""The balance plan: Problem 1 targets, Algorithm 1 paths, timed poses and wrenches (docs/theory.md#wrench-model).

:class:`Planner` holds what is costly to set up -- the tray, its DMG, the slide samples and the
objects as obstacles -- so that many COMs can be planned in a row (batches). :meth:`Planner.plan`
returns a :class:`~dmgplan.planning.result.Plan`: the ``dmgplan.plan/1`` document (docs/plan.md),
typed and read-only, that reads as a mapping of it.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from dmgplan.balance.angles import ranked_angles, target_angle
from dmgplan.balance.cost import pair_cost_matrix
from dmgplan.balance.problem import BalanceProblem, combined_com
from dmgplan.balance.solvers import SolverResult, solve, solve_all
from dmgplan.balance.tiebreak import (
    TieSlack,
    least_sliding_within_slack,
    pair_error_matrices,
    straight_sliding,
)
from dmgplan.balance.weights import BalanceWeights
from dmgplan.core import schemas
from dmgplan.dmg.assumed import recorded_assumed
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.objects import object_obstacle
from dmgplan.dmg.overlay import ObstacleSet
from dmgplan.dmg.samples import SlideSamples
from dmgplan.errors import InputError, LimitExceededError, UnreachableError, check_mass
from dmgplan.mechanics.capacity import beyond_capacity
from dmgplan.mechanics.wrench import gravity_force
from dmgplan.model.objects import TrayObject
from dmgplan.model.tray import Tray
from dmgplan.planning.motion import Motion, choose_motion
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.ordering import Alternative, find_in_hand_paths
from dmgplan.planning.paths import PathFinder
from dmgplan.planning.result import Plan
from dmgplan.planning.sweep import SWEEP_ANGLE, SWEEP_STEP
from dmgplan.planning.tolerance import least_sliding_pair
from dmgplan.planning.trajectory import MotionLimits, time_plan, wrench_profile

SCHEMA = schemas.PLAN

LOG = logging.getLogger("dmgplan")


def provenance(tray: Tray, dmg: DMG, identity: str | None = None) -> dict[str, Any]:
    """``tray`` and ``dmg`` identity blocks of a plan or gait document (``identity``: the DMG's
    :meth:`DMG.identity` when already known)."""
    res = dmg.resolution
    return {
        "tray": {"name": tray.name, "config": tray.config.source, "mesh_sha256": tray.mesh.sha256,
                 "mass_kg": tray.config.mass, "com": tray.com.tolist(),
                 **({"assumed": list(tray.config.assumed)} if tray.config.assumed else {})},
        "dmg": {"identity": dmg.identity() if identity is None else identity, "nodes": dmg.n_nodes, "edges": dmg.n_edges,
                "step_m": res.step_m, "angle_step_rad": res.angle_step_rad,
                **({"assumed": said} if (said := recorded_assumed(dmg.meta)) else {})},
    }


@dataclasses.dataclass(frozen=True)
class DocumentLoad:
    """The load a plan or gait document is made for.

    Attributes
    ----------
    com : array_like, shape (3,)
        COM of tray plus objects (m, tray frame).
    objects_kg, total_kg : float
        The objects' mass and the total mass (kg).
    f_com : array_like, shape (3,)
        The load's weight (N, WB eq. 1's ``f_com``).
    """

    com: Any
    objects_kg: float
    total_kg: float
    f_com: Any


def document_header(schema: str, tray: Tray, dmg: DMG, load: DocumentLoad, weights, regions,
                    identity: str | None = None) -> dict[str, Any]:
    """The blocks a plan and a gait document open with: schema, provenance, the ``load``'s COM (m),
    masses (kg) and ``f_com`` (N), the Problem 1 weights and the two regions (``identity`` as in
    :func:`provenance`)."""
    return {
        "schema": schema,
        **provenance(tray, dmg, identity),
        "com": np.asarray(load.com).tolist(),
        "mass": {"tray_kg": tray.config.mass, "objects_kg": load.objects_kg, "total_kg": load.total_kg},
        "f_com_N": np.asarray(load.f_com).tolist(),
        "weights": weights.to_dict(),
        "regions": {str(i): regions[i].to_dict() for i in (1, 2)},
    }


def trajectory_json(traj, motion: MotionLimits) -> dict[str, Any]:
    """``trajectory`` block: duration, motion limits and the moving gripper's pose per sample."""
    g = traj.gripper - 1
    i = np.arange(len(traj.t))
    # whole arrays to lists once (the same Python floats and ints as per-sample indexing)
    pos, nrm, ang = traj.positions[i, g].tolist(), traj.normals[i, g].tolist(), traj.angles[i, g].tolist()
    t, grip = traj.t.tolist(), traj.gripper.tolist()
    return {
        "duration_s": traj.duration,
        "motion_limits": {"vmax_m_s": motion.vmax, "amax_m_s2": motion.amax,
                          "wmax_rad_s": motion.wmax, "alpha_max_rad_s2": motion.alpha_max},
        "samples": [
            {"t": t[k], "gripper": grip[k], "position": pos[k], "normal": nrm[k], "angle": ang[k]}
            for k in range(len(t))
        ],
    }


def profile_json(traj, prof, limits) -> dict[str, Any]:
    """``wrench_profile`` block: per-sample forces and torques, their peaks and the arm limits."""
    return {
        "t": traj.t.tolist(),
        "force_N": prof.force.tolist(),
        "torque_Nm": prof.torque.tolist(),
        "force_error_N": prof.force_error.tolist(),
        "torque_error_Nm": prof.torque_error.tolist(),
        "peak": {"force_N": prof.peak_force.tolist(), "torque_Nm": prof.peak_torque},
        "limits": limits.to_dict(),
    }


def alternatives_json(alts: list[Alternative], best: Alternative, motion: Motion, dmg: DMG) -> list[dict]:
    """``alternatives`` block. An alternative's ``collision_free`` says its slides at the edges' angles
    cross no object; the one executed with turns moved to other nodes (its slides re-angled,
    :mod:`dmgplan.planning.placement`) says what the motion check found for it."""
    out = [a.to_dict(dmg) for a in alts]
    if motion.moves:
        for a, rec in zip(alts, out):
            if a is best:
                rec["collision_free"] = motion.clean
    return out


class Planner:
    """Plans balance manoeuvres on one tray and DMG (WB Problem 1 + Algorithm 1, docs/theory.md).

    Set up once (slide samples, obstacles, candidates), then :meth:`plan` one COM after another::

        plan = Planner(tray, dmg).plan([0.05, 0.02], 0.25)   # COM x, y (m, tray frame), objects (kg)

    :meth:`plan` returns the ``dmgplan.plan/1`` document (docs/plan.md) as a :class:`Plan`: targets,
    ordered paths, the timed trajectory (s, m, rad) and the wrench profile (N, N m).

    Parameters
    ----------
    tray : Tray
    dmg : DMG
    objects : sequence of TrayObject
        Objects on the tray: obstacles for the grippers (and mass, when the COM is computed).
    options : PlanOptions
    start : sequence of 2 refs, optional
        Start grasps (node ids, labels or points); default the tray config's.
    """

    def __init__(self, tray: Tray, dmg: DMG, objects: Sequence[TrayObject] = (), options: PlanOptions | None = None,
                 start: Sequence[Any] | None = None, samples: SlideSamples | None = None):
        self.tray = tray
        self.dmg = dmg
        self.objects = list(objects)
        self.options = options or PlanOptions()
        self.options.check()
        self.weights = self.options.weights or BalanceWeights.preset(self.options.mode)
        self.start = start
        # the objects' costs: an overlay of this planner's, the DMG is only read
        self.obstacles = ObstacleSet(dmg, tray.config.gripper, self.options.penalty_factor, self.options.block,
                                     samples=samples)
        for ob in self.objects:
            self.obstacles.add(object_obstacle(ob))
        self.finder = PathFinder(self.obstacles)
        self._base: BalanceProblem | None = None
        self._angles: dict[int, tuple[float, str]] = {}
        self._ranked: dict[tuple, list] = {}                   # goal-angle rankings (ranked_goal_angles)
        self._call_angles: dict[int, tuple[float, str]] = {}     # one plan call's target_angles, before the memo
        self._dmg_identity: str | None = None
        self.slide_tray_clear: dict = {}  # (u, v, angle) -> a slide at another angle clears the tray

    def __reduce__(self):
        """Pickled as what it is made from (tray, DMG, objects, options, start), so that it can be sent
        to worker processes of a Dask cluster and rebuilt there once."""
        return (Planner, (self.tray, self.dmg, self.objects, self.options, self.start))

    # ------------------------------------------------------------------ helpers
    def _identity(self) -> str:
        """The DMG's :meth:`DMG.identity`, hashed once per planner (a DMG never changes)."""
        if self._dmg_identity is None:
            self._dmg_identity = self.dmg.identity()
        return self._dmg_identity

    def total_com(self, com=None, mass: float | None = None) -> tuple[np.ndarray, float, float]:
        """COM (m, (3,)), objects' mass (kg) and total mass (kg) of tray plus objects.

        ``com`` given: it is the COM of the whole (x, y [, z]; z defaults to the tray's mid-plane)
        and ``mass`` the objects' mass (default: the objects' masses). ``com`` None: combined from
        the tray and the objects.
        """
        m_tray = self.tray.config.mass
        m_obj = float(sum(o.mass for o in self.objects)) if mass is None else check_mass(mass, "the objects' mass")
        if com is None:
            if not self.objects or m_obj == 0:
                raise InputError("give the COM, or objects with a mass to combine it from", param="com")
            c = combined_com(self.tray.com, m_tray, [o.mass for o in self.objects], [o.com for o in self.objects])
        else:
            c = np.asarray(com, float).reshape(-1)
            if c.size == 2:
                c = np.array([c[0], c[1], self.tray.mid_plane_z])
            if c.size != 3 or not np.all(np.isfinite(c)):
                raise InputError(f"the COM must be 2 or 3 finite numbers (m), got {np.asarray(com).tolist()}")
        self._check_com(c, m_obj)
        return c, m_obj, m_tray + m_obj

    def _check_com(self, c: np.ndarray, mass_objects: float) -> None:
        """The tray's COM rule (:meth:`dmgplan.model.tray.Tray.com_outside`): refused far off, warned off the
        footprint or away from the tray's own COM with no load."""
        warning = self.tray.com_outside(c, mass_objects)
        if warning:
            LOG.warning("%s", warning)

    def problem(self, com: np.ndarray, mass_total: float) -> BalanceProblem:
        """Problem 1 for a COM and a total mass (start nodes and candidates computed once)."""
        if self._base is None:
            self._base = BalanceProblem.create(self.dmg, self.tray, com, mass_total=mass_total, weights=self.weights,
                                               regions=self.options.regions, start=self.start)
        return self._base.with_com(com, mass_total)

    def angle(self, node: int) -> tuple[float, str]:
        """Orientation (rad) of a gripper standing at a node, and the rule that chose it (during a
        :meth:`plan` call given ``target_angles``, theirs first)."""
        if node in self._call_angles:
            return self._call_angles[node]
        if node not in self._angles:
            ta = target_angle(self.dmg, node, self.tray, [object_obstacle(o) for o in self.objects], self.options.angle_rule)
            self._angles[node] = (ta.angle, ta.rule)
        return self._angles[node]

    def ranked_goal_angles(self, node: int, body: tuple, objects, limit: int) -> list:
        """The orientations to try at a goal node (:func:`dmgplan.balance.angles.ranked_angles`, at
        most ``limit``) with the planner's objects and the other gripper's body standing at
        ``body = (node, angle, name)``; computed once per (node, body, limit) and kept, as they depend
        on nothing else. ``objects`` must be the obstacles of the planner's own objects (those every
        motion check of the planner passes)."""
        key = (int(node), int(body[0]), float(body[1]), body[2], int(limit))
        hit = self._ranked.get(key)
        if hit is None:
            other = self.obstacles.gripper_obstacle(*body)
            hit = self._ranked[key] = ranked_angles(self.dmg, node, self.tray, [*objects, other],
                                                    self.options.angle_rule, limit)
        return list(hit)

    def given_angle(self, node: int) -> tuple[float, str] | None:
        """The orientation (rad, rule) a :meth:`plan` call's ``target_angles`` gives a node, else None."""
        return self._call_angles.get(node)

    def grasp_json(self, node: int, angle: tuple[float, str] | None = None) -> dict:
        """JSON of a gripper standing at a node: node, contact, grasp point, normal, angle and its rule
        (``angle``: the (angle, rule) the motion chose; default :meth:`angle`)."""
        a, rule = angle if angle is not None else self.angle(node)
        d = self.dmg
        return {"node": int(node), "position": d.positions[node].tolist(), "grasp_point": d.grasp_point(node).tolist(),
                "normal": d.normals[node].tolist(), "angle": a, "angle_rule": rule}

    def _motion(self, best: Alternative, alts: list[Alternative], starts: dict[int, int]) -> tuple[Alternative, Motion]:
        """The alternative and motion to execute: the first collision-free one in the order of the
        alternatives (:func:`dmgplan.planning.motion.choose_motion`).

        When none is collision-free, a motion whose only hits are slides over penalised edges is
        returned (:meth:`_reach_or_search` then searches other pairs, and keeps it with
        ``collision_free: false`` only when that search stops at a limit); a blocked rotation
        or rest pose raises :class:`UnreachableError` naming the blocker.
        """
        feasible = sorted((a for a in alts if a.feasible), key=lambda a: a.key(self.options.compare))
        cands = [[(p.gripper, p.nodes) for p in a.paths] for a in feasible]
        objs = [object_obstacle(ob) for ob in self.objects]
        clean, other = choose_motion(self, cands, starts, objs)
        m = clean or other
        if m is None:
            raise UnreachableError("no alternative of Algorithm 1 is feasible")
        if clean is None and (m.rotation_blocked or self.options.block):
            hit = next((h for h in m.hits if h.kind != "slide"), m.hits[0])
            raise UnreachableError(f"every alternative's motion collides: {hit.describe()}")
        alt = feasible[cands.index(m.paths)]
        return alt, m

    def _reach(self, prob: BalanceProblem, starts: dict, targets) -> tuple[Alternative, list, Motion]:
        """Algorithm 1's best alternative, all four, and the motion to execute for a target pair;
        :class:`UnreachableError` when no path or no safe motion reaches it."""
        o = self.options
        angles = {(g, n): self.angle(n)[0] for g in (1, 2) for n in (*starts.values(), *targets)}
        best, alts = find_in_hand_paths(self.finder, starts, targets, angles, o.compare, prob.regions)
        if not best.feasible:
            raise UnreachableError(f"no in-hand path reaches the balanced targets {targets}: {best.error}")
        if best.penalised and o.block:
            raise UnreachableError("every alternative crosses a blocked obstacle")
        best, motion = self._motion(best, alts, starts)
        return best, alts, motion

    # ------------------------------------------------------------------ the plan
    def plan_from_estimate(self, estimate, source: str, mass: float | None = None, robust: bool = True) -> Plan:
        """Plan for a COM estimated from a force-torque log (WB III-B: the estimate at the start of a
        task is used for the whole task); the plan gets an ``estimate`` block.

        Parameters
        ----------
        estimate : dmgplan.estimation.com.Estimate
            ``p_com`` (3,) m, ``covariance`` (3, 3) m^2, ``mass_total`` and ``mass_objects`` (kg).
        source : str
            Where the log came from (recorded in the block).
        mass : float, optional
            Objects' mass (kg); default the estimate's (clipped at 0).
        robust : bool
            Plan for the estimate's covariance too (targets robust to the COM uncertainty,
            :mod:`dmgplan.balance.robust`) unless the options already give one; False plans for the
            mean alone, as the paper.
        """
        if mass is None:
            mass = max(float(estimate.mass_objects or 0.0), 0.0)
        cov = np.asarray(estimate.covariance, float) if robust and self.options.com_cov is None else None
        plan = self.plan(estimate.p_com, mass, com_cov=cov)
        return plan.with_blocks(estimate={"source": str(source), "p_com": estimate.p_com.tolist(),
                                          "covariance": estimate.covariance.tolist(), "mass_total_kg": estimate.mass_total})

    def _targets(self, prob: BalanceProblem, cov, forced: tuple[int, int] | None = None, note: str | None = None):
        """Solver result, target pair, tie-break block and tolerance choice (or None) of a problem.

        With a COM covariance the solver is the grid over the expected cost; with tolerances the
        targets are the least-sliding pair within them; a ``forced`` pair is the targets as it is
        (:meth:`_forced_tie`). The solver's optimum is reported in every case.
        """
        o = self.options
        if cov is None:
            res: SolverResult = solve(prob, o.solver)
            pair_cost = None
        else:
            from dmgplan.balance.robust import robust_pair_cost_matrix, solve_robust

            res = solve_robust(prob, cov)

            def pair_cost(P1, P2):
                return robust_pair_cost_matrix(P1, P2, prob.p_com, cov, prob.f_com, prob.weights)
        targets = (res.node1, res.node2)
        tie = choice = None
        if forced is not None:
            return res, (int(forced[0]), int(forced[1])), self._forced_tie(prob, res, forced, note, cov, pair_cost), None
        if o.tolerances is not None:
            choice = least_sliding_pair(prob, self.finder, lambda n: self.angle(n)[0], o.tolerances,
                                        self.tray.config.limits, cov, time_limit=o.search_time_limit)
            return res, choice.nodes, None, choice
        if o.tie_tol is not None and np.isfinite(res.J):
            kept = least_sliding_within_slack(prob, targets, o.tie_tol, cov, pair_cost)
            tie, targets = kept.to_dict(), kept.nodes
        return res, targets, tie, choice

    def _forced_tie(self, prob: BalanceProblem, res: SolverResult, pair, note: str | None, cov, pair_cost) -> dict:
        """``solver.tie_break`` of a target pair the caller chose: the tie-break's record against the
        solver's optimum (the options' slack, the default one when the tie-break is off) with the
        pair's nodes, cost, torque and force errors (N m, N; rms with a COM covariance) and sliding (m),
        and ``note`` as its rule."""
        slack = self.options.tie_tol if self.options.tie_tol is not None else TieSlack()
        kept = least_sliding_within_slack(prob, (res.node1, res.node2), slack, cov, pair_cost)
        gp = prob.dmg.grasp_points
        n1, n2 = int(pair[0]), int(pair[1])
        t, f = pair_error_matrices(gp[[n1]], gp[[n2]], prob.p_com, prob.f_com, cov)
        cost = pair_cost or (lambda A, B: pair_cost_matrix(A, B, prob.p_com, prob.weights, prob.f_com))
        J = float(cost(gp[[n1]], gp[[n2]])[0, 0])
        s = float(straight_sliding(gp[[n1]], gp[[n2]], gp[prob.start[1]], gp[prob.start[2]])[0])
        own = dataclasses.replace(kept, nodes=(n1, n2), J=J, torque_error_Nm=float(t[0, 0]), force_error_N=float(f[0, 0]),
                                  sliding_m=s)
        return {**own.to_dict(), "rule": note or "the caller's target pair"}

    def _uncertainty_blocks(self, plan: dict, prob: BalanceProblem, starts: dict, assigned: dict, choice,
                            cov) -> None:
        """Add the ``robust`` (COM covariance ``cov``, m^2) and ``tolerance`` blocks to a plan."""
        o = self.options
        if cov is not None:
            from dmgplan.balance.robust import pair_spread

            mean_only = solve(prob, o.solver)
            mo = (mean_only.node1, mean_only.node2)
            if o.tie_tol is not None and np.isfinite(mean_only.J):
                mo = least_sliding_within_slack(prob, mo, o.tie_tol).nodes
            plan["robust"] = {
                "covariance": np.asarray(cov, float).tolist(),
                "cost": "expected cost over COM ~ N(com, covariance)",
                "start": pair_spread(prob, starts[1], starts[2], cov),
                "targets": pair_spread(prob, assigned[1], assigned[2], cov),
                "mean_only_targets": {"nodes": [int(mo[0]), int(mo[1])], **pair_spread(prob, mo[0], mo[1], cov)},
            }
        if choice is not None:
            plan["tolerance"] = choice.to_dict(o.tolerances)

    def plan(self, com=None, mass: float | None = None, com_cov=None, *, targets: tuple[int, int] | None = None,
             target_angles: Mapping[int, float] | None = None, choice_note: str | None = None,
             motion_rank: Callable[[Plan, tuple], float | None] | None = None) -> Plan:
        """Plan one balance manoeuvre; returns the ``dmgplan.plan/1`` document as a :class:`Plan`.

        ``com_cov`` (m^2, any form of :func:`dmgplan.balance.robust.as_covariance`), if given, is the COM
        covariance to be robust to instead of the options' ``com_cov``.

        A caller that chooses the targets itself (e.g. for what a robot reaches) gives ``targets``, the
        (gripper 1, gripper 2) node pair to go to: the solver's optimum is still solved and reported
        (``solver.result``), ``solver.tie_break`` records the pair against it
        (:meth:`_forced_tie`) with ``choice_note`` as its rule, and no other pair is searched when no safe
        motion reaches it. ``target_angles`` ({node: angle (rad)}) is the orientation of a gripper
        standing at those nodes for this call only (rule ``"reach"``): :meth:`angle` gives it (Algorithm
        1's paths use it; the final poses stay the motion's choice among the clear angles,
        :func:`~dmgplan.planning.motion.choose_motion`); the start grasps keep theirs and the planner's
        own choices are kept for later calls.

        ``motion_rank(plan, turns)`` (e.g. a robot's joint-limit margin) chooses the rotation
        directions: the motion is planned as always, then each of its variants turning the other way
        round at nodes free at every angle (:func:`dmgplan.planning.rotations.direction_variants`:
        same paths and final angles, swept whole, no more hits) is made a plan and scored, with its
        in-place rotations (``turns``, :class:`~dmgplan.planning.rotations.Turn`, execution order); the
        highest score wins (the first of equal ones; None refuses a variant; the planner's own
        motion, scored first, is kept when none scores).

        Raises :class:`UnreachableError` when no alternative of Algorithm 1 reaches the targets and
        :class:`LimitExceededError` (with ``strict``) when the plan exceeds an arm's limit.
        """
        try:
            return self._plan(com, mass, com_cov, targets, target_angles, choice_note, motion_rank)
        finally:
            self._call_angles = {}

    def _reach_or_search(self, prob: BalanceProblem, starts: dict, cov, optimum, targets, forced: bool, choice=None):
        """Algorithm 1 for the targets (:meth:`_reach`), the motion-search report (or None) and the
        tolerance choice kept. When no safe motion reaches the targets: the search over other pairs
        (:mod:`dmgplan.planning.search`) -- in cost order, or with tolerances over the qualifying pairs
        in sliding order -- unless the targets are ``forced`` (the caller's pair), which raises. When the
        motion only slides over penalised edges (not ``collision_free``): the same search. Both are
        bounded (:func:`dmgplan.planning.search.search_budget`); stopped with none safe, the first keeps
        the best pair seen that reaches its targets over penalised edges (or raises), the second keeps
        that motion (:func:`dmgplan.planning.search.planner_penalised_search`,
        :func:`dmgplan.planning.tolerance_motion.planner_tolerance_penalised_search`)."""
        from dmgplan.planning import search as cost_order
        from dmgplan.planning import tolerance_motion

        try:
            found = self._reach(prob, starts, targets)
        except UnreachableError as exc:
            if forced:
                raise
            if choice is not None:
                return tolerance_motion.planner_tolerance_search(self, prob, choice, str(exc))
            _targets, found, search = cost_order.planner_search(self, prob, cov, optimum, targets, str(exc))
            return found, search, None
        if found[2].clean or forced:
            return found, None, choice
        why = f"every alternative's motion collides: {found[2].hits[0].describe()}"
        if choice is not None:
            return tolerance_motion.planner_tolerance_penalised_search(self, prob, choice, found, why)
        found, search = cost_order.planner_penalised_search(self, prob, cov, optimum, tuple(targets), found, why)
        return found, search, None

    def _check_strict(self, prof, lim) -> None:
        """With ``strict``, :class:`LimitExceededError` when the wrench profile exceeds an arm's limit."""
        if self.options.strict and prof.violations:
            v = prof.violations[0]
            raise LimitExceededError(
                f"the plan exceeds arm limits at {len(prof.violations)} poses (first at t={v['t']:.2f} s: arm(s) "
                f"{v['arms']} {', '.join(v['exceeds'])}; force {np.round(v['force_N'], 4).tolist()} N vs {lim.force:.4g} N, "
                f"torque {v['torque_Nm']:.4g} N m vs {lim.torque:.4g} N m); try 'dmgplan gait' for a limit-keeping plan"
            )

    def _plan(self, com, mass, com_cov, forced, target_angles, note, rank=None) -> Plan:
        """:meth:`plan` (its ``targets`` as ``forced``, ``choice_note`` as ``note``, ``motion_rank`` as ``rank``)."""
        t0 = time.perf_counter()
        o = self.options
        p_com, m_obj, m_tot = self.total_com(com, mass)
        over = beyond_capacity(m_tot, self.tray.config.gravity, self.tray.config.limits.force)
        if over and o.strict:
            raise LimitExceededError(over)
        if over:
            LOG.warning("%s", over)
        prob = self.problem(p_com, m_tot)
        cov = o.com_cov if com_cov is None else com_cov
        starts = dict(prob.start)
        self._call_angles = {int(n): (float(a), "reach") for n, a in (target_angles or {}).items()
                             if int(n) not in starts.values()}
        res, targets, tie, choice = self._targets(prob, cov, forced, note)
        (best, alts, motion), search, choice = self._reach_or_search(prob, starts, cov, (res.node1, res.node2),
                                                                     targets, forced is not None, choice)
        assigned = best.targets
        d = self.dmg
        start_pose = {g: (d.positions[n], d.normals[n], d.widths[n], self.angle(n)[0]) for g, n in starts.items()}
        traj = time_plan(d, motion.segments, start_pose, o.motion, o.spacing)
        lim = self.tray.config.limits
        f_com = gravity_force(m_tot, self.tray.config.gravity)
        prof = wrench_profile(traj, p_com, f_com, lim.force, lim.torque)
        before = prob.evaluate(starts[1], starts[2])
        after = prob.evaluate(assigned[1], assigned[2])
        compute = time.perf_counter() - t0
        plan = {
            **document_header(SCHEMA, self.tray, d, DocumentLoad(p_com, m_obj, m_tot, f_com), self.weights,
                              prob.regions, self._identity()),
            "objects": [ob.to_dict() for ob in self.objects],
            "start": {str(g): self.grasp_json(n) for g, n in starts.items()},
            "targets": {str(g): self.grasp_json(n, motion.goal_angles[g]) for g, n in assigned.items()},
            "solver": {"used": o.solver, "result": res.to_dict(), "tie_break": tie,
                       **({"all": {k: r.to_dict() for k, r in solve_all(prob).items()}} if o.all_solvers else {})},
            "balance": {"before": before, "after": after},
            "compare": o.compare,
            "order": list(best.order),
            "paths": [p.to_dict(d) for p in best.paths],
            "collision_free": motion.clean,
            "collision_check": {"what": "every slide and in-place rotation of both grippers and the final poses, "
                                        "against every object and the other gripper's body",
                                "step_m": SWEEP_STEP, "angle_step_rad": SWEEP_ANGLE,
                                "hits": [h.to_dict() for h in motion.hits],
                                **({"moved_turns": [mv.to_dict() for mv in motion.moves]} if motion.moves else {})},
            "alternatives": alternatives_json(alts, best, motion, d),
            "trajectory": trajectory_json(traj, o.motion),
            "wrench_profile": profile_json(traj, prof, lim),
            "limit_violations": prof.violations,
            **({"beyond_capacity": over} if over else {}),
            "compute_time_s": compute,
        }
        self._uncertainty_blocks(plan, prob, starts, assigned, choice, cov)
        if search is not None:
            plan["motion_search"] = search
        self._check_strict(prof, lim)
        if rank is not None:
            return self._ranked_directions(Plan(plan), motion, start_pose, (p_com, f_com), rank)
        return Plan(plan)

    def _ranked_directions(self, plan: Plan, motion: Motion, start_pose: dict, wrench, rank) -> Plan:
        """The plan of ``motion`` or of one of its rotation-direction variants, as ``rank`` scores them
        (:meth:`plan`'s ``motion_rank``); ``wrench``: the COM (m) and ``f_com`` (N) of the plan."""
        from dmgplan.planning.rotations import direction_variants, motion_turns

        objs = [object_obstacle(ob) for ob in self.objects]
        best, top = plan, None
        for i, m in enumerate(direction_variants(self, motion, start_pose, objs)):
            p = plan if i == 0 else plan.with_blocks(**self._motion_blocks(plan, m, start_pose, *wrench))
            score = rank(p, tuple(motion_turns(self, m)))
            if score is not None and (top is None or score > top):
                best, top = p, score
        return best

    def _motion_blocks(self, plan: Plan, motion: Motion, start_pose: dict, p_com, f_com) -> dict[str, Any]:
        """The blocks of ``plan`` that depend on its motion, for ``motion`` (same paths and final poses)."""
        o, lim = self.options, self.tray.config.limits
        traj = time_plan(self.dmg, motion.segments, start_pose, o.motion, o.spacing)
        prof = wrench_profile(traj, p_com, f_com, lim.force, lim.torque)
        return {"collision_free": motion.clean,
                "collision_check": {**plan["collision_check"], "hits": [h.to_dict() for h in motion.hits]},
                "trajectory": trajectory_json(traj, o.motion), "wrench_profile": profile_json(traj, prof, lim),
                "limit_violations": prof.violations}
