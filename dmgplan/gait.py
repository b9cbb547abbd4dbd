"""Tray gaits: sequences of single-gripper slides that keep both arms within their limits (SPEC 10).

The balance plan (:mod:`dmgplan.plan`) slides each gripper once, and along the way an arm can exceed
its payload force or torque limit (SPEC 7). The Manipulation Gaits paper (MG 5) answers with a grasp
MDP whose actions are pruned so that every step maintains a wrench-closure condition that holds.
For the tray (SPEC 10) the resources are ``{1, 2, g}``:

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
(:meth:`dmgplan.obstacles.SlideSamples.edges_hitting`), runs lazily (in the search: on the edge a
state is reached by, when that state is popped) and is cached per (edge, other node).

The goal is a balanced pair: ``J <= J* + tolerance * (alpha + beta)``, with ``J*`` the discrete
optimum of Problem 1 (WB eq. 10, :func:`dmgplan.balance.solve` with the ``grid`` solver) on the same
problem, either assignment of the grippers; or exactly the targets the ``balance`` command picks.

The pruned product graph is searched exactly by :func:`lazy_astar`: A* with an admissible, consistent
heuristic (the cost without limits, ``min over goal pairs (a, b) of d(n1, a) + d(n2, b)`` with
single-gripper shortest-path distances from :func:`scipy.sparse.csgraph.dijkstra`), or Dijkstra,
expanded lazily (the full product of a 5 mm DMG has 1.5 million states). The same pruned MDP is a
:class:`dmgplan.control.mdp.FiniteMDP` (:func:`pruned_mdp`), on which
:func:`dmgplan.control.learning.shortest_path` gives the same costs and SARSA(lambda), restricted to
a neighbourhood of the start and goal, is offered as an approximate alternative.

The gait is reported as single-gripper slides merged into maximal runs, timed with
:func:`dmgplan.trajectory.time_plan` and with the wrench profile of
:func:`dmgplan.trajectory.wrench_profile`, as a ``dmgplan.gait/1`` dict (docs/gaits.md).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from .balance import DEFAULT_TIE_TOL, BalanceProblem, BalanceWeights, cost, least_motion_pair, solve
from .config import Limits, Region
from .control.learning import QTable, Rollout, sarsa_lambda
from .control.mdp import FiniteMDP, Outcome, closure_pruning_rule, condition, prune
from .dmg import DMG
from .errors import InfeasibleError, InputError
from .objects import TrayObject
from .obstacles import SlideSamples
from .plan import Planner, PlanOptions, profile_json, provenance, trajectory_json
from .trajectory import MotionLimits, path_segments, time_plan, wrench_profile
from .tray import Tray
from .wrench import grasp_wrenches, gravity_force

SCHEMA = "dmgplan.gait/1"

SOLVERS = ("astar", "dijkstra", "sarsa")
"""Gait solvers: exact A* (default), exact Dijkstra, approximate SARSA(lambda)."""

GOALS = ("balanced", "targets")
"""Goal kinds: any pair within the tolerance of the Problem 1 optimum, or the balance plan's targets."""

DEFAULT_TOLERANCE = 1e-5
"""Default goal slack per unit weight: ``J <= J* + tol (alpha + beta)``; with torque balancing
(beta = 100) the COM is within about 3 mm of the grasp line."""

DEFAULT_CHECK_SPACING = 0.001
"""Default spacing (m) of the poses at which the limits are checked along an edge."""

DEFAULT_MAX_EXPANSIONS = 500_000
"""Default search budget (states expanded)."""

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
# options
# --------------------------------------------------------------------------------------------------
@dataclass
class SarsaOptions:
    """Parameters of the approximate SARSA(lambda) solver (:func:`dmgplan.control.learning.sarsa_lambda`).

    Attributes
    ----------
    episodes : int
        Learning episodes.
    max_steps : int
        Slides per episode at most (also the greedy roll-out's limit).
    alpha, gamma, lam, epsilon : float
        Step size, discount, trace decay, exploration rate.
    traces : str
        ``replacing`` or ``accumulating``.
    radius : float
        Neighbourhood (m): gripper ``i`` may visit node ``n`` when
        ``d(start_i, n) + d(n, goal nodes of i) <= d(start_i, goal nodes of i) + radius``
        (single-gripper shortest-path distances on the DMG).
    """

    episodes: int = 100
    max_steps: int = 150
    alpha: float = 0.5
    gamma: float = 1.0
    lam: float = 0.5
    epsilon: float = 0.1
    traces: str = "replacing"
    radius: float = 0.05


@dataclass
class GaitOptions:
    """Options of a tray gait.

    Attributes
    ----------
    mode : str
        Weight preset of Problem 1 for the goal: ``torque`` (default), ``force`` or ``both``.
    weights : BalanceWeights or None
        Explicit weights (override ``mode``).
    goal : str
        ``balanced`` (any pair within ``tolerance`` of the optimum) or ``targets`` (the balance plan's).
    tolerance : float
        Goal slack per unit weight, >= 0: ``J <= J* + tolerance * (alpha + beta)``.
    solver : str
        ``astar`` (default), ``dijkstra`` or ``sarsa``.
    limits : Limits or None
        Per-arm limits (N, N m); default the tray config's.
    max_expansions : int or None
        Search budget (states expanded).
    check_spacing : float
        Spacing (m) of the interpolated poses at which the limits are checked along an edge, > 0 and
        <= 2.5 mm; the largest sampled value on an edge is refined by a parabola through its
        neighbours, so a peak between samples is not missed.
    collisions : bool
        Forbid slides whose gripper body hits the other gripper's body.
    angle_rule : str
        Rest angle of a gripper at a node (``clearance`` or ``middle``, see
        :func:`dmgplan.balance.target_angle`): the standing gripper's orientation for the collision
        check, and the orientation each run of slides starts and ends at.
    motion : MotionLimits
    spacing : float
        Pose sampling of the reported trajectory (m).
    regions : dict {1: Region, 2: Region} or None
        Override the tray config's regions (the goal candidates).
    target_solver : str
        Problem 1 solver for ``goal="targets"`` (as ``balance``: ``grid+slsqp``).
    tie_tol : float or None
        The least-sliding tie break for ``goal="targets"`` (as ``balance``).
    seed : int
        Seed of the SARSA solver.
    sarsa : SarsaOptions
    compare_plan : bool
        Also run the balance plan (:class:`dmgplan.plan.Planner`) and report its limit violations.
    """

    mode: str = "torque"
    weights: BalanceWeights | None = None
    goal: str = "balanced"
    tolerance: float = DEFAULT_TOLERANCE
    solver: str = "astar"
    limits: Limits | None = None
    max_expansions: int | None = DEFAULT_MAX_EXPANSIONS
    check_spacing: float = DEFAULT_CHECK_SPACING
    collisions: bool = True
    angle_rule: str = "clearance"
    motion: MotionLimits = field(default_factory=MotionLimits)
    spacing: float = 0.002
    regions: dict[int, Region] | None = None
    target_solver: str = "grid+slsqp"
    tie_tol: float | None = DEFAULT_TIE_TOL
    seed: int = 0
    sarsa: SarsaOptions = field(default_factory=SarsaOptions)
    compare_plan: bool = False

    def check(self) -> None:
        """Raise :class:`InputError` for an unknown name or a value out of range."""
        if self.goal not in GOALS:
            raise InputError(f"goal must be one of {', '.join(GOALS)}, got {self.goal!r}")
        if self.solver not in SOLVERS:
            raise InputError(f"gait solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if not (isinstance(self.tolerance, (int, float)) and math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise InputError(f"the goal tolerance must be a finite number >= 0, got {self.tolerance!r}")
        if not (math.isfinite(self.check_spacing) and 0 < self.check_spacing <= 0.0025):
            raise InputError(f"the check spacing must be in (0, 2.5 mm], got {self.check_spacing} m")
        if self.max_expansions is not None and self.max_expansions < 1:
            raise InputError(f"max_expansions must be >= 1, got {self.max_expansions}")
        s = self.sarsa
        if s.episodes < 1 or s.max_steps < 1:
            raise InputError("SARSA needs episodes >= 1 and max_steps >= 1")
        if not (math.isfinite(s.radius) and s.radius >= 0):
            raise InputError(f"the SARSA neighbourhood radius must be >= 0 m, got {s.radius}")
        if self.limits is not None:
            for name, v in (("force", self.limits.force), ("torque", self.limits.torque)):
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise InputError(f"the {name} limit must be a positive number, got {v!r}")


# --------------------------------------------------------------------------------------------------
# the pruned product graph
# --------------------------------------------------------------------------------------------------
def _edge_grasp_points(dmg: DMG, spacing: float) -> np.ndarray:
    """Grasp points interpolated along every edge (from ``edges[:, 0]`` to ``edges[:, 1]``).

    The contact point, normal (renormalised) and width are interpolated linearly, as in
    :func:`dmgplan.trajectory.time_plan`, and the grasp point is ``p - n w / 2``. Every edge gets the
    same number of samples ``K`` (ends included), enough for ``spacing`` on the longest edge.

    Returns
    -------
    ndarray, shape (E, K, 3)
        Grasp points (m).
    """
    u, v = dmg.edges[:, 0], dmg.edges[:, 1]
    d = np.linalg.norm(dmg.positions[v] - dmg.positions[u], axis=1) if dmg.n_edges else np.zeros(0)
    k = max(int(math.ceil((d.max() if len(d) else 0.0) / spacing - 1e-9)), 2) + 1
    s = np.linspace(0.0, 1.0, k)[None, :, None]
    P, N, W = dmg.positions, dmg.normals, dmg.widths
    p = P[u][:, None] + s * (P[v] - P[u])[:, None]
    n = N[u][:, None] + s * (N[v] - N[u])[:, None]
    n = n / np.linalg.norm(n, axis=2, keepdims=True)
    w = W[u][:, None] + s[..., 0] * (W[v] - W[u])[:, None]
    return p - n * w[..., None] / 2.0


def _wrench_norms(p1, p2, p_com, f_com) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``|f1|``, ``|f2|`` (N) and ``|tau|`` (N m) of grasp pairs (WB eq. 2-6), shapes (...).

    The same model as :func:`dmgplan.wrench.grasp_wrenches` with fewer temporaries:
    ``|f1| = |1 - r1'| |f_com|``, ``|f2| = |r1'| |f_com|``, ``|tau|^2 = |r_a|^2 |f_com|^2 - (r_a . f_com)^2``
    with ``r_a = (p_com - p1) - r1' p_r``. NaN where ``p1 == p2``.
    """
    pr = p2 - p1
    d = p_com - p1
    W2 = float(f_com @ f_com)
    with np.errstate(divide="ignore", invalid="ignore"):
        r1p = np.einsum("...k,...k->...", d, pr) / np.einsum("...k,...k->...", pr, pr)
        ra = d - r1p[..., None] * pr
        raf = ra @ f_com
        tau = np.sqrt(np.maximum(np.einsum("...k,...k->...", ra, ra) * W2 - raf * raf, 0.0))
    W = math.sqrt(W2)
    return np.abs(1.0 - r1p) * W, np.abs(r1p) * W, tau


def _refined_peak(q: np.ndarray) -> np.ndarray:
    """Largest value of each row of samples ``q`` (shape (n, K)), refined by a parabola through the
    largest sample and its neighbours when it is interior (the error is third order in the spacing)."""
    k = np.argmax(q, axis=1)
    rows = np.arange(len(q))
    top = q[rows, k]
    inner = (k > 0) & (k < q.shape[1] - 1)
    if not inner.any():
        return top
    r, kk = rows[inner], k[inner]
    a, b, c = q[r, kk - 1], q[r, kk], q[r, kk + 1]
    curv = a - 2.0 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        bump = np.where(curv < 0, -((c - a) ** 2) / (8.0 * curv), 0.0)
    out = top.copy()
    out[inner] = b + np.maximum(bump, 0.0)
    return out


class GaitSpace:
    """The tray's grasp MDP over node pairs, its pruning rule and the lazy checks (SPEC 10, MG 5).

    Parameters
    ----------
    dmg : DMG
        Its current :attr:`DMG.costs` are the slide costs (m; obstacle penalties included).
    p_com : array_like, shape (3,)
        COM of tray plus objects (m, tray frame).
    f_com : array_like, shape (3,)
        Force at the COM (N).
    limits : Limits
        Per-arm force (N) and torque (N m) limits.
    samples : SlideSamples
        Gripper poses along every edge, for the collision check.
    rest_angle : callable
        ``node -> angle`` (rad) of a gripper standing at a node.
    gripper_obstacle : callable
        ``(node, angle) -> Obstacle``: the gripper's body standing there.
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

    def __init__(self, dmg: DMG, p_com, f_com, limits: Limits, samples: SlideSamples, rest_angle,
                 gripper_obstacle, check_spacing: float = DEFAULT_CHECK_SPACING, collisions: bool = True):
        self.dmg = dmg
        self.p_com = np.asarray(p_com, float).reshape(3)
        self.f_com = np.asarray(f_com, float).reshape(3)
        self.weight = float(np.linalg.norm(self.f_com))
        self.limits = limits
        self.samples = samples
        self.rest_angle = rest_angle
        self._gripper_obstacle = gripper_obstacle
        self.check_spacing = float(check_spacing)
        self.collisions = bool(collisions)
        self.gp = dmg.grasp_points
        self.edge_points = _edge_grasp_points(dmg, check_spacing)  # (E, K, 3)
        ok = np.isfinite(dmg.costs)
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
        f1, f2, t = _wrench_norms(self.gp[state[0]], self.gp[state[1]], self.p_com, self.f_com)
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
            c = self.dmg.costs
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
        f1, f2, tau = _wrench_norms(P, q, self.p_com, self.f_com) if gripper == 1 else \
            _wrench_norms(q, P, self.p_com, self.f_com)
        n = len(P)
        pk = _refined_peak(np.concatenate([f1, f2, tau]))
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
    """The unpruned grasp MDP of the tray over node pairs (SPEC 10).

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
                                  "raise --max-expansions")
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


class _NeighbourhoodMDP(FiniteMDP):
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
def _cost_matrix(dmg: DMG):
    from scipy.sparse import csr_matrix

    ok = np.isfinite(dmg.costs)
    u, v = dmg.edges[ok, 0], dmg.edges[ok, 1]
    c = np.maximum(dmg.costs[ok], 1e-300)
    n = dmg.n_nodes
    return csr_matrix((np.r_[c, c], (np.r_[u, v], np.r_[v, u])), shape=(n, n))


def _distances_to(csr, nodes) -> np.ndarray:
    """Single-gripper shortest-path distance (m) of every node to the nearest of ``nodes``, shape (N,)."""
    from scipy.sparse.csgraph import dijkstra

    nodes = sorted(set(int(n) for n in nodes))
    if not nodes:
        return np.full(csr.shape[0], np.inf)
    return dijkstra(csr, directed=False, indices=nodes, min_only=True)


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
               target_solver: str = "grid+slsqp", tie_tol: float | None = DEFAULT_TIE_TOL) -> GaitGoal:
    """The balanced node pairs a gait may end in (SPEC 10: "ending in a balanced grasp").

    ``balanced``: every pair of candidates (:attr:`BalanceProblem.candidates`) with
    ``J <= J* + tolerance * (alpha + beta)``, where ``J*`` is the ``grid`` optimum of Problem 1
    (WB eq. 10) -- in either assignment of the grippers (``J`` is symmetric; Algorithm 1 may swap the
    targets), provided each node lies in its gripper's component. ``targets``: the pair ``balance``
    picks (``target_solver`` then :func:`dmgplan.balance.least_motion_pair`), in either assignment.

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
    if kind == "targets":
        tr = solve(problem, target_solver)
        t1, t2 = tr.node1, tr.node2
        info["targets"] = {"solver": target_solver, "nodes": [t1, t2], "J": float(tr.J)}
        if tie_tol is not None and math.isfinite(tr.J):
            t1, t2, jt = least_motion_pair(problem, tr.J, tie_tol)
            info["targets"].update({"tie_break": tie_tol, "nodes": [t1, t2], "J": jt})
        targets = (int(t1), int(t2))
        straight = [targets]
        j_max = float(cost(dmg.grasp_points[t1], dmg.grasp_points[t2], problem.p_com, w))
    else:
        j_max = j_star + tolerance * (w.alpha + w.beta)
        c1, c2 = problem.candidates[1], problem.candidates[2]
        gp = dmg.grasp_points
        straight = []
        rows = max(1, (1 << 20) // max(len(c2), 1))
        for a in range(0, len(c1), rows):
            J = cost(gp[c1[a:a + rows]][:, None, :], gp[c2][None, :, :], problem.p_com, w)
            ii, jj = np.nonzero(J <= j_max)
            straight.extend(zip(c1[a + ii].tolist(), c2[jj].tolist()))
    swapped = [(b, a) for a, b in straight if comp[b] == c1s and comp[a] == c2s and a != b]
    straight = [(a, b) for a, b in straight if comp[a] == c1s and comp[b] == c2s and a != b]
    pairs = frozenset(straight) | frozenset(swapped)
    if not pairs:
        raise InfeasibleError(f"no goal pair: no node pair within J <= {j_max:.4g} lies in the grippers' components")
    return GaitGoal(kind, pairs, j_star, j_max, float(tolerance), targets, info)


def goal_heuristic(dmg: DMG, goal: GaitGoal):
    """Admissible, consistent A* heuristic over node pairs (m): the exact cost without limits.

    ``h(n1, n2) = min over goal pairs (a, b) of d(n1, a) + d(n2, b)``, with ``d`` the single-gripper
    shortest-path distance on the DMG's current costs (:func:`scipy.sparse.csgraph.dijkstra` from the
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

    csr = _cost_matrix(dmg)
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


def _greedy_gait(mdp: FiniteMDP, q: QTable, max_steps: int) -> Rollout:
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


# --------------------------------------------------------------------------------------------------
# the planner
# --------------------------------------------------------------------------------------------------
class GaitPlanner:
    """Plans limit-keeping gaits on one tray and DMG (SPEC 10).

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
        return GaitSpace(self.dmg, p_com, f_com, self.limits, obs.samples, lambda n: self.planner.angle(n)[0],
                         lambda n, a: obs.gripper_obstacle(n, a, f"the other gripper at node {n}"),
                         self.options.check_spacing, self.options.collisions)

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
                "no gait can keep the limits from there (start elsewhere with --start, or lighten the tray)")
        goal = self._safe_goals(space, goal)
        h, tables = goal_heuristic(self.dmg, goal)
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
                "the goal --tolerance, or use another --mode")
        if ok.all():
            return goal
        kept = frozenset(p for p, k in zip(pairs, ok.tolist()) if k)
        return GaitGoal(goal.kind, kept, goal.J_optimum, goal.J_max, goal.tolerance, goal.targets,
                        {**goal.solver, "pairs_over_limits": int((~ok).sum())})

    def _sarsa(self, space, mdp, start, goal, h, tables, t0) -> GaitSearch:
        o = self.options
        so = o.sarsa
        csr = _cost_matrix(self.dmg)
        from scipy.sparse.csgraph import dijkstra

        allowed = []
        for i in (1, 2):
            to_goal = tables[i - 1]
            from_start = dijkstra(csr, directed=False, indices=start[i - 1])
            allowed.append(from_start + to_goal <= to_goal[start[i - 1]] + so.radius + 1e-12)
        nb = _NeighbourhoodMDP(mdp, allowed[0], allowed[1], h)
        learn = sarsa_lambda(nb, so.episodes, alpha=so.alpha, gamma=so.gamma, lam=so.lam, epsilon=so.epsilon,
                             traces=so.traces, max_steps=so.max_steps, q_init=0.0, seed=o.seed, record=False)
        ro = _greedy_gait(nb, learn.q, so.max_steps)
        info = {"episodes": so.episodes, "max_steps": so.max_steps, "alpha": so.alpha, "gamma": so.gamma,
                "lambda": so.lam, "epsilon": so.epsilon, "traces": so.traces, "seed": o.seed,
                "neighbourhood_radius_m": so.radius,
                "neighbourhood_nodes": [int(allowed[0].sum()), int(allowed[1].sum())],
                "episodes_reaching_goal": int(learn.reached_goal.sum()),
                "shaping": "potential-based, potential = -heuristic (optimal policies unchanged)",
                "approximate": True}
        if not ro.reached_goal:
            raise InfeasibleError(
                f"SARSA(lambda) learned no gait to a balanced pair in {so.episodes} episodes (seed {o.seed}, "
                f"{info['episodes_reaching_goal']} episodes reached one; neighbourhood {info['neighbourhood_nodes']} "
                f"nodes); it is approximate: use --solver astar for the exact answer, or more episodes")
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
    def plan(self, com=None, mass: float | None = None) -> dict[str, Any]:
        """Plan a gait for a COM; returns the ``dmgplan.gait/1`` dict (docs/gaits.md, section 6).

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
        goal = goal_pairs(prob, o.goal, o.tolerance, o.target_solver, o.tie_tol)
        space = self.space(p_com, f_com)
        found = self.search(space, start, goal)
        end = found.states[-1]
        d = self.dmg
        runs = found.runs
        segs = [(g, path_segments(d, g, nodes, pl.angle(nodes[0])[0], pl.angle(nodes[-1])[0], pl.obstacles.samples.angles))
                for g, nodes, _ in runs]
        start_pose = {g: (d.positions[n], d.normals[n], d.widths[n], pl.angle(n)[0]) for g, n in starts.items()}
        traj = time_plan(d, segs, start_pose, o.motion, o.spacing)
        lim = self.limits
        prof = wrench_profile(traj, p_com, f_com, lim.force, lim.torque)
        before, after = prob.evaluate(*start), prob.evaluate(*end)
        conds = {f"{i},g": space.alone(i, start[i - 1]) for i in (1, 2)}
        out = {
            "schema": SCHEMA,
            **provenance(self.tray, d),
            "com": p_com.tolist(),
            "mass": {"tray_kg": self.tray.config.mass, "objects_kg": m_obj, "total_kg": m_tot},
            "f_com_N": f_com.tolist(),
            "weights": pl.weights.to_dict(),
            "limits": lim.to_dict(),
            "regions": {str(i): prob.regions[i].to_dict() for i in (1, 2)},
            "objects": [ob.to_dict() for ob in pl.objects],
            "start": {str(g): pl.grasp_json(n) for g, n in starts.items()},
            "goal": {"kind": goal.kind, "tolerance": goal.tolerance, "J_optimum": goal.J_optimum, "J_max": goal.J_max,
                     "pairs": len(goal.pairs), "pairs_within_limits": len(found.goal.pairs), "targets": list(goal.targets) if goal.targets else None,
                     "solver": goal.solver},
            "reached": {"1": pl.grasp_json(end[0]), "2": pl.grasp_json(end[1])},
            "balance": {"before": before, "after": after},
            "conditions": {"start": {"1,2": True, "1,g": conds["1,g"]["holds"], "2,g": conds["2,g"]["holds"]},
                           "alone": {str(i): {k: v for k, v in conds[f"{i},g"].items() if k != "holds"} for i in (1, 2)}},
            "search": {
                "solver": found.solver, "optimal": found.optimal, "expanded": found.expanded,
                "max_expansions": o.max_expansions, "time_s": found.time_s,
                "pruned": dict(space.pruned), "collision_checks": space.collision_checks,
                "collisions_checked": o.collisions, "check_spacing_m": o.check_spacing, "info": found.info,
            },
            "gait": {
                "slides": [{"gripper": s.gripper, "edge": s.edge, "from": s.u, "to": s.v,
                            "length_m": float(d.lengths[s.edge]), "cost": s.cost} for s in found.slides],
                "runs": [{"gripper": g, "nodes": nodes, "positions": d.positions[nodes].tolist(),
                          "length_m": float(sum(d.lengths[s.edge] for s in sl)), "cost": float(sum(s.cost for s in sl)),
                          "slides": len(sl), "penalised_edges": _penalised(pl.obstacles, d, [s.edge for s in sl])}
                         for g, nodes, sl in runs],
                "order": [g for g, _, _ in runs],
                "n_slides": len(found.slides), "n_runs": len(runs),
                "length_m": float(sum(d.lengths[s.edge] for s in found.slides)), "cost": found.cost,
                "states": [list(s) for s in found.states],
            },
            "trajectory": trajectory_json(traj, o.motion),
            "wrench_profile": profile_json(traj, prof, lim),
            "limit_violations": prof.violations,
            "plan_comparison": self._compare(p_com if com is not None else None, mass) if o.compare_plan else None,
        }
        out["compute_time_s"] = time.perf_counter() - t0
        return out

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


def plan_gait(tray: Tray, dmg: DMG, com=None, mass: float | None = None, options: GaitOptions | None = None,
              start: Sequence[Any] | None = None, objects: Sequence[TrayObject] = ()) -> dict[str, Any]:
    """Plan one gait (a :class:`GaitPlanner` used once); returns the ``dmgplan.gait/1`` dict."""
    return GaitPlanner(tray, dmg, objects, options, start).plan(com, mass)
