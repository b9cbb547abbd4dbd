"""A complete motion search: the best-balanced target pair whose whole motion is safe.

The planner first tries the balanced targets it chose (the tie-break's pair): Algorithm 1's four
alternatives, each with its target angles and both rotation directions at free-all-round nodes
(:func:`dmgplan.planning.motion.choose_motion`). When every motion of that pair is blocked, a
refusal would be premature: another pair, a little less balanced, may be reachable safely. The
search below takes the candidate pairs in increasing order of the problem's cost (the expected
cost under a COM covariance), each unordered pair once (Algorithm 1 tries both assignments),
and checks each lazily -- paths, then the whole timed motion -- until one is safe. It refuses
only when no pair in the regions has a safe motion, naming the best blocked pair
(docs/theory.md#complete-motion-search).

The search also starts when the preferred pair's motion only slides over penalised edges (a plan with
``collision_free: false``). Every such search is bounded by default (:data:`PENALISED_SEARCH_TIME_LIMIT`,
or a number of pairs, :data:`PENALISED_SEARCH_PAIR_LIMIT`, for the same plan on every run:
:func:`search_budget`); stopped with none safe, the planner keeps the best sliding plan it has (the
preferred pair's after penalised slides, else the cheapest pair seen that reaches its targets over
penalised edges) or refuses, and says the search was not exhaustive and which limit stopped it.

Tolerance mode searches the same way over its qualifying pairs, in increasing sliding order
(:mod:`dmgplan.planning.tolerance_motion`; docs/theory.md#least-sliding-within-tolerances).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.balance.cost import pair_chunks
from dmgplan.errors import UnreachableError

#: Seconds a safe-motion search runs by default (after a blocked motion or penalised slides, in cost
#: order or tolerance mode's sliding order); stopped, the planner keeps the best sliding plan it has.
PENALISED_SEARCH_TIME_LIMIT = 5.0

#: Pairs whose motion that search checks (the preferred one included) when it is bounded by a count
#: instead of the clock (``search_pair_limit``, or ``DMGPLAN_DETERMINISTIC=1``): well above the 10 the
#: random scenes of benchmarks/bench_refusals.py needed to find a safe pair, and about 3 s of checks
#: on an idle machine where none is found (its scene 39), in line with the 5 s limit.
PENALISED_SEARCH_PAIR_LIMIT = 50


@dataclass(frozen=True)
class Budget:
    """When a search gives up: after ``time_s`` seconds (wall clock, checked between pairs) or once
    ``pairs`` pairs' motions are checked (the preferred one included); None: no such limit."""

    time_s: float | None = None
    pairs: int | None = None

    def stopped(self, t0: float, checked: int) -> str | None:
        """``"pairs"`` or ``"time"`` when that limit is reached (``t0``: the search's start,
        ``time.perf_counter()``; ``checked``: pairs checked so far), else None."""
        if self.pairs is not None and checked >= self.pairs:
            return "pairs"
        if self.time_s is not None and time.perf_counter() - t0 > self.time_s:
            return "time"
        return None

    def describe(self, by: str) -> str:
        return f"its {self.pairs}-pair limit" if by == "pairs" else f"its {self.time_s:g} s time limit"

    def to_dict(self) -> dict[str, Any]:
        return {"seconds": self.time_s, "pairs": self.pairs}


def search_budget(options) -> Budget:
    """The budget of every safe-motion search (after a blocked motion or penalised slides, in cost
    order or tolerance mode's sliding order), from :class:`~dmgplan.planning.options.PlanOptions`:
    ``search_pair_limit`` pairs when given, else :data:`PENALISED_SEARCH_PAIR_LIMIT` pairs under
    ``DMGPLAN_DETERMINISTIC=1`` (a run's plan then does not depend on the machine's speed), else
    :data:`PENALISED_SEARCH_TIME_LIMIT` seconds; a ``search_time_limit`` given applies as well."""
    from dmgplan.core.jsonio import deterministic_env

    pairs = options.search_pair_limit
    if pairs is None and deterministic_env():
        pairs = PENALISED_SEARCH_PAIR_LIMIT
    t = options.search_time_limit
    if t is None and pairs is None:
        t = PENALISED_SEARCH_TIME_LIMIT
    return Budget(t, pairs)


class SearchStopped(UnreachableError):
    """The search's time limit hit before a pair with a safe motion was found (not exhaustive).

    Attributes
    ----------
    checked : int
        Pairs whose motion was checked (the preferred one included).
    time_s : float
    by : str
        The limit that stopped it: ``"time"`` or ``"pairs"``.
    """

    def __init__(self, message: str, checked: int, time_s: float, by: str = "time"):
        super().__init__(message)
        self.checked = checked
        self.time_s = time_s
        self.by = by


@dataclass(frozen=True, kw_only=True)
class SearchReport:
    """What every safe-motion search reports (the ``motion_search`` block), whatever order it searches in.

    Attributes
    ----------
    blocked_nodes : (int, int)
        The preferred pair, whose every motion was blocked (or only slid over penalised edges).
    blocked_reason : str
        Why.
    nodes : (int, int)
        The pair kept.
    pairs_checked : int
        Pairs whose motion was checked (the preferred one included).
    exhaustive : bool
        False when a limit stopped the search.
    time_s : float
    stopped_by : str or None
        ``"time"`` or ``"pairs"``: the limit that stopped the search (None: none did).
    limits : dict or None
        The search's limits, ``{"seconds": ..., "pairs": ...}`` (None: no limit).
    """

    blocked_nodes: tuple[int, int]
    blocked_reason: str
    nodes: tuple[int, int]
    pairs_checked: int
    exhaustive: bool
    time_s: float
    stopped_by: str | None = None
    limits: dict | None = None

    def _search_dict(self) -> dict[str, Any]:
        """The block's keys every search writes (the rule aside)."""
        return {"blocked_nodes": list(self.blocked_nodes), "blocked_reason": self.blocked_reason,
                "nodes": list(self.nodes), "pairs_checked": self.pairs_checked, "exhaustive": self.exhaustive,
                "time_s": self.time_s, "stopped_by": self.stopped_by, "limits": self.limits}

    def _stopped_rule(self, preferred: str, seen: str, sought: str) -> str:
        """The ``rule`` when a limit stopped the search with no safe pair and a sliding plan was kept:
        ``preferred`` names the blocked pair kept, ``seen`` another pair kept, ``sought`` what was
        searched for."""
        kept = preferred if self.nodes == self.blocked_nodes else seen
        return (f"{kept}, kept with collision_free false: the search for {sought} whose whole motion is "
                f"collision-free stopped at its {'pair' if self.stopped_by == 'pairs' else 'time'} limit")


@dataclass(frozen=True, kw_only=True)
class MotionSearch(SearchReport):
    """How the targets were found in cost order when the preferred pair (the tie-break's) had no safe
    motion: :class:`SearchReport`, ``nodes`` the cheapest pair whose whole motion is safe, and

    Attributes
    ----------
    J, J_optimum : float
        Its cost and the unconstrained optimum's (WB eq. 10; expected cost with a COM covariance).
    torque_error_Nm, optimum_torque_error_Nm, force_error_N, optimum_force_error_N : float
        Errors at the COM of the pair kept and of the optimum pair.
    """

    J: float
    J_optimum: float
    torque_error_Nm: float
    optimum_torque_error_Nm: float
    force_error_N: float
    optimum_force_error_N: float

    def to_dict(self) -> dict[str, Any]:
        return {**self._search_dict(), "J": self.J, "J_optimum": self.J_optimum,
                "cost_above_optimum": self.J - self.J_optimum,
                "torque_error_Nm": self.torque_error_Nm, "optimum_torque_error_Nm": self.optimum_torque_error_Nm,
                "force_error_N": self.force_error_N, "optimum_force_error_N": self.optimum_force_error_N,
                "rule": self.rule}

    @property
    def rule(self) -> str:
        if not self.exhaustive:  # a limit stopped the search: what is kept is a sliding motion, not a safe one
            return self._stopped_rule("the preferred pair",
                                      "the cheapest pair seen whose motion reaches its targets over penalised edges", "a pair")
        return "the cheapest target pair whose whole motion is collision-free"


def ranked_pairs(problem, pair_cost) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate pairs with a finite cost, cheapest first (ties in row-major order).

    Parameters
    ----------
    problem : BalanceProblem
    pair_cost : callable
        ``(P1, P2) -> (n1, n2)`` costs of grasp points.

    Returns
    -------
    J : ndarray, shape (K,)
    node1, node2 : ndarray of int, shape (K,)
    """
    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    Js, r, c = [], [], []
    for sl in pair_chunks(len(c1), len(c2)):
        J = pair_cost(gp[c1[sl]], gp[c2])
        ii, jj = np.nonzero(np.isfinite(J) & (c1[sl][:, None] != c2[None, :]))
        Js.append(J[ii, jj])
        r.append(c1[sl][ii])
        c.append(c2[jj])
    J, a, b = np.concatenate(Js), np.concatenate(r), np.concatenate(c)
    k = np.argsort(J, kind="stable")
    return J[k], a[k], b[k]


def rest_clear(geom, dmg, node: int, objects, angle: float | None = None) -> bool:
    """Whether a gripper can stand at ``node`` without touching the objects: at ``angle`` (rad) if
    given, else at some sampled angle of its arc (:func:`dmgplan.balance.angles.arc_samples`, the
    angles a target angle is chosen from).

    A node where every angle hits an object cannot end a safe motion: the search skips its pairs.
    """
    from dmgplan.balance.angles import arc_samples

    th = arc_samples(dmg, node) if angle is None else np.array([float(angle)])
    k = len(th)
    P = np.repeat(dmg.positions[[node]], k, 0)
    N = np.repeat(dmg.normals[[node]], k, 0)
    W = np.full(k, float(dmg.widths[node]))
    hit = np.zeros(k, bool)
    for ob in objects:
        for o in ob.objs:
            hit |= np.asarray(geom.poses_collide(P, N, W, None, o, thetas=th), bool)
            if hit.all():
                return False
    return True


def can_leave(dmg, geom, edge_angles, node: int, angle: float, objects, slide_at=None) -> bool:
    """Whether a gripper standing at ``node`` at ``angle`` (rad) can set off along some edge: the turn
    to the edge's slide angle (either way round where the node is free all round) and the slide to
    the neighbour clear of the objects; or, where ``slide_at(u, v, angle)`` says the edge may be slid
    at the angle it stands at (its turn done at another node, :mod:`dmgplan.planning.placement`),
    that slide clear of them. Otherwise every motion that moves it collides.
    """
    from dmgplan.planning.sweep import first_hit, segment_poses
    from dmgplan.planning.trajectory import free_all_round, path_segments

    e = dmg.edges
    nbrs = sorted(set(e[e[:, 0] == node, 1].tolist()) | set(e[e[:, 1] == node, 0].tolist()))
    ways = [frozenset(), frozenset({0})] if free_all_round(dmg, node) else [frozenset()]
    for nb in nbrs:
        ang = float(edge_angles[dmg.edge_index(node, nb)])
        tries = [(flips, None) for flips in ways]
        if slide_at is not None and slide_at(node, nb, angle):
            tries.append((frozenset(), {0: float(angle)}))
        for flips, moved in tries:
            segs = path_segments(dmg, 0, [node, nb], angle, ang if moved is None else float(angle), edge_angles,
                                 flips, moved)
            if all(first_hit(geom, *segment_poses(sg), objects) is None for sg in segs):
                return True
    return False


@dataclass(frozen=True)
class Prune:
    """Sound shortcuts of the search, each a necessary condition of a safe motion.

    Attributes
    ----------
    node_clear : callable
        ``node -> bool``: False where no rest pose at the node is clear of the objects
        (:func:`rest_clear`; at a start node, the start pose itself). Pairs with such a target are
        skipped unchecked, and nothing is checked when a start pose is not clear.
    leaves : callable
        ``gripper -> bool``: False when the gripper cannot set off from its start without touching
        an object (:func:`can_leave`): only assignments that leave it at its start are checked.
    """

    node_clear: Any
    leaves: Any


def _assignable(a: int, b: int, starts: dict, stays: dict) -> bool:
    """Whether some assignment of targets (a, b) keeps every gripper that cannot leave at its start."""
    given = (not stays[1] or a == starts[1]) and (not stays[2] or b == starts[2])
    swapped = (not stays[1] or b == starts[1]) and (not stays[2] or a == starts[2])
    return given or swapped


def search_safe_pair(reach, problem, pair_cost, optimum: tuple[int, int], blocked: tuple[int, int],
                     reason: str, budget: Budget | None = None, prune: Prune | None = None):
    """The cheapest candidate pair whose whole motion is safe, best first.

    Parameters
    ----------
    reach : callable
        ``(node1, node2) -> result``: paths and a safe motion to that pair, raising
        :class:`UnreachableError` when it has none (the planner's own check).
    problem : BalanceProblem
    pair_cost : callable
        ``(P1, P2) -> (n1, n2)`` costs; the order of the search.
    optimum : (int, int)
        The unconstrained optimum pair (for the report).
    blocked : (int, int)
        The pair already found blocked, and ``reason`` why.
    budget : Budget or None
        When the search stops (None: it runs to the end).
    prune : Prune or None
        Necessary conditions checked first (skipped pairs are not counted as checked).

    Returns
    -------
    (node1, node2), result, MotionSearch

    Raises
    ------
    UnreachableError
        No pair in the regions has a safe motion; :class:`SearchStopped` when none was found within
        the budget.
    """
    t0 = time.perf_counter()
    clear: dict[int, bool] = {}

    def ok(n: int) -> bool:
        if prune is None:
            return True
        if n not in clear:
            clear[n] = bool(prune.node_clear(n))
        return clear[n]

    fail = ("no target pair in the regions has a safe motion{how}; best blocked pair "
            f"({blocked[0]}, {blocked[1]}): {reason}")
    starts = dict(problem.start)
    stuck = [g for g in (1, 2) if not ok(starts[g])]
    if stuck:
        raise UnreachableError(fail.format(how=f" (gripper {stuck[0]}'s start grasp touches an object)"))
    stays = {g: prune is not None and not prune.leaves(g) for g in (1, 2)}
    J, a, b = ranked_pairs(problem, pair_cost)
    seen = {frozenset(blocked)}
    checked = 1
    by = None
    for k in range(len(J)):
        key = frozenset((int(a[k]), int(b[k])))
        if key in seen or not (ok(int(a[k])) and ok(int(b[k]))) \
                or not _assignable(int(a[k]), int(b[k]), starts, stays):
            continue
        if budget is not None and (by := budget.stopped(t0, checked)) is not None:
            break
        seen.add(key)
        checked += 1
        pair = (int(a[k]), int(b[k]))
        try:
            result = reach(pair)
        except UnreachableError:
            continue
        report = _report(problem, pair_cost, optimum, (blocked, reason), pair, checked, time.perf_counter() - t0)
        return pair, result, dataclasses.replace(report, limits=None if budget is None else budget.to_dict())
    if by is None:
        raise UnreachableError(fail.format(how=""))
    how = f" among the {checked} cheapest (the search stopped at {budget.describe(by)}: not exhaustive)"
    raise SearchStopped(fail.format(how=how), checked, time.perf_counter() - t0, by)


def _report(problem, pair_cost, optimum, why, pair, checked: int, dt: float, exhaustive: bool = True) -> MotionSearch:
    """The :class:`MotionSearch` of a pair found safe (``why``: the blocked pair and the reason); the
    search reached it in cost order before any limit, so it is exhaustive. ``exhaustive=False``:
    the blocked pair itself, kept because a limit stopped the search."""
    blocked, reason = why
    gp = problem.dmg.grasp_points
    j = float(pair_cost(gp[[pair[0]]], gp[[pair[1]]])[0, 0])
    j0 = float(pair_cost(gp[[optimum[0]]], gp[[optimum[1]]])[0, 0])
    e, e0 = problem.evaluate(*pair), problem.evaluate(*optimum)
    return MotionSearch(blocked_nodes=(int(blocked[0]), int(blocked[1])), blocked_reason=reason, nodes=pair,
                        pairs_checked=checked, exhaustive=exhaustive, time_s=dt,
                        J=j, J_optimum=j0 if math.isfinite(j0) else j,
                        torque_error_Nm=e["torque_error_Nm"], optimum_torque_error_Nm=e0["torque_error_Nm"],
                        force_error_N=e["force_error_N"], optimum_force_error_N=e0["force_error_N"])


def planner_checks(planner, starts: dict):
    """The planner's safe-motion check and its shortcuts' node test, for the searches."""
    from dmgplan.dmg.objects import object_obstacle

    objs = [object_obstacle(ob) for ob in planner.objects]
    geom = planner.obstacles.geometry

    def safe(prob, t):
        best, alts, motion = planner._reach(prob, starts, t)
        if not motion.clean:
            raise Penalised(f"every alternative's motion collides: {motion.hits[0].describe()}",
                            (best, alts, motion))
        return best, alts, motion

    def clear(n):
        # a start is where every motion begins, at its start angle; a target may end at any angle of its arc
        angle = planner.angle(n)[0] if n in starts.values() else None
        return rest_clear(geom, planner.dmg, n, objs, angle)

    def leaves(g):
        from dmgplan.planning.placement import slide_allowed

        s = starts[g]
        return can_leave(planner.dmg, geom, planner.obstacles.samples.angles, s, planner.angle(s)[0], objs,
                         lambda u, v, a: slide_allowed(planner, u, v, a))

    return safe, clear, leaves


def _pair_cost(prob, cov):
    """The search's order: ``(P1, P2) -> (n1, n2)`` costs (the expected cost under ``cov``)."""
    from dmgplan.balance.cost import pair_cost_matrix

    if cov is None:
        def pair_cost(P1, P2):
            return pair_cost_matrix(P1, P2, prob.p_com, prob.weights, prob.f_com)
    else:
        from dmgplan.balance.robust import robust_pair_cost_matrix

        def pair_cost(P1, P2):
            return robust_pair_cost_matrix(P1, P2, prob.p_com, cov, prob.f_com, prob.weights)
    return pair_cost


class Penalised(UnreachableError):
    """A pair's motion reaches its targets but slides over penalised edges (``result``: the planner's
    ``(best Alternative, alternatives, Motion)`` for it): not safe, kept as the fallback of a stopped search."""

    def __init__(self, message: str, result):
        super().__init__(message)
        self.result = result


def planner_search(planner, prob, cov, optimum: tuple[int, int], blocked: tuple[int, int], reason: str):
    """:func:`search_safe_pair` for a :class:`dmgplan.planning.planner.Planner`: its motion check
    (a motion counts only when collision-free), its costs (the expected cost under ``cov``) and
    its world for the shortcuts, within :func:`search_budget`'s limits. Stopped with none safe,
    the cheapest pair seen whose motion reaches its targets over penalised edges is kept (a report
    that says the search was not exhaustive); with none such, :class:`SearchStopped`.

    Returns
    -------
    (node1, node2), (best Alternative, alternatives, Motion), dict
        The pair kept, what the planner needs to finish the plan, and the ``motion_search`` block.
    """
    pair_cost = _pair_cost(prob, cov)
    safe, clear, leaves = planner_checks(planner, dict(prob.start))
    budget = search_budget(planner.options)
    fallback: list = []

    def check(t):
        try:
            return safe(prob, t)
        except Penalised as exc:
            if not fallback:
                fallback.append(((int(t[0]), int(t[1])), exc.result))
            raise

    try:
        pair, result, report = search_safe_pair(check, prob, pair_cost, optimum, tuple(blocked), reason, budget,
                                                Prune(clear, leaves))
    except SearchStopped as stop:
        if not fallback:
            raise
        pair, result = fallback[0]
        report = _report(prob, pair_cost, optimum, (tuple(blocked), reason), pair, stop.checked, stop.time_s, False)
        report = dataclasses.replace(report, stopped_by=stop.by, limits=budget.to_dict())
    return pair, result, report.to_dict()


def planner_penalised_search(planner, prob, cov, optimum: tuple[int, int], blocked: tuple[int, int], kept,
                             reason: str):
    """The search when the preferred pair ``blocked``'s motion only slides over penalised edges (``kept``:
    the planner's ``(best Alternative, alternatives, Motion)`` for it, ``reason``: its hits): a pair with a
    collision-free motion replaces it; with none in the regions, :class:`UnreachableError`. The
    search stops at :func:`search_budget`'s limits; stopped with none found, ``kept`` is returned
    with a report that says the search was not exhaustive and which limit stopped it.

    Returns
    -------
    (best Alternative, alternatives, Motion), dict
        What the planner needs to finish the plan and the ``motion_search`` block.
    """
    budget = search_budget(planner.options)
    pair_cost = _pair_cost(prob, cov)
    safe, clear, leaves = planner_checks(planner, dict(prob.start))
    blocked = (int(blocked[0]), int(blocked[1]))
    try:
        _pair, result, report = search_safe_pair(lambda t: safe(prob, t), prob, pair_cost, optimum, blocked, reason,
                                                 budget, Prune(clear, leaves))
    except SearchStopped as stop:
        report = _report(prob, pair_cost, optimum, (blocked, reason), blocked, stop.checked, stop.time_s, False)
        return kept, dataclasses.replace(report, stopped_by=stop.by, limits=budget.to_dict()).to_dict()
    return result, report.to_dict()
