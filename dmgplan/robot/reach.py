"""Reachability-aware targets (``dmgplan balance --robot yumi``): plans whose whole motion the arms can follow.

Balancing leaves freedom: the orientation at a target node (any angle of its arc balances equally)
and, for torque balancing, a family of near-optimal target pairs (every grasp line through the COM;
docs/theory.md, tie-break). :func:`reachable_plan` spends it on the robot:

1. **target angles**: at every candidate target node, among the angles clear of the tray
   (:func:`dmgplan.balance.angles.ranked_angles`, at most ``angles`` of them), the one whose grasp
   pose the gripper's arm reaches with the largest joint-limit margin (IK, :mod:`dmgplan.robot.ik`);
   a node no angle reaches is dropped;
2. **pairs within the slack**: the pairs whose cost is within the tie-break slack of the optimum
   (``J <= J* + tie_tol (alpha + beta)``, :func:`dmgplan.balance.tiebreak.least_motion_pair`), both
   nodes reachable, are ranked by the tie-break's score (least sliding); the first ``max_pairs`` are
   planned in full (paths, motion, timing) and their whole motion solved by IK
   (:func:`dmgplan.robot.joints.plan_joints`); the plan with the largest joint-limit margin wins;
3. **fallback**: when no pair within the slack has a reachable motion, the reachable pairs are tried
   in increasing cost (at most ``widen`` of them) and the first whose motion is reachable is taken;
   the plan reports how far its cost and its torque and force errors are from the optimum;
4. otherwise :class:`~dmgplan.errors.InfeasibleError` names the blocker (the last IK failure).

The plan gets a ``robot`` block: the robot, URDF, tray pose, the chosen pair's joint-limit margin
and FK errors, how the pair was chosen, and whether the planner's own pair was reachable (and its
margin).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.balance.angles import ranked_angles
from dmgplan.balance.cost import pair_cost_matrix
from dmgplan.balance.tiebreak import DEFAULT_MOTION_WEIGHT, DEFAULT_TIE_TOL
from dmgplan.errors import InfeasibleError
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.robot.ik import ArmSolver, IkOptions
from dmgplan.robot.joints import JointsOptions, RobotSpec, load_robot, plan_joints
from dmgplan.robot.path import tray_pose_matrix
from dmgplan.robot.yumi import DEFAULT_TRAY_POSE


@dataclass(frozen=True)
class ReachOptions:
    """How hard :func:`reachable_plan` looks.

    Attributes
    ----------
    angles : int
        Orientations tried per target node.
    max_pairs : int
        Pairs within the slack planned in full.
    widen : int
        Pairs beyond the slack tried, in increasing cost, when none within it is reachable.
    scan : int
        Pairs looked at (their nodes' reachability) to find those.
    """

    angles: int = 4
    max_pairs: int = 6
    widen: int = 12
    scan: int = 400


def _pose(dmg, node: int, angle: float, T_bt: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = gripper_rotation(dmg.normals[node], angle)
    T[:3, 3] = dmg.positions[node]
    return T_bt @ T


class NodeReach:
    """Which target nodes one gripper's arm reaches, evaluated on demand and kept.

    :meth:`get` gives a node's best orientation (among at most ``n_angles`` clear of the tray) and
    that pose's joint-limit margin, or None when no orientation is reachable. Each node is solved
    warm-started from the last solution found, with a few restarts when that fails.
    """

    def __init__(self, planner, robot, gripper: int, T_bt: np.ndarray, n_angles: int):
        self.planner, self.robot, self.gripper, self.T_bt, self.n_angles = planner, robot, gripper, T_bt, n_angles
        self.solver = ArmSolver(robot, gripper, IkOptions(restarts=4))
        self.chain = robot.chains[gripper - 1]
        self.objs = [o.obstacle for o in planner.objects]
        self.warm: np.ndarray | None = None
        self.known: dict[int, tuple[float, float] | None] = {}

    def _solve(self, target: np.ndarray) -> np.ndarray | None:
        q = self.robot.rest.copy()
        if self.warm is not None:
            q[self.chain.idx] = self.warm
            qa, ep, ea = self.solver.solve(q, target, 60)
            if ep < 1e-5 and ea < 1e-4:
                return qa
        sols = self.solver.first_solutions(self.robot.rest.copy(), target)
        return sols[0] if sols else None

    def get(self, node: int) -> tuple[float, float] | None:
        node = int(node)
        if node in self.known:
            return self.known[node]
        p = self.planner
        best = (-math.inf, None, None)
        for ta in ranked_angles(p.dmg, node, p.tray, self.objs, p.options.angle_rule, limit=self.n_angles):
            qa = self._solve(_pose(p.dmg, node, ta.angle, self.T_bt))
            if qa is not None:
                m = float(np.min(self.chain.margin(qa)))
                if m > best[0]:
                    best = (m, ta.angle, qa)
        self.known[node] = None if best[1] is None else (best[1], best[0])
        if best[2] is not None:
            self.warm = best[2]
        return self.known[node]


def _reachable(pairs, reach: Mapping[int, NodeReach], want: int, scan: int) -> list:
    """The first ``want`` pairs of ``pairs`` (looking at ``scan`` at most) whose two nodes are reachable."""
    out = []
    for n1, n2, J in pairs[:scan]:
        if reach[1].get(n1) is not None and reach[2].get(n2) is not None:
            out.append((n1, n2, J))
            if len(out) >= want:
                break
    return out


def _candidate_pairs(prob, tol: float) -> tuple[list, list, float]:
    """Candidate pairs within the slack (by tie-break score) and beyond it (by cost); J*."""
    w = prob.weights
    scale = w.alpha + w.beta
    gp = prob.dmg.grasp_points
    c1, c2 = np.asarray(prob.candidates[1], int), np.asarray(prob.candidates[2], int)
    J = pair_cost_matrix(gp[c1], gp[c2], prob.p_com, w, prob.f_com)
    j_star = float(np.nanmin(J))
    s1, s2 = gp[prob.start[1]], gp[prob.start[2]]
    d = np.minimum(np.sum((gp[c1] - s1) ** 2, 1)[:, None] + np.sum((gp[c2] - s2) ** 2, 1)[None, :],
                   np.sum((gp[c1] - s2) ** 2, 1)[:, None] + np.sum((gp[c2] - s1) ** 2, 1)[None, :])
    score = J + DEFAULT_MOTION_WEIGHT * scale * d
    inside = np.isfinite(J) & (J <= j_star + tol * scale)
    ii, jj = np.nonzero(inside)
    order = np.argsort(score[ii, jj], kind="stable")
    within = [(int(c1[ii[k]]), int(c2[jj[k]]), float(J[ii[k], jj[k]])) for k in order]
    oi, oj = np.nonzero(np.isfinite(J) & ~inside)
    order = np.argsort(J[oi, oj], kind="stable")
    beyond = [(int(c1[oi[k]]), int(c2[oj[k]]), float(J[oi[k], oj[k]])) for k in order]
    return within, beyond, j_star


def _plan_pair(planner, com, mass, pair, note: str) -> dict[str, Any]:
    """The planner's plan with its targets set to ``pair`` (its own solver result still reported)."""
    own = type(planner)._targets

    def forced(prob, cov):
        res, _targets, tie, choice = own(planner, prob, cov)
        tie = {**(tie or {}), "nodes": [int(pair[0]), int(pair[1])], "J": float(prob.evaluate(*pair)["J"]), "rule": note}
        return res, (int(pair[0]), int(pair[1])), tie, None

    planner._targets = forced
    try:
        return planner.plan(com, mass)
    finally:
        del planner._targets


def _try(planner, com, mass, pair, note, spec, jopt, robot):
    from dmgplan.errors import DmgplanError

    try:
        plan = _plan_pair(planner, com, mass, pair, note)
        res = plan_joints(plan, spec, jopt, robot=robot)
    except InfeasibleError as exc:
        return None, None, str(exc)
    except DmgplanError as exc:
        return None, None, str(exc)
    return plan, res, None


def reachable_plan(planner, com, mass, spec: RobotSpec | None = None, joints: JointsOptions | None = None,
                   options: ReachOptions | None = None) -> dict[str, Any]:
    """A plan whose whole motion the robot reaches, chosen as in the module docstring.

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
        Set up for the tray, DMG and objects; not changed (its angle choices for the target nodes
        are overridden during the call only).
    com, mass
        As :meth:`Planner.plan`.
    spec : RobotSpec, optional
        Default the bundled YuMi.
    joints : JointsOptions, optional
        The tray pose (default the robot's), the acceleration limit, the IK settings.
    options : ReachOptions, optional

    Raises
    ------
    InfeasibleError
        No target pair in the regions has a reachable motion.
    """
    t_start = time.perf_counter()
    spec = spec or RobotSpec()
    jopt = joints or JointsOptions()
    opt = options or ReachOptions()
    pose = jopt.tray_pose if jopt.tray_pose is not None else (DEFAULT_TRAY_POSE if spec.urdf is None else (0, 0, 0, 0, 0, 0, 1))
    jopt = JointsOptions(tray_pose=tuple(pose), accel_limit=jopt.accel_limit, ik=jopt.ik)
    base_plan = planner.plan(com, mass)
    robot = load_robot(spec, base_plan)
    base_res, base_err = None, None
    try:
        base_res = plan_joints(base_plan, spec, jopt, robot=robot)
    except InfeasibleError as exc:
        base_err = str(exc)
    p_com, _m_obj, m_tot = planner.total_com(com, mass)
    prob = planner.problem(p_com, m_tot)
    T_bt = tray_pose_matrix(pose)
    _check_starts(base_plan, robot[0], T_bt)
    saved = dict(planner._angles)
    reach = {g: NodeReach(planner, robot[0], g, T_bt, opt.angles) for g in (1, 2)}
    try:
        tol = planner.options.tie_tol if planner.options.tie_tol is not None else DEFAULT_TIE_TOL
        within, beyond, j_star = _candidate_pairs(prob, tol)
        counts = (len(within), len(beyond))
        within = _reachable(within, reach, opt.max_pairs, opt.scan)
        _set_angles(planner, reach, prob)
        best = _best_within(planner, com, mass, within, spec, jopt, robot)
        how = "largest joint-limit margin among reachable pairs within the tie-break slack"
        if best[0] is None:
            beyond = _reachable(beyond, reach, opt.widen, opt.scan)
            _set_angles(planner, reach, prob)
            best = _first_beyond(planner, com, mass, beyond, spec, jopt, robot, best[2])
            how = "best-balanced reachable pair (none within the tie-break slack is reachable)"
    finally:
        planner._angles.clear()
        planner._angles.update(saved)
    plan, res, err = best
    if plan is None:
        n_ok = [sum(v is not None for v in reach[g].known.values()) for g in (1, 2)]
        raise InfeasibleError(f"no target pair in the regions has a motion the robot reaches at this tray pose "
                              f"({n_ok[0]} + {n_ok[1]} of the target nodes tried are reachable): {err or base_err}")
    plan["robot"] = _robot_block(plan, res, prob, j_star, how, base_res, base_err, counts)
    plan["compute_time_s"] = time.perf_counter() - t_start       # the whole search, not the last plan alone
    return plan


def _check_starts(plan, robot, T_bt) -> None:
    """Refuse at once when a start grasp (held now, the same for every target pair) is out of reach."""
    for g in (1, 2):
        s = plan["start"][str(g)]
        T = np.eye(4)
        T[:3, :3] = gripper_rotation(np.asarray(s["normal"], float), float(s["angle"]))
        T[:3, 3] = s["position"]
        target = T_bt @ T
        solver = ArmSolver(robot, g)
        if not solver.first_solutions(robot.rest.copy(), target):
            qa, ep, ea = solver.solve(robot.rest.copy(), target, 240)
            p = target[:3, 3]
            raise InfeasibleError(
                f"gripper {g}'s start grasp ({robot.ee[g - 1]}, position ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m in "
                f"{robot.root}) is out of reach (residual {ep * 1e3:.1f} mm, {math.degrees(ea):.1f} deg): no target pair "
                "can be reached from it; move the tray (tray pose)")


def _set_angles(planner, reach, prob) -> None:
    """Give the planner the reachability-chosen angle of every reachable target node (not the starts)."""
    starts = {int(prob.start[1]), int(prob.start[2])}     # the grasps held now keep their angles
    for g in (1, 2):
        for n, v in reach[g].known.items():
            if v is not None and n not in starts:
                planner._angles[n] = (v[0], "reach")


def _best_within(planner, com, mass, pairs, spec, jopt, robot):
    best = (None, None, None)
    last = None
    for n1, n2, _J in pairs:
        plan, res, err = _try(planner, com, mass, (n1, n2), "reachable pair of largest joint-limit margin", spec, jopt, robot)
        if plan is None:
            last = err
            continue
        if best[1] is None or res.stats["joint_margin"]["value"] > best[1].stats["joint_margin"]["value"]:
            best = (plan, res, None)
    return best if best[0] is not None else (None, None, last)


def _first_beyond(planner, com, mass, pairs, spec, jopt, robot, last):
    for n1, n2, _J in pairs:
        plan, res, err = _try(planner, com, mass, (n1, n2), "best-balanced reachable pair", spec, jopt, robot)
        if plan is not None:
            return plan, res, None
        last = err
    return None, None, last


def _robot_block(plan, res, prob, j_star, how, base_res, base_err, counts) -> dict[str, Any]:
    d = res.to_dict()
    n1, n2 = plan["solver"]["tie_break"]["nodes"]
    ev = prob.evaluate(n1, n2)
    gp = prob.dmg.grasp_points
    # the cost as the pairs were ranked (the same matrix as the slack)
    ev["J"] = float(pair_cost_matrix(gp[[n1]], gp[[n2]], prob.p_com, prob.weights, prob.f_com)[0, 0])
    res_opt = plan["solver"]["result"]
    return {
        "name": d["robot"]["name"], "urdf": d["robot"]["urdf"], "sha256": d["robot"]["sha256"],
        "ee": d["robot"]["ee"], "tools": d["robot"]["tools"], "tray_pose": d["tray_pose"],
        "joint_margin": d["quality"]["joint_margin"], "position_error_m": d["quality"]["position_error_m"],
        "angle_error_rad": d["quality"]["angle_error_rad"],
        "choice": {"rule": how, "pairs_within_slack": counts[0], "pairs_beyond_slack": counts[1],
                   "J": float(ev["J"]), "J_optimum": j_star, "J_gap": float(ev["J"]) - j_star,
                   "torque_error_gap_Nm": float(ev["torque_error_Nm"]) - float(res_opt.get("torque_error_Nm", math.nan)),
                   "force_error_gap_N": float(ev["force_error_N"]) - float(res_opt.get("force_error_N", math.nan))},
        "planner_pair": {"reachable": base_res is not None,
                         "joint_margin": None if base_res is None else base_res.stats["joint_margin"]["value"],
                         **({} if base_err is None else {"blocker": base_err})},
    }
