"""Ordered in-hand paths for two grippers (WB Algorithm 1, docs/theory.md#algorithm-1).

``PATHS(n_start, n_goal, m_start, m_goal)`` plans the gripper that moves first (n) with the other
gripper's whole body as an obstacle at ``m_start``, then the second (m) with the first's body at
``n_goal``. ``ORDERED`` tries both orders, and the result is the best of ``ORDERED`` on the targets
as given and swapped: four alternatives in all. They are compared by total cost (path lengths with
obstacle penalties; the paper compares path size, available as ``compare="size"``). A null path
(start = goal) is legal. Objects on the tray stay attached to the :class:`ObstacleSet` throughout.

A gripper never leaves its own region: given the regions, an assignment that puts a gripper's
target outside its region (the swapped one, unless each target lies in the other gripper's region)
is infeasible and says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np

from dmgplan.dmg.graph import DMG
from dmgplan.dmg.obstacles import ObstacleSet
from dmgplan.errors import InputError, UnreachableError

Compare = Literal["cost", "size"]
"""How Algorithm 1 compares alternatives: total cost (lengths with penalties) or size (node count)."""
COMPARES: tuple[str, ...] = get_args(Compare)
"""Names of the comparisons of Algorithm 1."""


@dataclass
class GripperPath:
    """One gripper's in-hand path.

    Attributes
    ----------
    gripper : int
        1 or 2.
    nodes : list of int
        DMG node ids, start to goal (one node for a null path).
    cost : float
        Sum of edge costs (m, penalties included; inf when unreachable).
    length : float
        Sum of edge lengths (m, no penalties).
    penalised : dict
        Edge id -> names of the obstacles it hits.
    """

    gripper: int
    nodes: list[int]
    cost: float
    length: float
    penalised: dict[int, list[str]] = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Number of nodes (the paper's path SIZE)."""
        return len(self.nodes)

    def to_dict(self, dmg: DMG) -> dict:
        """JSON form: gripper, nodes, positions (m), length_m, cost, size, penalised_edges."""
        return {
            "gripper": self.gripper,
            "nodes": list(self.nodes),
            "positions": dmg.positions[self.nodes].tolist() if self.nodes else [],
            "length_m": self.length,
            "cost": self.cost if np.isfinite(self.cost) else "inf",
            "size": self.size,
            "penalised_edges": [
                {"edge": e, "u": int(dmg.edges[e, 0]), "v": int(dmg.edges[e, 1]), "obstacles": names}
                for e, names in self.penalised.items()
            ],
        }


@dataclass
class Alternative:
    """One of the four alternatives of Algorithm 1.

    Attributes
    ----------
    order : tuple of int
        Which gripper moves first, e.g. (2, 1).
    targets : dict {1: int, 2: int}
        Target node of each gripper.
    paths : list of GripperPath
        In execution order; empty when unreachable.
    error : str or None
        Why this alternative is impossible.
    """

    order: tuple[int, int]
    targets: dict[int, int]
    paths: list[GripperPath]
    error: str | None = None

    @property
    def feasible(self) -> bool:
        return self.error is None

    @property
    def total_cost(self) -> float:
        return sum(p.cost for p in self.paths) if self.feasible else float("inf")

    @property
    def total_length(self) -> float:
        return sum(p.length for p in self.paths) if self.feasible else float("inf")

    @property
    def total_size(self) -> int:
        return sum(p.size for p in self.paths) if self.feasible else 10**9

    @property
    def penalised(self) -> bool:
        """True when a path crosses a penalised edge (its slide hits an obstacle)."""
        return any(p.penalised for p in self.paths)

    def key(self, compare: str):
        """Sort key: feasible first, collision-free first, then total cost (or size, then cost)."""
        if compare == "size":
            return (not self.feasible, self.penalised, self.total_size, self.total_cost)
        return (not self.feasible, self.penalised, self.total_cost, self.total_size)

    def to_dict(self, dmg: DMG) -> dict:
        return {
            "order": list(self.order),
            "targets": {str(k): int(v) for k, v in self.targets.items()},
            "feasible": self.feasible,
            "error": self.error,
            "total_cost": self.total_cost if np.isfinite(self.total_cost) else "inf",
            "total_length_m": self.total_length if np.isfinite(self.total_length) else "inf",
            "total_size": self.total_size if self.feasible else None,
            "collision_free": self.feasible and not self.penalised,
            "paths": [p.to_dict(dmg) for p in self.paths],
        }


def _path_avoiding(obs: ObstacleSet, gripper: int, start: int, goal: int, other) -> GripperPath:
    """Shortest path with the ``other`` gripper's body as an obstacle, checked lazily.

    Penalties only raise costs, so when the shortest path without the obstacle has no edge that
    hits it, that path is also shortest with it; only otherwise is the obstacle attached to the
    whole graph (every nearby edge rechecked) and the path planned again.
    """
    p = _path(obs, gripper, start, goal)
    edges = obs.dmg.path_edges(p.nodes) if len(p.nodes) > 1 else np.zeros(0, int)
    if len(edges) == 0 or len(obs.hits_among(other, edges)) == 0:
        return p
    h = obs.add(other)
    try:
        return _path(obs, gripper, start, goal)
    finally:
        obs.remove(h)


def _path(obs: ObstacleSet, gripper: int, start: int, goal: int) -> GripperPath:
    """Shortest path on the current costs, memoised per set of attached obstacles.

    Algorithm 1 asks for paths from the same two start nodes again and again (both orders, and
    every row of a batch), so the whole shortest-path tree from a start is kept per obstacle set
    (:meth:`ObstacleSet.cost_key`: equal keys mean equal edge costs) and every goal is read off it;
    the paths themselves are kept per obstacle set and names (they report the obstacles by name).
    """
    key = (obs.cost_key(names=True), gripper, int(start), int(goal))
    memo = obs.path_memo
    if key not in memo:
        if len(memo) > 100_000:
            memo.clear()
        memo[key] = _dijkstra(obs, gripper, start, goal)
    p = memo[key]
    return GripperPath(p.gripper, list(p.nodes), p.cost, p.length, dict(p.penalised))


def _tree(obs: ObstacleSet, start: int) -> tuple[np.ndarray, np.ndarray]:
    """Shortest-path tree (distances, predecessors) from ``start`` on the current costs, cached per
    obstacle set (at most :data:`TREE_CACHE` trees are kept)."""
    key = (obs.cost_key(), int(start))
    trees = obs.tree_memo
    if key not in trees:
        if len(trees) >= TREE_CACHE:
            trees.clear()
        trees[key] = obs.dmg.shortest_path_tree(start)
    return trees[key]


TREE_CACHE = 256
"""Shortest-path trees kept per :class:`ObstacleSet` (each is two arrays of the node count)."""


def _dijkstra(obs: ObstacleSet, gripper: int, start: int, goal: int) -> GripperPath:
    dmg = obs.dmg
    try:
        if int(start) == int(goal):
            nodes, cost = [int(start)], 0.0
        else:
            nodes, cost = dmg.tree_path(start, goal, *_tree(obs, start))
    except UnreachableError as exc:
        why = str(exc).split(": ", 1)[-1]
        if dmg.component[start] == dmg.component[goal]:
            names = sorted({n for ns in obs.penalised().values() for n in ns})
            if names:
                why += f" ({', '.join(names)})"
        raise UnreachableError(f"gripper {gripper}: target node {goal} unreachable from node {start}: {why}") from None
    edges = dmg.path_edges(nodes) if len(nodes) > 1 else np.zeros(0, int)
    return GripperPath(gripper, nodes, cost, dmg.path_length(nodes), obs.penalised(edges))


def paths(obs: ObstacleSet, first: int, n_start: int, n_goal: int, m_start: int, m_goal: int,
          angles: dict[tuple[int, int], float]) -> list[GripperPath]:
    """``PATHS`` of WB Algorithm 1: the first gripper's path, then the second's.

    Parameters
    ----------
    obs : ObstacleSet
        Objects on the tray are attached already; the other gripper is added and removed here.
    first : int
        The gripper (1 or 2) that moves first; it goes ``n_start -> n_goal``, the other
        ``m_start -> m_goal``.
    angles : dict
        ``(gripper, node) -> angle`` (rad) of a gripper standing at a node (start or target).

    Returns
    -------
    list of GripperPath
        In execution order. Raises :class:`UnreachableError` naming the gripper and the target.
    """
    second = 3 - first
    other = obs.gripper_obstacle(m_start, angles[(second, m_start)], f"gripper {second} at node {m_start}")
    pn = _path_avoiding(obs, first, n_start, n_goal, other)
    other = obs.gripper_obstacle(n_goal, angles[(first, n_goal)], f"gripper {first} at node {n_goal}")
    pm = _path_avoiding(obs, second, m_start, m_goal, other)
    return [pn, pm]


def region_error(dmg: DMG, targets: dict[int, int], regions) -> str | None:
    """Why an assignment puts a gripper's target outside its own region (None when both lie in theirs).

    ``regions`` is ``{1: Region, 2: Region}`` tested on the target's grasp point (x, y), as the
    candidates of Problem 1 are; None skips the test.
    """
    if regions is None:
        return None
    for g in (1, 2):
        n = int(targets[g])
        xy = dmg.grasp_point(n)[:2]
        if not _inside(regions[g], xy):
            return (f"gripper {g}'s target node {n} at ({xy[0]:.4f}, {xy[1]:.4f}) m lies outside gripper {g}'s "
                    f"region {np.round(regions[g].bounds, 4).tolist()}")
    return None


_INSIDE: dict[tuple[bytes, bytes], bool] = {}


def _inside(region, xy: np.ndarray) -> bool:
    """``region.contains(xy)``, remembered per polygon and point (every row of a batch asks about
    the same target nodes)."""
    key = (np.asarray(region.polygon, float).tobytes(), xy.tobytes())
    hit = _INSIDE.get(key)
    if hit is None:
        if len(_INSIDE) >= 100_000:
            _INSIDE.clear()
        hit = _INSIDE[key] = bool(np.all(region.contains(xy[None, :])))
    return hit


def _alternative(obs, order, starts, targets, angles, regions=None) -> Alternative:
    first, second = order
    why = region_error(obs.dmg, targets, regions)
    if why is not None:
        return Alternative(order, dict(targets), [], why)
    try:
        ps = paths(obs, first, starts[first], targets[first], starts[second], targets[second], angles)
        return Alternative(order, dict(targets), ps)
    except UnreachableError as exc:
        return Alternative(order, dict(targets), [], str(exc))


def find_in_hand_paths(obs: ObstacleSet, starts: dict[int, int], targets: tuple[int, int],
                       angles: dict[tuple[int, int], float], compare: str = "cost",
                       regions=None) -> tuple[Alternative, list[Alternative]]:
    """WB Algorithm 1: the best of four alternatives (two orders x as-given/swapped targets).

    Parameters
    ----------
    obs : ObstacleSet
    starts : dict {1: int, 2: int}
        Start node of each gripper.
    targets : (int, int)
        The two balanced target nodes ``(n1*, n2*)``; either gripper may take either.
    angles : dict
        ``(gripper, node) -> angle`` (rad) for both grippers at their starts and at both targets.
    compare : {"cost", "size"}
        Total cost (path lengths with penalties; default) or the paper's node count.
    regions : dict {1: Region, 2: Region}, optional
        Each gripper's region: an assignment with a target outside its gripper's region is
        infeasible (:func:`region_error`).

    Returns
    -------
    best : Alternative
    alternatives : list of Alternative
        All four, in the order (1,2) as given, (2,1) as given, (1,2) swapped, (2,1) swapped.
        When none is feasible, ``best.feasible`` is False and ``best.error`` says why.
    """
    if compare not in COMPARES:
        raise InputError(f"compare must be 'cost' or 'size', got {compare!r}")
    t1, t2 = targets
    alts = []
    for tg in ({1: t1, 2: t2}, {1: t2, 2: t1}):
        for order in ((1, 2), (2, 1)):
            alts.append(_alternative(obs, order, starts, tg, angles, regions))
    best = min(alts, key=lambda a: a.key(compare))
    return best, alts
