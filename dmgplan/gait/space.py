"""The pruned product graph of tray gaits (MG 5, the pruning rule; docs/theory.md#tray-gaits).

For the tray the resources are ``{1, 2, g}``:

- ``(1,2)`` holds while both grippers grasp and each arm's wrench is within its limits:
  ``|f_i| <= force`` (N) and ``|tau| <= torque`` (N m), with the wrench model of WB eq. 1-9;
- ``(i,g)`` holds when arm ``i`` alone could carry the whole tray: ``|f_com| <= force`` and
  ``|(p_com - p_i) x f_com| <= torque`` (false for the paper's YuMi at 0.6 kg).

A state is the pair ``(node of gripper 1, node of gripper 2)`` of DMG nodes. An action slides one
gripper along one DMG edge while the other holds (:class:`Slide`), or lets go of one gripper
(:class:`Release`). The MG pruning rule (:func:`dmgplan.control.mdp.closure_pruning_rule`) keeps a
slide when it maintains ``(1,2)`` -- both arms within their limits at every interpolated pose along
the edge, not only at its ends -- and a release when the arm left holding satisfies ``(i,g)``.
A slide whose gripper body would hit the other gripper's body (standing at its node, at its rest
angle) is not allowed either; this collision check uses the obstacle machinery
(:meth:`dmgplan.dmg.samples.SlideSamples.edges_hitting`), runs lazily (in the search: on the edge a
state is reached by, when that state is popped) and is cached per (edge, other node).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from dmgplan.control.mdp import FiniteMDP, Outcome, closure_pruning_rule, condition, prune
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.overlay import ObstacleSet
from dmgplan.gait.options import DEFAULT_CHECK_SPACING
from dmgplan.mechanics.wrench import refined_peak, wrench_norms
from dmgplan.model.gripper import Limits

CHECK_RTOL = 1e-4
"""Relative margin of the limit check along an edge (both arms must stay within ``(1 - CHECK_RTOL)``
times their limits), covering the error of the refined peak between samples (third order in the
spacing: about 3e-5 relative at 1 mm with the other gripper 1 cm away, 1e-9 at usual distances)."""

C12 = condition("1", "2")
"""Condition ``(1,2)``: both grippers grasp and both arms are within their limits."""

C1G = condition("1", "g")
"""Condition ``(1,g)``: arm 1 alone could carry the tray."""

C2G = condition("2", "g")
"""Condition ``(2,g)``: arm 2 alone could carry the tray."""

REASONS = ("force_arm1", "force_arm2", "torque", "collision", "release")
"""Why an action was pruned (counted in :attr:`GaitSpace.pruned`)."""


# --------------------------------------------------------------------------------------------------
# actions and states
# --------------------------------------------------------------------------------------------------
class Slide(NamedTuple):
    """Slide one gripper along one DMG edge while the other holds.

    Attributes
    ----------
    gripper : int
        1 or 2.
    edge : int
        Row of :attr:`DMG.edges`.
    u, v : int
        From and to node.
    cost : float
        The edge's current cost (m: length, raised by obstacle penalties).
    """

    gripper: int
    edge: int
    u: int
    v: int
    cost: float


class Release(NamedTuple):
    """Let go with one gripper; the other arm alone carries the tray (kept only under ``(i,g)``)."""

    gripper: int


class Released(NamedTuple):
    """Terminal state after a release: only ``holder`` grasps, at ``node``.

    Regrasping is not modelled (the DMG plans sliding), so this state ends an episode without the goal.
    """

    holder: int
    node: int


# --------------------------------------------------------------------------------------------------
# the pruned product graph
# --------------------------------------------------------------------------------------------------
def _edge_grasp_points(dmg: DMG, spacing: float) -> np.ndarray:
    """Grasp points interpolated along every edge (from ``edges[:, 0]`` to ``edges[:, 1]``).

    The contact point, normal (renormalised) and width are interpolated linearly, with
    :meth:`dmgplan.dmg.graph.DMG.edge_samples`, and the grasp point is ``p - n w / 2``. Every edge gets the
    same number of samples ``K`` (ends included), enough for ``spacing`` on the longest edge.

    Returns
    -------
    ndarray, shape (E, K, 3)
        Grasp points (m).
    """
    u, v = dmg.edges[:, 0], dmg.edges[:, 1]
    d = np.linalg.norm(dmg.positions[v] - dmg.positions[u], axis=1) if dmg.n_edges else np.zeros(0)
    k = max(int(math.ceil((d.max() if len(d) else 0.0) / spacing - 1e-9)), 2) + 1
    s = np.linspace(0.0, 1.0, k)[None, :]
    p, n, w = dmg.edge_samples(np.arange(dmg.n_edges)[:, None], s)
    return p - n * w[..., None] / 2.0


class StandingGripper(NamedTuple):
    """The gripper that holds the tray while the other slides, as the collision check sees it.

    Attributes
    ----------
    angle : callable
        ``node -> angle`` (rad) of a gripper standing at a node.
    body : callable
        ``(node, angle) -> Obstacle``: the gripper's body standing there.
    """

    angle: Callable[[int], float]
    body: Callable[[int, float], object]


class GaitSpace:
    """The tray's grasp MDP over node pairs, its pruning rule and the lazy checks (docs/theory.md#tray-gaits, MG 5).

    Parameters
    ----------
    dmg : DMG
        Only read.
    p_com : array_like, shape (3,)
        COM of tray plus objects (m, tray frame).
    f_com : array_like, shape (3,)
        Force at the COM (N).
    limits : Limits
        Per-arm force (N) and torque (N m) limits.
    obstacles : ObstacleSet
        The objects on the tray: its :attr:`~ObstacleSet.costs` are the slide costs (m; obstacle
        penalties included) and its :attr:`~ObstacleSet.samples` the gripper poses along every
        edge, for the collision check.
    standing : StandingGripper
        The rest angle and the body of a gripper standing at a node.
    check_spacing : float
        Spacing (m) of the limit check along an edge.
    collisions : bool
        Whether slides hitting the other gripper are forbidden.

    Attributes
    ----------
    pruned : dict
        Actions pruned so far, by reason (:data:`REASONS`; a slide exceeding several limits counts
        once for each).
    expanded : int
        States whose actions were enumerated.
    collision_checks : int
        (edge, other node) pairs checked with FCL (the rest came from the cache).
    """

    def __init__(self, dmg: DMG, p_com, f_com, limits: Limits, obstacles: ObstacleSet, standing: StandingGripper,
                 check_spacing: float = DEFAULT_CHECK_SPACING, collisions: bool = True):
        self.dmg = dmg
        self.p_com = np.asarray(p_com, float).reshape(3)
        self.f_com = np.asarray(f_com, float).reshape(3)
        self.weight = float(np.linalg.norm(self.f_com))
        self.limits = limits
        self.samples = obstacles.samples
        self.costs = obstacles.costs
        self.rest_angle = standing.angle
        self._gripper_obstacle = standing.body
        self.check_spacing = float(check_spacing)
        self.collisions = bool(collisions)
        self.gp = dmg.grasp_points
        self.edge_points = _edge_grasp_points(dmg, check_spacing)  # (E, K, 3)
        ok = np.isfinite(self.costs)
        self._incident: list[tuple[np.ndarray, np.ndarray]] = []
        inc: list[list[tuple[int, int]]] = [[] for _ in range(dmg.n_nodes)]
        for e in np.flatnonzero(ok).tolist():
            a, b = int(dmg.edges[e, 0]), int(dmg.edges[e, 1])
            inc[a].append((e, b))
            inc[b].append((e, a))
        for lst in inc:
            arr = np.array(lst, dtype=int).reshape(-1, 2)
            self._incident.append((arr[:, 0], arr[:, 1]))
        self._alone_torque = np.linalg.norm(np.cross(self.p_com - self.gp, self.f_com), axis=1) if dmg.n_nodes else np.zeros(0)
        self._alone_ok = (self.weight <= limits.force) & (self._alone_torque <= limits.torque)
        self._slides: dict[tuple[int, int], tuple[Slide, ...]] = {}
        self._batch: dict[int, tuple] = {}  # gripper -> ((node, other), {edge: reasons}): the last query
        self._hit: dict[tuple[int, int], bool] = {}
        self._held_key = None
        self._held: frozenset = frozenset()
        self._obstacles: dict[int, Any] = {}
        self.pruned = dict.fromkeys(REASONS, 0)
        self.expanded = 0
        self.collision_checks = 0

    # ------------------------------------------------------------------ wrenches at rest
    def wrench(self, state: tuple[int, int]) -> dict[str, float]:
        """Wrenches at a node pair (WB eq. 2, 6): ``force1_N``, ``force2_N`` (|f_i|), ``torque_Nm`` (|tau|)."""
        f1, f2, t = wrench_norms(self.gp[state[0]], self.gp[state[1]], self.p_com, self.f_com)
        return {"force1_N": float(f1), "force2_N": float(f2), "torque_Nm": float(t)}

    def exceeded(self, state: tuple[int, int]) -> list[str]:
        """Reasons (:data:`REASONS` names) why ``(1,2)`` does not hold at a node pair; empty when it holds."""
        w = self.wrench(state)
        lim = self.limits
        out = [f"force_arm{i}" for i in (1, 2) if not w[f"force{i}_N"] <= lim.force]
        if not w["torque_Nm"] <= lim.torque:
            out.append("torque")
        return out

    def alone(self, gripper: int, node: int) -> dict[str, float | bool]:
        """Whether arm ``gripper`` alone could carry the tray from ``node`` (condition ``(i,g)``).

        Returns ``{"force_N": |f_com|, "torque_Nm": |(p_com - p_i) x f_com|, "holds": bool}``.
        """
        return {"force_N": self.weight, "torque_Nm": float(self._alone_torque[node]), "holds": bool(self._alone_ok[node])}

    def held(self, state) -> frozenset:
        """Conditions that hold in ``state`` (MG 2): ``(1,2)``, ``(1,g)``, ``(2,g)``."""
        if self._held_key == state:
            return self._held
        self._held_key, self._held = state, self._conditions(state)
        return self._held

    def _conditions(self, state) -> frozenset:
        if isinstance(state, Released):
            return frozenset([C1G if state.holder == 1 else C2G]) if self._alone_ok[state.node] else frozenset()
        out = set()
        if not self.exceeded(state):
            out.add(C12)
        if self._alone_ok[state[0]]:
            out.add(C1G)
        if self._alone_ok[state[1]]:
            out.add(C2G)
        return frozenset(out)

    # ------------------------------------------------------------------ actions
    def slides(self, gripper: int, node: int) -> tuple[Slide, ...]:
        """Every slide of ``gripper`` from ``node`` (edges of finite cost), unpruned."""
        key = (gripper, node)
        got = self._slides.get(key)
        if got is None:
            es, vs = self._incident[node]
            c = self.costs
            got = tuple(Slide(gripper, int(e), int(node), int(v), float(c[e])) for e, v in zip(es.tolist(), vs.tolist()))
            self._slides[key] = got
        return got

    def edge_peaks(self, gripper: int, edges, other: int) -> dict[str, np.ndarray]:
        """Peak wrenches along edges slid by ``gripper`` while the other gripper holds at node ``other``.

        The wrench model is WB eq. 2-6: ``|f1| = |1 - r1'| |f_com|``, ``|f2| = |r1'| |f_com|`` and
        ``|tau| = |r_a x f_com|`` with ``r_a`` the COM's offset from the grasp line.

        Parameters
        ----------
        gripper : int
            The sliding gripper.
        edges : array_like of int, shape (n,)
        other : int
            The holding gripper's node.

        Returns
        -------
        dict
            ``force1_N``, ``force2_N`` (N), ``torque_Nm`` (N m): arrays of shape (n,), the largest value
            over the interpolated poses (spacing :attr:`check_spacing`, ends included), refined between
            samples; NaN where the two grasp points coincide.
        """
        P = self.edge_points[np.asarray(edges, dtype=int)]  # (n, K, 3)
        q = self.gp[other]
        f1, f2, tau = wrench_norms(P, q, self.p_com, self.f_com) if gripper == 1 else \
            wrench_norms(q, P, self.p_com, self.f_com)
        n = len(P)
        pk = refined_peak(np.concatenate([f1, f2, tau]))
        return {"force1_N": pk[:n], "force2_N": pk[n:2 * n], "torque_Nm": pk[2 * n:]}

    def limit_reasons(self, gripper: int, node: int, other: int) -> dict[int, tuple[str, ...]]:
        """Which limits each slide of ``gripper`` from ``node`` exceeds (the other gripper at ``other``).

        Returns ``{edge: reasons}``, reasons among ``force_arm1``, ``force_arm2``, ``torque``; () when
        both arms stay within their limits (with the relative margin :data:`CHECK_RTOL`) along the edge.
        The last query of each gripper is cached (one state's expansion asks for every slide in turn).
        """
        key = (node, other)
        got = self._batch.get(gripper)
        if got is not None and got[0] == key:
            return got[1]
        es, _ = self._incident[node]
        out: dict[int, tuple[str, ...]] = {}
        if len(es):
            pk = self.edge_peaks(gripper, es, other)
            lim = self.limits
            f = lim.force * (1.0 - CHECK_RTOL)
            t = lim.torque * (1.0 - CHECK_RTOL)
            b1, b2, bt = (~(pk["force1_N"] <= f)).tolist(), (~(pk["force2_N"] <= f)).tolist(), (~(pk["torque_Nm"] <= t)).tolist()
            for j, e in enumerate(es.tolist()):
                if b1[j] or b2[j] or bt[j]:
                    out[e] = tuple(r for r, b in (("force_arm1", b1[j]), ("force_arm2", b2[j]), ("torque", bt[j])) if b)
                else:
                    out[e] = ()
        self._batch[gripper] = (key, out)
        return out

    def hits(self, edges, other: int) -> dict[int, bool]:
        """Whether the slide along each edge hits the other gripper's body standing at node ``other``
        at its rest angle (FCL via :meth:`SlideSamples.edges_hitting`; cached per (edge, other node))."""
        out = {}
        todo = []
        for e in np.atleast_1d(np.asarray(edges, dtype=int)).tolist():
            h = self._hit.get((e, other))
            if h is None:
                todo.append(e)
            else:
                out[e] = h
        if todo:
            ob = self._obstacles.get(other)
            if ob is None:
                ob = self._obstacles[other] = self._gripper_obstacle(other, self.rest_angle(other))
            hit = set(self.samples.edges_hitting(ob, np.array(todo, dtype=int)).tolist())
            self.collision_checks += len(todo)
            for e in todo:
                self._hit[(e, other)] = out[e] = e in hit
        return out

    def hit_known(self, state: tuple[int, int], action: Slide) -> bool | None:
        """The cached collision answer of a slide from ``state`` (None when not checked yet)."""
        if not self.collisions:
            return False
        return self._hit.get((action.edge, state[2 - action.gripper]))

    def collides(self, state: tuple[int, int], action: Slide) -> bool:
        """Whether a slide from ``state`` hits the other gripper (False when collisions are off)."""
        if not self.collisions:
            return False
        other = state[2 - action.gripper]
        return self.hits([action.edge], other)[action.edge]

    def prune_reasons(self, state: tuple[int, int], action) -> tuple[str, ...]:
        """Why ``action`` is pruned in ``state``: limit names, ``collision``, ``release``; () = kept."""
        if isinstance(action, Release):
            return () if self._alone_ok[state[2 - action.gripper]] else ("release",)
        i = action.gripper
        why = self.limit_reasons(i, state[i - 1], state[2 - i]).get(action.edge, ())
        if not why and self.collides(state, action):
            why = ("collision",)
        return why

    def maintained(self, state, action) -> frozenset:
        """Conditions ``action`` keeps from ``state`` (for :func:`closure_pruning_rule`).

        A slide keeps ``(1,2)`` when both arms stay within their limits at every interpolated pose;
        a release of gripper ``j`` keeps ``(i,g)`` when arm ``i`` alone can carry the tray.
        """
        if isinstance(action, Release):
            holder = 3 - action.gripper
            return frozenset([C1G if holder == 1 else C2G]) if self._alone_ok[state[holder - 1]] else frozenset()
        i = action.gripper
        return frozenset() if self.limit_reasons(i, state[i - 1], state[2 - i]).get(action.edge, ()) else frozenset([C12])

    def collision_free(self, state, action) -> bool:
        """False when a slide's gripper body hits the other gripper (releases are always free)."""
        return isinstance(action, Release) or not self.collides(state, action)


class TrayGaitMDP(FiniteMDP):
    """The unpruned grasp MDP of the tray over node pairs (docs/theory.md#tray-gaits).

    ``actions((n1, n2))`` are every slide of gripper 1 from ``n1`` and of gripper 2 from ``n2`` along
    an edge of finite cost, and the two releases; a slide moves to the pair with the slid gripper at
    the edge's other end (reward minus its cost), a release to a terminal :class:`Released` state.
    States are generated lazily from :meth:`initial_state`.
    """

    def __init__(self, space: GaitSpace, start: tuple[int, int], goals: frozenset):
        self.space = space
        self.start = (int(start[0]), int(start[1]))
        self.goals = goals

    def initial_state(self):
        return self.start

    def actions(self, state):
        if self.is_terminal(state):
            return ()
        self.space.expanded += 1
        sp = self.space
        return sp.slides(1, state[0]) + sp.slides(2, state[1]) + (Release(1), Release(2))

    def outcomes(self, state, action):
        if isinstance(action, Release):
            holder = 3 - action.gripper
            return (Outcome(Released(holder, state[holder - 1]), 0.0),)
        nxt = (action.v, state[1]) if action.gripper == 1 else (state[0], action.v)
        return (Outcome(nxt, -action.cost),)

    def is_terminal(self, state):
        return isinstance(state, Released) or state in self.goals

    def is_goal(self, state):
        return state in self.goals


def pruned_mdp(space: GaitSpace, base: TrayGaitMDP):
    """The MG pruning rule on the tray MDP: keep an action iff it maintains a condition that holds
    (:func:`closure_pruning_rule` with :meth:`GaitSpace.held` / :meth:`GaitSpace.maintained`) and
    its slide does not hit the other gripper. Pruned actions are counted in :attr:`GaitSpace.pruned`."""
    rule = closure_pruning_rule(space.held, space.maintained, keep_when_none_hold=False)
    last = [None]

    def keep(state, action) -> bool:
        if state != last[0] and not isinstance(state, Released):
            last[0] = state  # batch the collision checks of this state's limit-keeping slides
            for g in (1, 2):
                if space.collisions:
                    lr = space.limit_reasons(g, state[g - 1], state[2 - g])
                    space.hits([e for e, why in lr.items() if not why], state[2 - g])
        ok = rule(state, action) and space.collision_free(state, action)
        if not ok:
            for r in space.prune_reasons(state, action) or ("release",):
                space.pruned[r] += 1
        return ok

    return prune(base, keep)
