"""Tolerance mode's motion search: the least-sliding qualifying pair whose whole motion is safe.

Tolerance mode (:mod:`dmgplan.planning.tolerance`) proves its choice least-sliding, but the pair's
motion may be blocked, or only slide over penalised edges (a plan with ``collision_free: false``).
Like the cost-order search (:mod:`dmgplan.planning.search`), the search below then takes the next
qualifying pairs in increasing sliding (the choice's ``following``, proven the same way) and checks
each one's whole motion until one is safe. It refuses when no qualifying pair has a safe motion;
after penalised slides it is bounded like the cost-order one (:func:`~dmgplan.planning.search.penalised_budget`)
and, stopped with none safe, the planner keeps the sliding plan and says so
(docs/theory.md#least-sliding-within-tolerances).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from dmgplan.errors import UnreachableError
from dmgplan.planning.search import Budget, SearchStopped, penalised_budget, planner_checks, stopped_rule


def _stuck_start(clear, starts: dict, choice, reason: str) -> None:
    """Refuse when a start grasp touches an object: no motion from it is safe."""
    stuck = [g for g in (1, 2) if not clear(starts[g])]
    if stuck:
        raise UnreachableError(f"no target pair in the regions has a safe motion (gripper {stuck[0]}'s start grasp "
                               f"touches an object); best blocked pair ({choice.nodes[0]}, {choice.nodes[1]}): {reason}")


def planner_tolerance_search(planner, prob, choice, reason: str):
    """:func:`tolerance_search` for a :class:`dmgplan.planning.planner.Planner` (its motion check, its
    world for the shortcut, its time limit), when every motion to ``choice`` is blocked.

    Returns
    -------
    (best Alternative, alternatives, Motion), dict, SlidingChoice
        What the planner needs to finish the plan, the ``motion_search`` block and the choice kept.
    """
    starts = dict(prob.start)
    safe, clear, _leaves = planner_checks(planner, starts)
    o = planner.options
    _stuck_start(clear, starts, choice, reason)
    budget = None if o.search_time_limit is None else Budget(o.search_time_limit)
    kept, result, report = tolerance_search(lambda t: safe(prob, t), choice, reason, o.tolerances.describe(),
                                            budget, clear)
    return result, report.to_dict(), kept


def planner_tolerance_penalised_search(planner, prob, choice, kept, reason: str):
    """Tolerance mode's search when the motion to ``choice`` (the least-sliding qualifying pair) only
    slides over penalised edges (``kept``: the planner's ``(best Alternative, alternatives, Motion)``
    for it, ``reason``: its hits): the least-sliding qualifying pair with a collision-free motion
    replaces it; with none, :class:`UnreachableError`. The search stops at :func:`penalised_budget`'s
    limits (or when the sliding order's own time limit stopped it); stopped with none found, ``kept``
    is returned with a report that says the search was not exhaustive and which limit stopped it.

    Returns
    -------
    (best Alternative, alternatives, Motion), dict, SlidingChoice
    """
    starts = dict(prob.start)
    safe, clear, _leaves = planner_checks(planner, starts)
    o = planner.options
    _stuck_start(clear, starts, choice, reason)
    budget = penalised_budget(o)
    try:
        nxt, result, report = tolerance_search(lambda t: safe(prob, t), choice, reason, o.tolerances.describe(),
                                               budget, clear)
    except SearchStopped as stop:
        nodes = (int(choice.nodes[0]), int(choice.nodes[1]))
        report = ToleranceSearch(nodes, reason, nodes, choice.cost, choice.cost, stop.checked, False, stop.time_s,
                                 stop.by, budget.to_dict())
        return kept, report.to_dict(), choice
    return result, report.to_dict(), nxt


@dataclass(frozen=True)
class ToleranceSearch:
    """How tolerance mode found its targets when the least-sliding qualifying pair had no safe motion.

    Attributes
    ----------
    blocked_nodes : (int, int)
        The least-sliding qualifying pair, whose every motion was blocked (or only slid over
        penalised edges).
    blocked_reason : str
    nodes : (int, int)
        The pair kept: the least-sliding qualifying pair whose whole motion is safe; the blocked
        one when a limit stopped the search after penalised slides (the plan not ``collision_free``).
    sliding_cost_m, blocked_sliding_cost_m : float
        Algorithm 1's cost (m) of the pair kept and of the blocked one.
    pairs_checked : int
        Qualifying pairs whose motion was checked (the blocked one included).
    exhaustive : bool
        False when a limit stopped the search (or the sliding order).
    time_s : float
    stopped_by : str or None
        ``"time"`` or ``"pairs"``: the limit that stopped the search (None: none did).
    limits : dict or None
        The search's limits, ``{"seconds": ..., "pairs": ...}`` (None: no limit).
    """

    blocked_nodes: tuple[int, int]
    blocked_reason: str
    nodes: tuple[int, int]
    sliding_cost_m: float
    blocked_sliding_cost_m: float
    pairs_checked: int
    exhaustive: bool
    time_s: float
    stopped_by: str | None = None
    limits: dict | None = None

    def to_dict(self) -> dict[str, Any]:
        kept = not self.exhaustive and self.nodes == self.blocked_nodes
        rule = stopped_rule("the least-sliding qualifying pair", "a qualifying pair", self.stopped_by) if kept else \
            "the least-sliding target pair within the tolerances whose whole motion is collision-free"
        return {"blocked_nodes": list(self.blocked_nodes), "blocked_reason": self.blocked_reason,
                "nodes": list(self.nodes), "sliding_cost_m": self.sliding_cost_m,
                "blocked_sliding_cost_m": self.blocked_sliding_cost_m,
                "sliding_above_least": self.sliding_cost_m - self.blocked_sliding_cost_m,
                "pairs_checked": self.pairs_checked, "exhaustive": self.exhaustive, "time_s": self.time_s,
                "stopped_by": self.stopped_by, "limits": self.limits, "rule": rule}


def tolerance_search(reach, choice, reason: str, describe: str, budget: Budget | None = None, node_clear=None):
    """The least-sliding qualifying pair whose whole motion is safe, in increasing sliding order.

    Parameters
    ----------
    reach : callable
        ``(node1, node2) -> result``: a safe motion to that pair, raising :class:`UnreachableError`
        when it has none.
    choice : dmgplan.planning.tolerance.SlidingChoice
        The least-sliding qualifying pair (found blocked, ``reason`` why); its ``following`` gives the
        next ones in increasing sliding.
    describe : str
        The tolerances, for the refusal.
    budget : Budget or None
        When the search stops (None: it runs to the end).
    node_clear : callable or None
        ``node -> bool``, False where no rest pose is clear of the objects (such pairs are skipped).

    Returns
    -------
    SlidingChoice, result, ToleranceSearch

    Raises
    ------
    UnreachableError
        No qualifying pair has a safe motion; :class:`SearchStopped` when none was found within the
        budget or the sliding order's own time limit.
    """
    t0 = time.perf_counter()
    clear: dict[int, bool] = {}

    def ok(n: int) -> bool:
        if node_clear is None:
            return True
        if n not in clear:
            clear[n] = bool(node_clear(n))
        return clear[n]

    checked = 1
    exhaustive = choice.exhaustive
    by = None
    for nxt in choice.following or ():
        exhaustive = exhaustive and nxt.exhaustive
        if not (ok(nxt.nodes[0]) and ok(nxt.nodes[1])):
            continue
        if budget is not None and (by := budget.stopped(t0, checked)) is not None:
            break
        checked += 1
        try:
            result = reach(nxt.nodes)
        except UnreachableError:
            continue
        report = ToleranceSearch(tuple(choice.nodes), reason, tuple(nxt.nodes), nxt.cost, choice.cost, checked,
                                 exhaustive and by is None, time.perf_counter() - t0, None,
                                 None if budget is None else budget.to_dict())
        return nxt, result, report
    exhaustive = by is None and exhaustive and getattr(choice.following, "exhaustive", True)  # the order's time limit
    fail = (f"no target pair in the regions has a safe motion within the tolerances ({describe}){{how}}; "
            f"best blocked pair ({choice.nodes[0]}, {choice.nodes[1]}): {reason}")
    if exhaustive:
        raise UnreachableError(fail.format(how=""))
    limit = "its time limit" if by is None else budget.describe(by)
    raise SearchStopped(fail.format(how=f" among the {checked} least-sliding (the search stopped at {limit}: "
                                        "not exhaustive)"), checked, time.perf_counter() - t0, by or "time")
