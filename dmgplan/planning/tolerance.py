"""Slide only as much as needed: the target pair within balance tolerances that needs the least sliding.

The paper always slides to the optimum of Problem 1. A robot's limits leave room: any pair whose
torque error is at most ``T`` (and force error at most ``F``, and both arms within their limits) is
good enough. Among those, :func:`least_sliding_pair` takes the pair whose ordered in-hand paths
(WB Algorithm 1, obstacles included) cost least (docs/theory.md#least-sliding-within-tolerances).

Efficiently and exactly, best first with an admissible bound: Algorithm 1 moves one gripper while
the other stands at its start, then the other. Shortest-path distances from each start node with
the other gripper standing at its start (``d1s``, ``d2s``) and without it (``d1``, ``d2``; objects
attached in both, :meth:`dmgplan.dmg.search.PathSearch.shortest_path_tree`) give each pair a lower bound of
its Algorithm 1 cost, the least over the two orders and the assignments the regions allow of
``d1s[t1] + d2[t2]`` (gripper 1 first) and ``d2s[t2] + d1[t1]`` (gripper 2 first): the second
mover's body only raises costs. A pair whose cheap bound comes first is refined (:class:`_Legs`:
each alternative's two legs read off shortest-path trees with the other gripper's body where
Algorithm 1 meets it, which is Algorithm 1's least cost over the alternatives), and only a pair
whose refined bound comes first is checked with Algorithm 1 itself; a pair is chosen once its cost
is no higher than every other pair's key, which proves the choice least-sliding.
There is no fixed budget; an optional time limit stops the search and the choice then says
``exhaustive: false``. Pairs closer than ``d_min`` (when the separation penalty is on) are not
candidates, as Problem 1 penalises them. The choice carries the next qualifying pairs in increasing
sliding, proven the same way and checked only when asked for (when the least-sliding pair has no
safe motion, :func:`dmgplan.planning.tolerance_motion.tolerance_search`).
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmgplan.balance.cost import pair_chunks
from dmgplan.balance.robust import DEFAULT_LEVEL, pair_moments
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.mechanics.wrench import pair_distances2, pair_geometry
from dmgplan.planning.ordering import find_in_hand_paths


@dataclass(frozen=True)
class Tolerances:
    """Balance tolerances of a target pair.

    Attributes
    ----------
    torque : float or None
        Largest torque error ``|tau_e|`` (N m, WB eq. 9); with a COM covariance, of its 95 % bound.
    force : float or None
        Largest force error ``|f_e|`` (N); with a COM covariance, of its 95 % bound.
    """

    torque: float | None = None
    force: float | None = None

    def __post_init__(self):
        if self.torque is None and self.force is None:
            raise InputError("give a torque tolerance, a force tolerance or both")
        for name, v in (("torque", self.torque), ("force", self.force)):
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise InputError(f"the {name} tolerance must be a finite number >= 0, got {v}")

    def to_dict(self) -> dict[str, Any]:
        return {"torque_Nm": self.torque, "force_N": self.force}

    def describe(self) -> str:
        """``torque <= T N m, force <= F N`` (the given ones)."""
        parts = [f"{n} <= {v:g} {u}" for n, v, u in (("torque", self.torque, "N m"), ("force", self.force, "N")) if v is not None]
        return ", ".join(parts)


@dataclass
class PairErrors:
    """Balance errors and limit checks of all candidate pairs, each shape (n1, n2).

    ``torque``/``force`` are the errors at the COM, or their ``level`` bounds under a covariance;
    ``arm_ok`` is True where both arms are within their payload and torque limits at the COM mean.
    """

    torque: np.ndarray
    force: np.ndarray
    arm_ok: np.ndarray


def pair_errors(P1, P2, p_com, f_com, limits, cov=None, level: float = DEFAULT_LEVEL) -> PairErrors:
    """Torque and force errors (or their bounds) and the arms' limit check of all pairs (WB eq. 2, 9).

    Parameters
    ----------
    P1 : array_like, shape (n1, 3)
    P2 : array_like, shape (n2, 3)
        Grasp points (m).
    p_com, f_com : array_like, shape (3,)
        COM (mean) (m) and force at the COM (N).
    limits : Limits
        Per-arm payload force (N) and torque (N m).
    cov : array_like or None
        COM covariance (m^2): the errors are then the ``level`` bounds.
    """
    m = pair_moments(P1, P2, p_com, np.zeros((3, 3)) if cov is None else cov, f_com, level)
    at_mean = m if cov is None else pair_moments(P1, P2, p_com, np.zeros((3, 3)), f_com, level)
    W = float(np.linalg.norm(f_com))
    r1p = pair_geometry(P1, P2, np.asarray(p_com, float)).r1p
    with np.errstate(invalid="ignore"):
        ok = (np.abs(1.0 - r1p) * W <= limits.force) & (np.abs(r1p) * W <= limits.force) \
            & (at_mean.torque_rms <= limits.torque)
    return PairErrors(m.torque_bound, m.force_bound, ok)


def within(e: PairErrors, tol: Tolerances) -> np.ndarray:
    """Pairs within the arms' limits and the tolerances, shape (n1, n2) of bool."""
    ok = e.arm_ok.copy()
    if tol.torque is not None:
        ok &= e.torque <= tol.torque
    if tol.force is not None:
        ok &= e.force <= tol.force
    return ok


@dataclass
class SlidingChoice:
    """The target pair within tolerances that needs the least sliding.

    Attributes
    ----------
    nodes : (int, int)
        Target nodes of grippers 1 and 2 (equal to the starts when ``zero_sliding``).
    zero_sliding : bool
        The start grasps already satisfy the tolerances.
    cost : float
        Algorithm 1's total path cost (m, penalties included) of the chosen pair.
    torque_error_Nm, force_error_N : float
        Its errors (or bounds, with a covariance).
    pairs_within : int or None
        Reachable candidate pairs that satisfy the tolerances and the limits.
    checked : int
        Pairs checked with Algorithm 1.
    exhaustive : bool
        The bound proves the choice least-sliding (False when the time limit stopped the search).
    following : Following or None
        The next qualifying pairs Algorithm 1 reaches, in increasing sliding (proven the same way),
        checked only when asked for (:func:`dmgplan.planning.tolerance_motion.tolerance_search`); its
        ``exhaustive`` says whether the time limit stopped them.
    """

    nodes: tuple[int, int]
    zero_sliding: bool
    cost: float
    torque_error_Nm: float
    force_error_N: float
    pairs_within: int | None
    checked: int
    exhaustive: bool
    applies_to: str = "error at the COM"
    extra: dict = field(default_factory=dict)
    following: Iterator | None = field(default=None, repr=False, compare=False)
    """The next qualifying pairs (SlidingChoice), in increasing sliding, lazily (None: none kept)."""

    def to_dict(self, tol: Tolerances) -> dict[str, Any]:
        return {"tolerances": tol.to_dict(), "applies_to": self.applies_to, "nodes": list(self.nodes),
                "zero_sliding": self.zero_sliding, "sliding_cost_m": self.cost,
                "torque_error_Nm": self.torque_error_Nm, "force_error_N": self.force_error_N,
                "pairs_within": self.pairs_within, "pairs_checked": self.checked, "exhaustive": self.exhaustive}


def start_distances(search, starts: dict[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Shortest-path costs (m, shape (N,)) from each start node under the costs of a
    :class:`~dmgplan.dmg.search.PathSearch`."""
    return search.shortest_path_tree(starts[1])[0], search.shortest_path_tree(starts[2])[0]


def _distances_past(obstacles, starts: dict[int, int], angle) -> tuple[np.ndarray, np.ndarray]:
    """Shortest-path costs from each start with the other gripper standing at its start (its body
    attached as an obstacle, as Algorithm 1's first mover sees it)."""
    out = []
    for g in (1, 2):
        o = 3 - g
        body = obstacles.gripper_obstacle(starts[o], angle(starts[o]), f"gripper {o} at node {starts[o]}")
        h = obstacles.add(body)
        try:
            out.append(obstacles.search.shortest_path_tree(starts[g])[0])
        finally:
            obstacles.remove(h)
    return out[0], out[1]


def _bound(a, b, d, in_region):
    """Admissible lower bound (m) of Algorithm 1's cost of pairs (a, b) (rows a (k,), columns b (m,)).

    ``d = (d1, d2, d1s, d2s)``; ``in_region = (in1, in2)`` (bool per node) rules out the assignments
    that put a target outside its gripper's region.
    """
    d1, d2, d1s, d2s = d
    in1, in2 = in_region
    given = np.minimum(d1s[a][:, None] + d2[b][None, :], d2s[b][None, :] + d1[a][:, None])
    swapped = np.minimum(d1s[b][None, :] + d2[a][:, None], d2s[a][:, None] + d1[b][None, :])
    ok = in1[b][None, :] & in2[a][:, None]
    return np.minimum(given, np.where(ok, swapped, np.inf))


def _candidates_within(problem, tol: Tolerances, limits, cov, level, d, in_region):
    """Pairs within tolerances and apart by ``d_min`` (node ids, lower bounds, errors) and the best
    reachable errors."""
    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    P1, P2 = gp[c1], gp[c2]
    w = problem.weights
    d_min2 = w.d_min ** 2 if w.gamma else 0.0
    rows, cols, lbs, te, fe = [], [], [], [], []
    best_t = best_f = math.inf
    for sl in pair_chunks(len(c1), len(c2)):
        e = pair_errors(P1[sl], P2, problem.p_com, problem.f_com, limits, cov, level)
        a, b = c1[sl], c2
        lb = _bound(a, b, d, in_region)
        reach = np.isfinite(lb) & e.arm_ok & (a[:, None] != b[None, :]) & (pair_distances2(P1[sl], P2) >= d_min2)
        if reach.any():
            best_t = min(best_t, float(e.torque[reach].min()))
            best_f = min(best_f, float(e.force[reach].min()))
        ii, jj = np.nonzero(within(e, tol) & reach)
        rows.append(a[ii])
        cols.append(b[jj])
        lbs.append(lb[ii, jj])
        te.append(e.torque[ii, jj])
        fe.append(e.force[ii, jj])
    cat = np.concatenate
    return cat(rows), cat(cols), cat(lbs), cat(te), cat(fe), (best_t, best_f)


def least_sliding_pair(problem, finder, angle: Callable[[int], float], tol: Tolerances, limits, cov=None,
                       level: float = DEFAULT_LEVEL, time_limit: float | None = None) -> SlidingChoice:
    """Among target pairs within ``tol`` and the arms' limits, the one Algorithm 1 slides least to.

    Parameters
    ----------
    problem : BalanceProblem
        Candidates, starts, COM (mean) and ``f_com``.
    finder : PathFinder
        Algorithm 1's path search, with the objects on the tray attached to its obstacle set.
    angle : callable
        ``node -> angle`` (rad) of a gripper standing at a node.
    tol : Tolerances
    limits : Limits
    cov : array_like or None
        COM covariance (m^2): the tolerances then apply to the ``level`` bounds.
    time_limit : float or None
        Seconds after which the search takes the best pair found so far (``exhaustive: false``);
        None: it runs until the bound proves the choice.

    Raises
    ------
    InfeasibleError
        No reachable pair within the tolerances; the message gives the best reachable errors.
    """
    s = dict(problem.start)
    applies = "error at the COM" if cov is None else f"{level:.0%} bound under the COM covariance"
    gp = problem.dmg.grasp_points
    e0 = pair_errors(gp[[s[1]]], gp[[s[2]]], problem.p_com, problem.f_com, limits, cov, level)
    if within(e0, tol)[0, 0]:
        return SlidingChoice((s[1], s[2]), True, 0.0, float(e0.torque[0, 0]), float(e0.force[0, 0]), None, 0, True, applies)
    t0 = time.perf_counter()
    d1, d2 = start_distances(finder.obstacles.search, s)
    d1s, d2s = _distances_past(finder.obstacles, s, angle)
    xy = gp[:, :2]
    in_region = (problem.regions[1].contains(xy), problem.regions[2].contains(xy))
    a, b, lb, te, fe, (bt, bf) = _candidates_within(problem, tol, limits, cov, level, (d1, d2, d1s, d2s), in_region)
    if len(a) == 0:
        unit = "" if cov is None else f" ({applies})"
        sep = f", {problem.weights.d_min:g} m apart" if problem.weights.gamma else ""
        raise InfeasibleError(
            f"no reachable target pair within the tolerances ({tol.describe()}) and the "
            f"arms' limits{sep}; the best reachable torque error is {bt:.4g} N m and force error {bf:.4g} N{unit}")
    stats = {"checked": 0, "exhaustive": True}
    deadline = None if time_limit is None else t0 + time_limit
    ranked = _by_sliding(problem, finder, angle, (a, b, lb, te), deadline, stats, (d1, d2, d1s, d2s), in_region)
    first = next(ranked, None)
    if first is None:
        if stats["exhaustive"]:
            raise InfeasibleError(f"none of the {len(a)} target pairs within the tolerances is reachable by Algorithm 1 "
                                  "(the other gripper blocks every path)")
        raise InfeasibleError(f"no target pair within the tolerances was found reachable by Algorithm 1 before the "
                              f"search's {time_limit:g} s time limit ({stats['checked']} of {len(a)} checked with it: "
                              "not exhaustive); allow more time")

    def choice(item) -> SlidingChoice:
        c, k = item
        return SlidingChoice((int(a[k]), int(b[k])), False, float(c), float(te[k]), float(fe[k]), len(a),
                             stats["checked"], stats["exhaustive"], applies)

    out = choice(first)
    return dataclasses.replace(out, following=Following((choice(x) for x in ranked), stats))


class Following:
    """The next qualifying pairs (:class:`SlidingChoice`) in increasing sliding, lazily; ``exhaustive``
    turns False once the time limit has stopped the search (even when no pair follows any more)."""

    def __init__(self, items: Iterator, stats: dict):
        self._items, self._stats = items, stats

    def __iter__(self):
        return self

    def __next__(self) -> SlidingChoice:
        return next(self._items)

    @property
    def exhaustive(self) -> bool:
        """False when the time limit stopped the search before it was proven."""
        return bool(self._stats["exhaustive"])


class _Legs:
    """Algorithm 1's cost of one gripper's move with the other standing still, from shortest-path
    trees: the lower bounds the search refines.

    Algorithm 1 (:func:`dmgplan.planning.ordering.paths`) takes a mover's shortest path on the
    objects' costs, and only when it hits the other gripper's body replans with that body attached.
    :meth:`cost` does the same on whole trees: the path read off the mover's tree, its edges checked
    against the body (memoised per edge), and the tree with the body attached built once per mover
    and node the other stands at.
    """

    def __init__(self, finder, starts: dict[int, int], angle):
        self.finder, self.obs, self.starts, self.angle = finder, finder.obstacles, starts, angle
        self._edges: dict[tuple[int, int], np.ndarray | None] = {}
        self._past: dict[tuple[int, int], np.ndarray] = {}

    def _free_edges(self, mover: int, goal: int):
        key = (mover, goal)
        if key not in self._edges:
            s = self.starts[mover]
            dist, pred = self.finder.tree(s)
            if not np.isfinite(dist[goal]):
                self._edges[key] = None
            else:
                nodes = self.obs.search.tree_path(s, goal, dist, pred)[0]
                self._edges[key] = self.obs.dmg.path_edges(nodes)
        return self._edges[key]

    def _tree_past(self, mover: int, other_at: int) -> np.ndarray:
        key = (mover, other_at)
        if key not in self._past:
            body = self.obs.gripper_obstacle(other_at, self.angle(other_at), f"gripper {3 - mover} at node {other_at}")
            h = self.obs.add(body)
            try:
                self._past[key] = self.obs.search.shortest_path_tree(self.starts[mover])[0]
            finally:
                self.obs.remove(h)
        return self._past[key]

    def cost(self, mover: int, goal: int, other_at: int) -> float:
        """Cost (m) of ``mover``'s path from its start to ``goal`` with the other gripper at ``other_at``."""
        s = self.starts[mover]
        if goal == s:
            return 0.0
        edges = self._free_edges(mover, goal)
        if edges is None:
            return math.inf
        body = self.obs.gripper_obstacle(other_at, self.angle(other_at), f"gripper {3 - mover} at node {other_at}")
        if len(self.obs.hits_among(body, edges)) == 0:
            return float(self.finder.tree(s)[0][goal])
        return float(self._tree_past(mover, other_at)[goal])


def _refined(legs: _Legs, n1: int, n2: int, d, swap_ok: bool) -> float:
    """Algorithm 1's cost of the pair (n1, n2) (m) from the legs, alternatives in the order of their
    cheap bounds and only while one can still undercut the best refined so far."""
    d1, d2, d1s, d2s = d
    s = legs.starts
    alts = [(d1s[n1] + d2[n2], (1, n1), (2, n2)), (d2s[n2] + d1[n1], (2, n2), (1, n1))]
    if swap_ok:
        alts += [(d1s[n2] + d2[n1], (1, n2), (2, n1)), (d2s[n1] + d1[n2], (2, n1), (1, n2))]
    best = math.inf
    for lb, (g, t), (h, u) in sorted(alts, key=lambda x: x[0]):
        if not lb < best:
            break
        first = legs.cost(g, t, s[h])
        if math.isfinite(first):
            best = min(best, first + legs.cost(h, u, t))
    return best


def _by_sliding(problem, finder, angle, cands, deadline: float | None, stats: dict, d, in_region):
    """``(cost, k)`` of the candidates Algorithm 1 reaches, in increasing cost, lazily.

    Best first over three stages of a pair's key: its cheap bound (from the four distance arrays
    ``d``), its refined bound (:func:`_refined`, each alternative's legs from trees, less 1e-9 m for
    rounding) and Algorithm 1's cost itself (:func:`find_in_hand_paths`). A pair is yielded once its
    cost is the least key left, which proves that no other pair is cheaper (near-ties within
    1e-12 m go to the pair first in the order of the cheap bounds, then the errors). ``stats``
    counts Algorithm 1's checks; when ``time.perf_counter()`` passes ``deadline`` (None: never), the
    search stops, ``stats["exhaustive"]`` turns False and the pairs checked follow in cost order.
    """
    a, b, lb, te = cands
    s = dict(problem.start)
    legs = _Legs(finder, s, angle)
    rank = np.empty(len(a), int)
    rank[np.lexsort((te, lb))] = np.arange(len(a))
    heap = [(float(lb[k]), int(rank[k]), 0, int(k)) for k in range(len(a))]
    heapq.heapify(heap)
    swap = in_region[0][b] & in_region[1][a]

    def advance(item) -> None:
        key, r, stage, k = item
        if stage == 0:
            n1, n2 = int(a[k]), int(b[k])
            ref = _refined(legs, n1, n2, d, bool(swap[k]))
            if math.isfinite(ref):
                heapq.heappush(heap, (max(ref - 1e-9, key), r, 1, k))
            return
        stats["checked"] += 1
        n1, n2 = int(a[k]), int(b[k])
        angles = {(g, n): angle(n) for g in (1, 2) for n in (s[1], s[2], n1, n2)}
        alt, _ = find_in_hand_paths(finder, s, (n1, n2), angles, "cost", problem.regions)
        if alt.feasible:
            heapq.heappush(heap, (float(alt.total_cost), r, 2, k))

    while heap:
        if deadline is not None and time.perf_counter() > deadline:
            stats["exhaustive"] = False
            break
        if heap[0][2] < 2:
            advance(heapq.heappop(heap))
            continue
        c = heap[0][0]
        near = []
        while heap and heap[0][0] <= c + 1e-12:
            near.append(heapq.heappop(heap))
        open_ = [x for x in near if x[2] < 2]
        for x in near:
            if x[2] == 2:
                heapq.heappush(heap, x)
        if open_:
            for x in open_:
                advance(x)
            continue
        done = min(near, key=lambda x: x[1])
        heap.remove(done)
        heapq.heapify(heap)
        yield done[0], done[3]
    finals = sorted((x for x in heap if x[2] == 2), key=lambda x: (x[0], x[1]))
    for x in finals:
        yield x[0], x[3]
