"""Reachability-aware targets (``dmgplan balance --robot yumi``): plans whose whole motion the arms can follow.

Balancing leaves freedom: the orientation at a target node (any angle of its arc balances equally)
and, for torque balancing, a family of near-optimal target pairs (every grasp line through the COM;
docs/theory.md#tie-break). :func:`reachable_plan` spends it on the robot:

1. **target angles**: at every candidate target node, among the angles clear of the tray
   (:func:`dmgplan.balance.angles.ranked_angles`, at most ``angles`` of them), the one whose grasp
   pose the gripper's arm reaches with the largest joint-limit margin (IK, :mod:`dmgplan.robot.ik`);
   a node no angle reaches is dropped;
2. **pairs within the slack**: the pairs the tie-break chooses among
   (:func:`dmgplan.balance.tiebreak.least_sliding_within_slack`, with the planner's slack
   ``PlanOptions.tie_tol``, the default :class:`~dmgplan.balance.tiebreak.TieSlack` when it is off):
   torque error ``|tau_e|`` within ``slack.torque`` (N m) and force error ``|f_e|`` within
   ``slack.force`` (N) of the solver's optimum pair's (WB eq. 9; their rms values under the
   planner's COM covariance) and a separation penalty (WB eq. 11) no larger than the optimum's.
   Those with both nodes reachable are ranked as the tie-break ranks them (least straight-line
   sliding from the starts, then the smaller torque error, then row-major order), so the first is
   the tie-break's own pair; the first ``max_pairs`` are planned in full (paths, motion, timing) with
   their targets and angles given to :meth:`~dmgplan.planning.planner.Planner.plan` and their whole
   motion solved by IK (:func:`dmgplan.robot.joints.plan_joints`); the plan with the largest
   joint-limit margin wins;
3. **fallback**: when no pair within the slack has a reachable motion, the other pairs with both
   nodes reachable are tried in increasing cost ``J`` (WB eq. 10; the expected cost under a COM
   covariance; at most ``widen`` of them) and the first whose motion is reachable is taken; the plan
   reports how far its cost and its torque and force errors are from the optimum's;
4. otherwise :class:`~dmgplan.errors.InfeasibleError` names the blocker (the last IK failure).

The plan gets a ``robot`` block: the robot, URDF, tray pose, the chosen pair's joint-limit margin
and FK errors, how the pair was chosen (the slack, the counts within and beyond it), and whether the
planner's own pair was reachable (and its margin). The planner passed in is not changed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmgplan.balance.angles import ranked_angles
from dmgplan.balance.cost import pair_cost_matrix, penalty
from dmgplan.balance.tiebreak import TieSlack, pair_error_matrices, straight_sliding
from dmgplan.errors import InfeasibleError
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.planning.result import Plan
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


def _pair_costs(prob, cov):
    """``(P1, P2) -> (n1, n2)`` costs the planner ranks pairs by: ``J`` (WB eq. 10), or its
    expectation under the COM covariance ``cov`` (m^2)."""
    if cov is None:
        return lambda A, B: pair_cost_matrix(A, B, prob.p_com, prob.weights, prob.f_com)
    from dmgplan.balance.robust import robust_pair_cost_matrix

    return lambda A, B: robust_pair_cost_matrix(A, B, prob.p_com, cov, prob.f_com, prob.weights)


def _candidate_pairs(prob, optimum: tuple[int, int], slack: TieSlack, cov=None) -> tuple[list, list, float]:
    """The candidate pairs within the tie-break slack and beyond it, and the optimum's cost.

    Within: the pairs :func:`dmgplan.balance.tiebreak.least_sliding_within_slack` chooses among
    (torque and force errors within ``slack`` of the ``optimum`` pair's, rms under ``cov``; separation
    penalty no larger), by least sliding, then torque error, then row-major order. Beyond: the other
    pairs of finite cost, by increasing cost. Each a list of ``(node1, node2, J)``.
    """
    w = prob.weights
    gp = prob.dmg.grasp_points
    c1, c2 = np.asarray(prob.candidates[1], int), np.asarray(prob.candidates[2], int)
    P1, P2 = gp[c1], gp[c2]
    o1, o2 = int(optimum[0]), int(optimum[1])
    t_opt, f_opt = (float(a[0, 0]) for a in pair_error_matrices(gp[[o1]], gp[[o2]], prob.p_com, prob.f_com, cov))
    t, f = pair_error_matrices(P1, P2, prob.p_com, prob.f_com, cov)
    inside = (t <= t_opt + slack.torque) & (f <= f_opt + slack.force)
    if w.gamma:
        pen = w.gamma * penalty(P2[None, :, :] - P1[:, None, :], w)
        inside &= pen <= float(w.gamma * penalty(gp[o2] - gp[o1], w)) + 1e-15
    J = _pair_costs(prob, cov)(P1, P2)
    j_star = float(_pair_costs(prob, cov)(gp[[o1]], gp[[o2]])[0, 0])
    ii, jj = np.divmod(np.flatnonzero(inside), len(c2))
    s = straight_sliding(P1[ii], P2[jj], gp[prob.start[1]], gp[prob.start[2]])
    order = np.lexsort((t[ii, jj], s))
    within = [(int(c1[ii[k]]), int(c2[jj[k]]), float(J[ii[k], jj[k]])) for k in order]
    oi, oj = np.nonzero(np.isfinite(J) & ~inside)
    order = np.argsort(J[oi, oj], kind="stable")
    beyond = [(int(c1[oi[k]]), int(c2[oj[k]]), float(J[oi[k], oj[k]])) for k in order]
    return within, beyond, j_star


def _margin(res) -> float | None:
    """The smallest joint-limit margin (rad) of a joints result, None without one."""
    return None if res is None else float(res.stats["joint_margin"]["value"])


class DirectionRank:
    """The planner's ``motion_rank`` hook (:meth:`~dmgplan.planning.planner.Planner.plan`): each
    rotation-direction variant of a motion scored by the joint-limit margin (rad) of its whole motion
    (:func:`dmgplan.robot.joints.plan_joints`), None when the arms do not reach it; every variant's
    joints are kept, so that the chosen plan's are not solved again."""

    def __init__(self, spec: RobotSpec, jopt: JointsOptions, robot):
        self.spec, self.jopt, self.robot = spec, jopt, robot
        self.seen: list[tuple[Plan, Any, str | None, tuple]] = []

    def __call__(self, plan: Plan, turns: tuple) -> float | None:
        from dmgplan.errors import DmgplanError

        try:
            res, err = plan_joints(plan, self.spec, self.jopt, robot=self.robot), None
        except DmgplanError as exc:
            res, err = None, str(exc)
        self.seen.append((plan, res, err, turns))
        return None if res is None else float(res.stats["joint_margin"]["value"])

    def result(self, plan: Plan):
        """``(joints result or None, error or None)`` of the variant ``plan`` is."""
        for p, res, err, _turns in self.seen:
            if p.document is plan.document:
                return res, err
        return None, "the planner returned a motion that was not ranked"

    def block(self, plan: Plan) -> dict[str, Any]:
        """``robot.rotations``: the chosen variant's turns at nodes free at every angle (which way each
        goes), how many variants were swept clear and reached, and the margin gained over the
        planner's own directions (the first variant)."""
        chosen = next(r for r in self.seen if r[0].document is plan.document)
        own = self.seen[0][1]
        gain = None if own is None or chosen[1] is None else _margin(chosen[1]) - _margin(own)
        return {"rule": "largest joint-limit margin among the collision-free rotation directions at nodes free at "
                        "every angle (the planner's own first)",
                "free_turns": [t.to_dict() for t in chosen[3] if t.free],
                "variants": len(self.seen), "variants_reached": sum(r[1] is not None for r in self.seen),
                "planner_directions": {"reachable": own is not None, "joint_margin": _margin(own)},
                "margin_gain_rad": gain}


@dataclass(frozen=True)
class _Call:
    """One :func:`reachable_plan` call: the planner, the COM (m), objects' mass (kg) and COM covariance
    (m^2, or None for the planner's), the robot and its joints options."""

    planner: Any
    com: Any
    mass: float | None
    cov: Any
    spec: RobotSpec
    jopt: JointsOptions
    robot: tuple

    def plan(self, **kw) -> Plan:
        return self.planner.plan(self.com, self.mass, com_cov=self.cov, **kw)

    def try_pair(self, pair, note: str, angles: Mapping[int, float]):
        """The plan with ``pair`` as its targets and ``angles`` at the target nodes, its rotation
        directions ranked by :class:`DirectionRank`: ``(plan, joints, rank, None)`` or
        ``(None, None, None, error)``."""
        from dmgplan.errors import DmgplanError

        rank = DirectionRank(self.spec, self.jopt, self.robot)
        try:
            plan = self.plan(targets=(int(pair[0]), int(pair[1])), target_angles=angles, choice_note=note,
                             motion_rank=rank)
        except DmgplanError as exc:
            return None, None, None, str(exc)
        res, err = rank.result(plan)
        return (plan, res, rank, None) if res is not None else (None, None, None, err)


def reachable_plan(planner, com, mass, spec: RobotSpec | None = None, joints: JointsOptions | None = None,
                   options: ReachOptions | None = None, com_cov=None) -> Plan:
    """A plan whose whole motion the robot reaches, chosen as in the module docstring.

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
        Set up for the tray, DMG and objects; not changed (the pairs and their target angles are
        given to each :meth:`~dmgplan.planning.planner.Planner.plan` call).
    com, mass
        As :meth:`Planner.plan`.
    spec : RobotSpec, optional
        Default the bundled YuMi.
    joints : JointsOptions, optional
        The tray pose (default the robot's), the acceleration limit, the IK settings.
    options : ReachOptions, optional
    com_cov : array_like, optional
        As :meth:`Planner.plan`'s: the COM covariance (m^2) to be robust to instead of the options'.

    Returns
    -------
    Plan
        The chosen pair's plan with a ``robot`` block (and the whole search's ``compute_time_s``).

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
    cov = planner.options.com_cov if com_cov is None else com_cov
    base_plan = planner.plan(com, mass, com_cov=cov)
    robot = load_robot(spec, base_plan)
    call = _Call(planner, com, mass, cov, spec, jopt, robot)
    base_res, base_err = None, None
    try:
        base_res = plan_joints(base_plan, spec, jopt, robot=robot)
    except InfeasibleError as exc:
        base_err = str(exc)
    p_com, _m_obj, m_tot = planner.total_com(com, mass)
    prob = planner.problem(p_com, m_tot)
    T_bt = tray_pose_matrix(pose)
    _check_starts(base_plan, robot[0], T_bt)
    reach = {g: NodeReach(planner, robot[0], g, T_bt, opt.angles) for g in (1, 2)}
    slack = planner.options.tie_tol if planner.options.tie_tol is not None else TieSlack()
    res_opt = base_plan["solver"]["result"]
    within, beyond, j_star = _candidate_pairs(prob, (res_opt["node1"], res_opt["node2"]), slack, cov)
    counts = (len(within), len(beyond))
    within = _reachable(within, reach, opt.max_pairs, opt.scan)
    best = _best_within(call, within, _angles(reach))
    how = "largest joint-limit margin among reachable pairs within the tie-break slack"
    if best[0] is None:
        beyond = _reachable(beyond, reach, opt.widen, opt.scan)
        best = _first_beyond(call, beyond, _angles(reach), best[3])
        how = "best-balanced reachable pair (none within the tie-break slack is reachable)"
    plan, res, rank, err = best
    if plan is None:
        n_ok = [sum(v is not None for v in reach[g].known.values()) for g in (1, 2)]
        raise InfeasibleError(f"no target pair in the regions has a motion the robot reaches at this tray pose "
                              f"({n_ok[0]} + {n_ok[1]} of the target nodes tried are reachable): {err or base_err}")
    block = _robot_block(plan, res, prob, j_star, how, base_res, base_err, counts)
    block["choice"]["slack"] = slack.to_dict()
    block["rotations"] = rank.block(plan)
    # the whole search's time, not the last plan's alone
    return plan.with_blocks(robot=block, compute_time_s=time.perf_counter() - t_start)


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


def _angles(reach) -> dict[int, float]:
    """The reachability-chosen angle (rad) of every reachable node found so far (the planner keeps
    the start grasps' own)."""
    return {n: v[0] for g in (1, 2) for n, v in reach[g].known.items() if v is not None}


def _best_within(call: _Call, pairs, angles):
    best = (None, None, None, None)
    last = None
    for n1, n2, _J in pairs:
        got = call.try_pair((n1, n2), "reachable pair of largest joint-limit margin", angles)
        if got[0] is None:
            last = got[3]
            continue
        if best[1] is None or got[1].stats["joint_margin"]["value"] > best[1].stats["joint_margin"]["value"]:
            best = got
    return best if best[0] is not None else (None, None, None, last)


def _first_beyond(call: _Call, pairs, angles, last):
    for n1, n2, _J in pairs:
        got = call.try_pair((n1, n2), "best-balanced reachable pair", angles)
        if got[0] is not None:
            return got
        last = got[3]
    return None, None, None, last


def _robot_block(plan, res, prob, j_star, how, base_res, base_err, counts) -> dict[str, Any]:
    d = res.to_dict()
    n1, n2 = plan["solver"]["tie_break"]["nodes"]
    ev = prob.evaluate(n1, n2)
    ev["J"] = plan["solver"]["tie_break"]["J"]      # the cost as the pairs were ranked (the planner's pair cost)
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


@dataclass(frozen=True)
class ReachPlanner:
    """A :class:`~dmgplan.planning.planner.Planner` whose plans are :func:`reachable_plan`'s.

    It plans as the planner does where a planner is expected -- ``plan(com, mass, com_cov)`` and
    :meth:`plan_from_estimate` -- so that every row of a batch (:mod:`dmgplan.planning.batch`, also
    in worker processes and on a Dask cluster: it pickles as its parts) and a COM estimated from a
    force-torque log get the plan ``reachable_plan`` gives that one COM.

    Attributes
    ----------
    planner : dmgplan.planning.planner.Planner
    spec : RobotSpec
    joints : JointsOptions
    reach : ReachOptions
    """

    planner: Any
    spec: RobotSpec = field(default_factory=RobotSpec)
    joints: JointsOptions = field(default_factory=JointsOptions)
    reach: ReachOptions = field(default_factory=ReachOptions)

    @property
    def options(self):
        """The planner's :class:`~dmgplan.planning.options.PlanOptions`."""
        return self.planner.options

    def plan(self, com=None, mass: float | None = None, com_cov=None) -> Plan:
        """:func:`reachable_plan` for one COM (m) and objects' mass (kg), as :meth:`Planner.plan`."""
        return reachable_plan(self.planner, com, mass, self.spec, self.joints, self.reach, com_cov=com_cov)

    def plan_from_estimate(self, estimate, source: str, mass: float | None = None, robust: bool = True) -> Plan:
        """:meth:`Planner.plan_from_estimate <dmgplan.planning.planner.Planner.plan_from_estimate>` with
        this planner's plans: the estimate's COM, its covariance (unless ``robust`` is False or the
        options give one) and mass, and the ``estimate`` block."""
        from dmgplan.planning.planner import Planner

        return Planner.plan_from_estimate(self, estimate, source, mass, robust)
