"""Searching the pruned product graph: goals, the exact heuristic, lazy A*, and SARSA's neighbourhood.

The goal is a balanced pair: ``J <= J* + tolerance * (alpha + beta)``, with ``J*`` the discrete
optimum of Problem 1 (WB eq. 10, the ``grid`` solver) on the same problem, either assignment of the
grippers; or exactly the targets the ``balance`` command picks.

The graph is searched exactly by :func:`lazy_astar`: A* with an admissible, consistent heuristic
(the cost without limits, ``min over goal pairs (a, b) of d(n1, a) + d(n2, b)`` with single-gripper
shortest-path distances), or Dijkstra, expanded lazily (the full product of a 5 mm DMG has 1.5
million states). The same pruned MDP is a :class:`dmgplan.control.mdp.FiniteMDP`, on which
:func:`dmgplan.control.learning.shortest_path` gives the same costs and SARSA(lambda), restricted to
a neighbourhood of the start and goal, is offered as an approximate alternative.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from dmgplan.balance.cost import cost, pair_chunks
from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.solvers import solve
from dmgplan.balance.tiebreak import TieSlack, least_sliding_within_slack
from dmgplan.control.learning import QTable, Rollout
from dmgplan.control.mdp import FiniteMDP, Outcome
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.gait.options import DEFAULT_TOLERANCE, GOALS
from dmgplan.gait.space import GaitSpace, Release, Released, Slide

HEURISTIC = "min over goal pairs (a, b) of d(n1, a) + d(n2, b): the exact cost without limits and collisions"


def lazy_astar(space: GaitSpace, rule, start: tuple[int, int], goals: frozenset, heuristic=None,
               max_expansions: int | None = None) -> tuple[list, list, float] | None:
    """Cheapest gait from ``start`` to a pair of ``goals`` on the pruned product graph (A*, or Dijkstra
    without ``heuristic``), expanded lazily, with lazy collision checks.

    Expanding a state enumerates its slides and keeps those the pruning rule ``rule(state, action)``
    keeps (limits along the edge: cheap, vectorised). The collision check (FCL) of a slide waits until
    the state it leads to is popped: only then is the edge checked, and a colliding entry is dropped
    (the state stays open for other parents). Every state is thus closed by its cheapest
    collision-free, limit-keeping path; with a consistent heuristic the first goal popped is optimal
    (lazy A*, as in Cohen, Phillips and Likhachev 2014). Ties in ``f`` go to the larger ``g``.

    Parameters
    ----------
    space : GaitSpace
        Counts expansions and pruned actions.
    rule : callable
        ``(state, action) -> bool``, e.g. :func:`closure_pruning_rule` over :meth:`GaitSpace.held`
        and :meth:`GaitSpace.maintained`.
    start : (int, int)
    goals : frozenset of (int, int)
    heuristic : callable, optional
        Consistent lower bound ``state -> float`` (m) of the remaining cost.
    max_expansions : int, optional

    Returns
    -------
    (states, slides, cost) or None
        None when the frontier is exhausted (no safe gait).

    Raises
    ------
    InfeasibleError
        The expansion budget ran out.
    """
    h = heuristic or (lambda s: 0.0)
    tie = itertools.count()
    heap = [(h(start), -0.0, next(tie), 0.0, start, None, None)]
    closed: dict = {}
    known = {start: 0.0}  # best g reached through an edge already known to be collision-free
    pruned = space.pruned
    while heap:
        _, _, _, g, s, par, act = heapq.heappop(heap)
        if s in closed:
            continue
        if act is not None and space.collides(par, act):
            pruned["collision"] += 1
            continue
        closed[s] = (par, act)
        if s in goals:
            states, actions = [s], []
            while closed[states[-1]][0] is not None:
                p, a = closed[states[-1]]
                states.append(p)
                actions.append(a)
            return states[::-1], actions[::-1], g
        space.expanded += 1
        if max_expansions is not None and space.expanded > max_expansions:
            raise InfeasibleError(f"no gait found within {max_expansions} expanded states (the search budget); "
                                  "raise the budget", param="max_expansions")
        for a in space.slides(1, s[0]) + space.slides(2, s[1]):
            if not rule(s, a):
                for r in space.prune_reasons(s, a):
                    pruned[r] += 1
                continue
            s2 = (a.v, s[1]) if a.gripper == 1 else (s[0], a.v)
            if s2 in closed:
                continue
            g2 = g + a.cost
            if g2 >= known.get(s2, math.inf):
                continue
            if space.hit_known(s, a) is False:
                known[s2] = g2
            heapq.heappush(heap, (g2 + h(s2), -g2, next(tie), g2, s2, s, a))
        for a in (Release(1), Release(2)):
            if not rule(s, a):
                pruned["release"] += 1
            # a kept release ends in a terminal, non-goal state (regrasping is not modelled): no entry
    return None


class NeighbourhoodMDP(FiniteMDP):
    """The pruned MDP restricted to node sets, with potential-based shaping (for SARSA).

    Reward of a slide: ``-cost + h(s) - h(s')`` with the A* heuristic ``h`` as the potential
    (Ng, Harada and Russell 1999: the optimal policies are unchanged when ``gamma = 1``).
    """

    def __init__(self, pruned, allowed1: np.ndarray, allowed2: np.ndarray, h):
        self.pruned = pruned
        self.allowed = (allowed1, allowed2)
        self.h = h
        self._acts: dict = {}

    def initial_state(self):
        return self.pruned.initial_state()

    def actions(self, state):
        got = self._acts.get(state)
        if got is None:
            got = tuple(a for a in self.pruned.actions(state)
                        if isinstance(a, Release) or self.allowed[a.gripper - 1][a.v])
            self._acts[state] = got
        return got

    def outcomes(self, state, action):
        o = self.pruned.outcomes(state, action)[0]
        if isinstance(action, Release):
            return (Outcome(o.state, -1.0),)  # a dead end, worse than any gait
        return (Outcome(o.state, o.reward + self.h(state) - self.h(o.state)),)

    def is_terminal(self, state):
        return self.pruned.is_terminal(state)

    def is_goal(self, state):
        return self.pruned.is_goal(state)


# --------------------------------------------------------------------------------------------------
# goals and heuristic
# --------------------------------------------------------------------------------------------------
def cost_matrix(dmg: DMG, costs: np.ndarray):
    """The symmetric sparse matrix (N, N) of the edge costs (m; blocked edges left out, zero costs
    raised to 1e-300)."""
    from scipy.sparse import csr_matrix

    ok = np.isfinite(costs)
    u, v = dmg.edges[ok, 0], dmg.edges[ok, 1]
    c = np.maximum(costs[ok], 1e-300)
    n = dmg.n_nodes
    return csr_matrix((np.r_[c, c], (np.r_[u, v], np.r_[v, u])), shape=(n, n))


@dataclass
class GaitGoal:
    """The goal set of a gait.

    Attributes
    ----------
    kind : str
        ``balanced`` or ``targets``.
    pairs : frozenset of (int, int)
        Goal node pairs (gripper 1's node, gripper 2's node).
    J_optimum : float
        ``J*`` of Problem 1 over the candidate pairs (``grid`` solver).
    J_max : float
        Largest ``J`` of a goal pair allowed.
    tolerance : float
    targets : tuple of int or None
        The balance plan's targets (``goal="targets"``).
    solver : dict
        What found ``J*`` (and the targets).
    """

    kind: str
    pairs: frozenset
    J_optimum: float
    J_max: float
    tolerance: float
    targets: tuple | None
    solver: dict


def goal_pairs(problem: BalanceProblem, kind: str = "balanced", tolerance: float = DEFAULT_TOLERANCE,
               target_solver: str = "grid", tie_tol: TieSlack | None = TieSlack(), tolerances=None) -> GaitGoal:
    """The balanced node pairs a gait may end in (docs/theory.md#tray-gaits: "ending in a balanced grasp").

    ``balanced``: every pair of candidates (:attr:`BalanceProblem.candidates`) with
    ``J <= J* + tolerance * (alpha + beta)``, where ``J*`` is the ``grid`` optimum of Problem 1
    (WB eq. 10) -- in either assignment of the grippers (``J`` is symmetric; Algorithm 1 may swap the
    targets), provided each node lies in its gripper's component. ``targets``: the pair ``balance``
    picks (``target_solver`` then :func:`dmgplan.balance.tiebreak.least_sliding_within_slack`), in either assignment.
    With ``tolerances`` (:class:`dmgplan.planning.tolerance.Tolerances`) the goal is every pair whose torque
    error ``|tau_e|`` and force error ``|f_e|`` at the COM are within them (WB eq. 9), whatever ``kind``
    says (kind ``tolerance``); the arms' limits are applied by the gait planner.

    Raises
    ------
    InfeasibleError
        No pair qualifies (e.g. the optimum is infinite).
    """
    if kind not in GOALS:
        raise InputError(f"goal must be one of {', '.join(GOALS)}, got {kind!r}")
    dmg = problem.dmg
    comp = dmg.component
    c1s, c2s = comp[problem.start[1]], comp[problem.start[2]]
    w = problem.weights
    res = solve(problem, "grid")
    j_star = float(res.J)
    if not math.isfinite(j_star):
        raise InfeasibleError("Problem 1 has no finite optimum over the candidate pairs (every pair coincides?)")
    info = {"optimum": res.to_dict()}
    targets = None
    if tolerances is not None:
        kind, straight, j_max = "tolerance", *_tolerance_pairs(problem, tolerances)
        info["tolerances"] = tolerances.to_dict()
    elif kind == "targets":
        tr = solve(problem, target_solver)
        t1, t2 = tr.node1, tr.node2
        info["targets"] = {"solver": target_solver, "nodes": [t1, t2], "J": float(tr.J)}
        if tie_tol is not None and math.isfinite(tr.J):
            kept = least_sliding_within_slack(problem, (t1, t2), tie_tol)
            (t1, t2), jt = kept.nodes, kept.J
            info["targets"].update({"tie_break": tie_tol.to_dict(), "nodes": [t1, t2], "J": jt})
        targets = (int(t1), int(t2))
        straight = [targets]
        j_max = float(cost(dmg.grasp_points[t1], dmg.grasp_points[t2], problem.p_com, w, problem.f_com))
    else:
        j_max = j_star + tolerance * (w.alpha + w.beta)
        c1, c2 = problem.candidates[1], problem.candidates[2]
        gp = dmg.grasp_points
        straight = []
        for sl in pair_chunks(len(c1), len(c2)):
            J = cost(gp[c1[sl]][:, None, :], gp[c2][None, :, :], problem.p_com, w, problem.f_com)
            ii, jj = np.nonzero(J <= j_max)
            straight.extend(zip(c1[sl.start + ii].tolist(), c2[jj].tolist()))
    # swapped: gripper 1 takes gripper 2's node and vice versa, only where each node lies in the
    # region of the gripper that takes it (a gripper never leaves its own region)
    gpts = dmg.grasp_points
    in1 = problem.regions[1].contains(gpts[:, :2])
    in2 = problem.regions[2].contains(gpts[:, :2])
    swapped = [(b, a) for a, b in straight if comp[b] == c1s and comp[a] == c2s and a != b and in1[b] and in2[a]]
    if swapped:
        # J is symmetric in the two grasps only with the continuous penalty: a swapped pair is a goal
        # when its own J is within the bound
        sw = np.asarray(swapped, dtype=int)
        js = cost(gpts[sw[:, 0]], gpts[sw[:, 1]], problem.p_com, w, problem.f_com)
        swapped = [pair for pair, j in zip(swapped, js.tolist()) if j <= j_max]
    straight = [(a, b) for a, b in straight if comp[a] == c1s and comp[b] == c2s and a != b]
    pairs = frozenset(straight) | frozenset(swapped)
    if not pairs:
        raise InfeasibleError(f"no goal pair: no node pair within J <= {j_max:.4g} lies in the grippers' components")
    return GaitGoal(kind, pairs, j_star, j_max, float(tolerance), targets, info)


def _tolerance_pairs(problem: BalanceProblem, tolerances) -> tuple[list[tuple[int, int]], float]:
    """Candidate pairs within balance tolerances at the COM, and the largest ``J`` among them."""
    from dmgplan.model.gripper import Limits
    from dmgplan.planning.tolerance import pair_errors, within

    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    free = Limits(math.inf, math.inf)
    out, j_max = [], -math.inf
    for sl in pair_chunks(len(c1), len(c2)):
        e = pair_errors(gp[c1[sl]], gp[c2], problem.p_com, problem.f_com, free)
        ii, jj = np.nonzero(within(e, tolerances))
        out.extend(zip(c1[sl.start + ii].tolist(), c2[jj].tolist()))
        if len(ii):
            J = cost(gp[c1[sl.start + ii]], gp[c2[jj]], problem.p_com, problem.weights, problem.f_com)
            j_max = max(j_max, float(np.max(J)))
    return out, j_max


def goal_heuristic(dmg: DMG, goal: GaitGoal, costs: np.ndarray):
    """Admissible, consistent A* heuristic over node pairs (m): the exact cost without limits.

    ``h(n1, n2) = min over goal pairs (a, b) of d(n1, a) + d(n2, b)``, with ``d`` the single-gripper
    shortest-path distance under the edge ``costs`` (:func:`scipy.sparse.csgraph.dijkstra` from the
    goal nodes). Without the limits and collisions, the product graph's distance from ``(n1, n2)`` to
    ``(a, b)`` is exactly ``d(n1, a) + d(n2, b)``; pruning only removes actions, so ``h`` never
    overestimates. Each term changes by at most an edge's cost along that edge, so ``h`` (a minimum of
    such terms) is consistent. Evaluated as ``min_a (D1[n1, a] + E[n2, a])`` with
    ``E[n2, a] = min over b paired with a of d(n2, b)``: two arrays of shape (N, |A|).

    Returns
    -------
    h : callable
        ``state -> float`` (0 for terminal :class:`Released` states).
    to_goal : (ndarray (N,), ndarray (N,))
        Each gripper's distance (m) to its nearest goal node, ``d(., A)`` and ``d(., B)``.
    """
    from scipy.sparse.csgraph import dijkstra

    csr = cost_matrix(dmg, costs)
    A = sorted({a for a, _ in goal.pairs})
    B = sorted({b for _, b in goal.pairs})
    DA = np.atleast_2d(dijkstra(csr, directed=False, indices=A))  # (|A|, N)
    DB = np.atleast_2d(dijkstra(csr, directed=False, indices=B))  # (|B|, N)
    col = {b: k for k, b in enumerate(B)}
    partners: dict[int, list[int]] = {}
    for a, b in goal.pairs:
        partners.setdefault(a, []).append(col[b])
    E = np.empty((dmg.n_nodes, len(A)))
    for k, a in enumerate(A):
        E[:, k] = DB[partners[a]].min(axis=0)
    D1 = np.ascontiguousarray(DA.T)

    def h(s):
        if isinstance(s, Released):
            return 0.0
        return float((D1[s[0]] + E[s[1]]).min())

    return h, (DA.min(axis=0), DB.min(axis=0))


# --------------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------------
@dataclass
class GaitSearch:
    """A gait found in the pruned product graph.

    Attributes
    ----------
    states : list of (int, int)
        Node pairs from the start to the goal pair (``len(slides) + 1``).
    slides : list of Slide
    cost : float
        Sum of the slides' costs (m).
    expanded : int
        States expanded (actions enumerated).
    solver : str
    optimal : bool
        True for the exact solvers.
    time_s : float
    info : dict
        Solver details (SARSA: episodes, neighbourhood sizes, ...).
    goal : GaitGoal or None
        The goal searched for: its pairs within the limits.
    """

    states: list
    slides: list
    cost: float
    expanded: int
    solver: str
    optimal: bool
    time_s: float
    info: dict = field(default_factory=dict)
    goal: GaitGoal | None = None

    @property
    def runs(self) -> list[tuple[int, list[int], list[Slide]]]:
        """Maximal runs of consecutive slides of the same gripper: ``(gripper, nodes, slides)``."""
        out: list[tuple[int, list[int], list[Slide]]] = []
        for s in self.slides:
            if out and out[-1][0] == s.gripper:
                out[-1][1].append(s.v)
                out[-1][2].append(s)
            else:
                out.append((s.gripper, [s.u, s.v], [s]))
        return out


def greedy_gait(mdp: FiniteMDP, q: QTable, max_steps: int) -> Rollout:
    """The learned gait: from the start, the slide of largest learned ``Q`` among those leading to a state
    not visited yet (actions never tried come last, whatever their optimistic initial value; ties to
    the first in the MDP's order), until a goal, a dead end or ``max_steps``."""
    s = mdp.initial_state()
    states, actions, rewards, seen = [s], [], [], {s}
    for _ in range(max_steps):
        if mdp.is_goal(s):
            break
        acts = [a for a in mdp.actions(s) if isinstance(a, Slide)]
        nxt = [mdp.outcomes(s, a)[0] for a in acts]
        cand = [(a, o) for a, o in zip(acts, nxt) if o.state not in seen]
        if not cand:
            break
        a, o = max(cand, key=lambda ao: q.table.get((s, ao[0]), -math.inf))  # untried: not learned, last
        s = o.state
        seen.add(s)
        states.append(s)
        actions.append(a)
        rewards.append(float(o.reward))
    return Rollout(tuple(states), tuple(actions), tuple(rewards), mdp.is_goal(s))
