"""Tolerance mode's motion search: the least-sliding qualifying pair whose whole motion is safe.

Tolerance mode (:mod:`dmgplan.planning.tolerance`) proves its choice least-sliding, but the pair's
motion may be blocked, or only slide over penalised edges (a plan with ``collision_free: false``).
Like the cost-order search (:mod:`dmgplan.planning.search`), the search below then takes the next
qualifying pairs in increasing sliding (the choice's ``following``, proven the same way) and checks
each one's whole motion until one is safe. It refuses when no qualifying pair has a safe motion. It
is bounded like the cost-order one (:func:`~dmgplan.planning.search.search_budget`); stopped with
none safe, the planner keeps the best sliding plan it has -- after penalised slides the least-sliding
pair's, after a blocked motion the least-sliding pair seen whose motion reaches its targets over
penalised edges -- and says so, or refuses saying the search was not exhaustive
(docs/theory.md#least-sliding-within-tolerances).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from dmgplan.errors import UnreachableError
from dmgplan.planning.search import Budget, SearchReport, SearchStopped, planner_checks, search_budget


def _stuck_start(clear, starts: dict, choice, reason: str) -> None:
    """Refuse when a start grasp touches an object: no motion from it is safe."""
    stuck = [g for g in (1, 2) if not clear(starts[g])]
    if stuck:
        raise UnreachableError(f"no target pair in the regions has a safe motion (gripper {stuck[0]}'s start grasp "
                               f"touches an object); best blocked pair ({choice.nodes[0]}, {choice.nodes[1]}): {reason}")


def planner_tolerance_search(planner, prob, choice, reason: str):
    """:func:`tolerance_search` for a :class:`dmgplan.planning.planner.Planner` (its motion check, its
    world for the shortcut), when every motion to ``choice`` is blocked, within
    :func:`~dmgplan.planning.search.search_budget`'s limits. Stopped with none safe, the least-sliding
    pair seen whose motion reaches its targets over penalised edges is kept (``collision_free`` false,
    a report that says the search was not exhaustive); with none such, :class:`SearchStopped`.

    Returns
    -------
    (best Alternative, alternatives, Motion), dict, SlidingChoice
        What the planner needs to finish the plan, the ``motion_search`` block and the choice kept.
    """
    starts = dict(prob.start)
    safe, clear, _leaves = planner_checks(planner, starts)
    o = planner.options
    _stuck_start(clear, starts, choice, reason)
    kept, result, report = tolerance_search(lambda t: safe(prob, t), choice, reason, o.tolerances.describe(),
                                            search_budget(o), clear, keep_penalised=True)
    return result, report.to_dict(), kept


def planner_tolerance_penalised_search(planner, prob, choice, kept, reason: str):
    """Tolerance mode's search when the motion to ``choice`` (the least-sliding qualifying pair) only
    slides over penalised edges (``kept``: the planner's ``(best Alternative, alternatives, Motion)``
    for it, ``reason``: its hits): the least-sliding qualifying pair with a collision-free motion
    replaces it; with none, :class:`UnreachableError`. The search stops at :func:`search_budget`'s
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
    budget = search_budget(o)
    try:
        nxt, result, report = tolerance_search(lambda t: safe(prob, t), choice, reason, o.tolerances.describe(),
                                               budget, clear)
    except SearchStopped as stop:
        nodes = (int(choice.nodes[0]), int(choice.nodes[1]))
        report = ToleranceSearch(blocked_nodes=nodes, blocked_reason=reason, nodes=nodes, pairs_checked=stop.checked,
                                 exhaustive=False, time_s=stop.time_s, stopped_by=stop.by, limits=budget.to_dict(),
                                 sliding_cost_m=choice.cost, blocked_sliding_cost_m=choice.cost, collision_free=False)
        return kept, report.to_dict(), choice
    return result, report.to_dict(), nxt


@dataclass(frozen=True, kw_only=True)
class ToleranceSearch(SearchReport):
    """How tolerance mode found its targets when the least-sliding qualifying pair had no safe motion:
    :class:`~dmgplan.planning.search.SearchReport` (``blocked_nodes`` that pair, ``nodes`` the
    least-sliding qualifying pair whose whole motion is safe, or the sliding plan a limit left in place,
    ``pairs_checked`` qualifying pairs, ``exhaustive`` false also when the sliding order's own time
    limit stopped), and

    Attributes
    ----------
    sliding_cost_m, blocked_sliding_cost_m : float
        Algorithm 1's cost (m) of the pair kept and of the blocked one.
    collision_free : bool
        False when the pair kept is a sliding plan a limit left in place (the blocked pair after
        penalised slides, or the least-sliding pair seen that reaches its targets over penalised edges).
    """

    sliding_cost_m: float
    blocked_sliding_cost_m: float
    collision_free: bool = True

    def to_dict(self) -> dict[str, Any]:
        if self.collision_free:
            rule = "the least-sliding target pair within the tolerances whose whole motion is collision-free"
        else:
            rule = self._stopped_rule("the least-sliding qualifying pair", "the least-sliding qualifying pair seen "
                                      "whose motion reaches its targets over penalised edges", "a qualifying pair")
        return {**self._search_dict(), "sliding_cost_m": self.sliding_cost_m,
                "blocked_sliding_cost_m": self.blocked_sliding_cost_m,
                "sliding_above_least": self.sliding_cost_m - self.blocked_sliding_cost_m, "rule": rule}


def tolerance_search(reach, choice, reason: str, describe: str, budget: Budget | None = None, node_clear=None,
                     keep_penalised: bool = False):
    """The least-sliding qualifying pair whose whole motion is safe, in increasing sliding order.

    Parameters
    ----------
    reach : callable
        ``(node1, node2) -> result``: a safe motion to that pair, raising :class:`UnreachableError`
        when it has none (with a ``result`` attribute, e.g.
        :class:`~dmgplan.planning.search.Penalised`, when its motion reaches the pair over penalised edges).
    choice : dmgplan.planning.tolerance.SlidingChoice
        The least-sliding qualifying pair (found blocked, ``reason`` why); its ``following`` gives the
        next ones in increasing sliding.
    describe : str
        The tolerances, for the refusal.
    budget : Budget or None
        When the search stops (None: it runs to the end).
    node_clear : callable or None
        ``node -> bool``, False where no rest pose is clear of the objects (such pairs are skipped).
    keep_penalised : bool
        Stopped (by the budget or the sliding order's own time limit) with no safe pair, return the
        first pair whose ``reach`` failed with a ``result`` (the least-sliding one seen that reaches its
        targets over penalised edges) and that result, the report saying ``collision_free`` false.

    Returns
    -------
    SlidingChoice, result, ToleranceSearch

    Raises
    ------
    UnreachableError
        No qualifying pair has a safe motion; :class:`SearchStopped` when none was found within the
        budget or the sliding order's own time limit (and none is kept).
    """
    t0 = time.perf_counter()
    walk = _SlidingWalk(reach, node_clear, keep_penalised)
    found = walk.run(choice, budget, t0)
    def report(nxt, exhaustive: bool, **kept) -> ToleranceSearch:
        return ToleranceSearch(blocked_nodes=tuple(choice.nodes), blocked_reason=reason, nodes=tuple(nxt.nodes),
                               pairs_checked=walk.checked, exhaustive=exhaustive, time_s=time.perf_counter() - t0,
                               limits=None if budget is None else budget.to_dict(), sliding_cost_m=nxt.cost,
                               blocked_sliding_cost_m=choice.cost, **kept)

    if found is not None:
        nxt, result = found
        return nxt, result, report(nxt, walk.exhaustive and walk.by is None)
    exhaustive = walk.by is None and walk.exhaustive and getattr(choice.following, "exhaustive", True)  # the order's time limit
    if not exhaustive and walk.fallback is not None:
        nxt, result = walk.fallback
        return nxt, result, report(nxt, False, stopped_by=walk.by or "time", collision_free=False)
    fail = (f"no target pair in the regions has a safe motion within the tolerances ({describe}){{how}}; "
            f"best blocked pair ({choice.nodes[0]}, {choice.nodes[1]}): {reason}")
    if exhaustive:
        raise UnreachableError(fail.format(how=""))
    limit = "its time limit" if walk.by is None else budget.describe(walk.by)
    raise SearchStopped(fail.format(how=f" among the {walk.checked} least-sliding (the search stopped at {limit}: "
                                        "not exhaustive)"), walk.checked, time.perf_counter() - t0, walk.by or "time")


class _SlidingWalk:
    """The walk of :func:`tolerance_search` over the following pairs: pairs checked, whether the
    order stayed exhaustive, the limit that stopped it (``by``) and the first penalised result seen."""

    def __init__(self, reach, node_clear, keep_penalised: bool):
        self.reach, self.node_clear, self.keep_penalised = reach, node_clear, keep_penalised
        self.clear: dict[int, bool] = {}
        self.checked, self.exhaustive, self.by, self.fallback = 1, True, None, None

    def ok(self, n: int) -> bool:
        if self.node_clear is None:
            return True
        if n not in self.clear:
            self.clear[n] = bool(self.node_clear(n))
        return self.clear[n]

    def run(self, choice, budget: Budget | None, t0: float):
        """The first following pair with a safe motion and its result, or None."""
        self.exhaustive = choice.exhaustive
        for nxt in choice.following or ():
            self.exhaustive = self.exhaustive and nxt.exhaustive
            if not (self.ok(nxt.nodes[0]) and self.ok(nxt.nodes[1])):
                continue
            if budget is not None and (by := budget.stopped(t0, self.checked)) is not None:
                self.by = by
                return None
            self.checked += 1
            try:
                return nxt, self.reach(nxt.nodes)
            except UnreachableError as exc:
                if self.keep_penalised and self.fallback is None and getattr(exc, "result", None) is not None:
                    self.fallback = (nxt, exc.result)
        return None
