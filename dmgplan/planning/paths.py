"""One gripper's shortest in-hand path under an obstacle overlay, and the memos that make it cheap.

:class:`PathFinder` owns the memos of the path search of one :class:`~dmgplan.dmg.overlay.ObstacleSet`
(the planner holds one per set of objects): Algorithm 1 asks for paths from the same two start
nodes again and again (both orders, and every row of a batch), so the whole shortest-path tree from
a start is kept per obstacle state (:meth:`ObstacleSet.cost_key`: equal keys mean equal edge costs)
and every goal is read off it; the paths themselves are kept per obstacle state and names (they
report the obstacles by name).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from dmgplan.dmg.graph import DMG
from dmgplan.dmg.overlay import ObstacleSet
from dmgplan.errors import UnreachableError

if TYPE_CHECKING:
    from dmgplan.geometry.graphs import DijkstraTree

TREE_CACHE = 256
"""Shortest-path trees kept per :class:`PathFinder` (each holds lists of the node count)."""

PATH_CACHE = 100_000
"""Paths kept per :class:`PathFinder` before the memo is emptied."""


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


class PathFinder:
    """Shortest gripper paths on the costs of one obstacle set, memoised per obstacle state.

    Parameters
    ----------
    obstacles : ObstacleSet
        The overlay whose current costs the paths are planned on (obstacles are added and removed
        on it by Algorithm 1; the memos are keyed by its state).
    """

    def __init__(self, obstacles: ObstacleSet):
        self.obstacles = obstacles
        self._paths: dict[tuple, GripperPath] = {}
        self._trees: dict[tuple, DijkstraTree] = {}

    @property
    def dmg(self) -> DMG:
        """The DMG the paths run on."""
        return self.obstacles.dmg

    def path(self, gripper: int, start: int, goal: int) -> GripperPath:
        """Shortest path of ``gripper`` from ``start`` to ``goal`` on the current costs (a fresh copy of
        the memoised one). Raises :class:`UnreachableError` naming the gripper and the target."""
        obs = self.obstacles
        key = (obs.cost_key(names=True), gripper, int(start), int(goal))
        memo = self._paths
        if key not in memo:
            if len(memo) > PATH_CACHE:
                memo.clear()
            memo[key] = self._dijkstra(gripper, start, goal)
        p = memo[key]
        return GripperPath(p.gripper, list(p.nodes), p.cost, p.length, dict(p.penalised))

    def tree(self, start: int) -> tuple[np.ndarray, np.ndarray]:
        """Shortest-path tree (distances, predecessors) from ``start`` on the current costs, every
        reachable node settled (:meth:`dmgplan.dmg.search.PathSearch.shortest_path_tree`)."""
        t = self._lazy(start)
        t.settle()
        return np.array(t.dist), np.array(t.pred, dtype=np.int64)

    def _lazy(self, start: int):
        """The shortest-path tree from ``start`` on the current costs, grown as far as paths have
        asked (:class:`dmgplan.geometry.graphs.DijkstraTree`), kept per obstacle state (at most
        :data:`TREE_CACHE` trees): a plan settles the nodes up to its targets only, a batch's rows
        go on growing the same tree."""
        obs = self.obstacles
        key = (obs.cost_key(), int(start))
        trees = self._trees
        if key not in trees:
            if len(trees) >= TREE_CACHE:
                trees.clear()
            trees[key] = obs.search.lazy_tree(start)
        return trees[key]

    def _dijkstra(self, gripper: int, start: int, goal: int) -> GripperPath:
        obs = self.obstacles
        dmg = obs.dmg
        try:
            if int(start) == int(goal):
                nodes, cost = [int(start)], 0.0
            else:
                t = self._lazy(start)
                t.settle(int(goal))
                nodes, cost = obs.search.tree_path(start, goal, t.dist, t.pred)
        except UnreachableError as exc:
            why = str(exc).split(": ", 1)[-1]
            if dmg.component[start] == dmg.component[goal]:
                names = sorted({n for ns in obs.penalised().values() for n in ns})
                if names:
                    why += f" ({', '.join(names)})"
            raise UnreachableError(f"gripper {gripper}: target node {goal} unreachable from node {start}: {why}") from None
        edges = dmg.path_edges(nodes) if len(nodes) > 1 else np.zeros(0, int)
        return GripperPath(gripper, nodes, cost, dmg.path_length(nodes), obs.penalised(edges))
