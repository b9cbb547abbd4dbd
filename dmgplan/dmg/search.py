"""Shortest paths on a DMG under one array of edge costs (Dijkstra, shortest-path trees, networkx view).

The costs are the DMG's own (:attr:`~dmgplan.dmg.graph.DMG.base_costs`) or an obstacle overlay's
(:attr:`dmgplan.dmg.overlay.ObstacleSet.costs`); the search never writes them. Blocked edges
(infinite cost) are left out; zero costs count as 1e-300 so that every step costs something.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from dmgplan.errors import UnreachableError

if TYPE_CHECKING:
    from dmgplan.dmg.graph import DMG


def frozen_costs(dmg: DMG, costs) -> np.ndarray:
    """Edge costs as a read-only array of shape (E,) (``costs`` itself when already read-only)."""
    if isinstance(costs, np.ndarray) and not costs.flags.writeable and costs.dtype == float and costs.shape == (dmg.n_edges,):
        return costs
    out = np.array(costs, dtype=float).reshape(dmg.n_edges)
    out.setflags(write=False)
    return out


class PathSearch:
    """Dijkstra on a DMG's edges under one cost array.

    Parameters
    ----------
    dmg : DMG
    costs : array_like, shape (E,), optional
        Edge costs (m; ``inf`` = blocked); default the DMG's base costs. Kept read-only.
    """

    def __init__(self, dmg: DMG, costs=None):
        self.dmg = dmg
        self.costs = dmg.base_costs if costs is None else frozen_costs(dmg, costs)
        self._weights: list[float] | None = None
        self._graph = None

    def _arcs(self) -> tuple[list[int], list[int], list[float]]:
        """The DMG's adjacency (:meth:`DMG.adjacency`) and the arc weights of these costs."""
        indptr, indices, arc_edge = self.dmg.adjacency()
        if self._weights is None:
            self._weights = np.maximum(self.costs, 1e-300)[arc_edge].tolist()
        return indptr, indices, self._weights

    def shortest_path(self, source: int, target: int) -> tuple[list[int], float]:
        """Dijkstra shortest path (blocked edges left out).

        Returns the node list (``[source]`` for a null path) and its total cost.
        Raises :class:`UnreachableError` when the target is not reachable.
        """
        source, target = int(source), int(target)
        if source == target:
            return [source], 0.0
        dist, pred = self.shortest_path_tree(source)
        return self.tree_path(source, target, dist, pred)

    def shortest_path_tree(self, source: int) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from ``source`` to every node: distances (N,) and predecessors (N,) (-9999 for the
        source and where unreachable; :func:`dmgplan.geometry.graphs.dijkstra`)."""
        from dmgplan.geometry.graphs import dijkstra

        indptr, indices, w = self._arcs()
        return dijkstra(indptr, indices, w, int(source))

    def lazy_tree(self, source: int):
        """The shortest-path tree from ``source`` grown on demand
        (:class:`dmgplan.geometry.graphs.DijkstraTree`: settle a target, then read its path with
        :meth:`tree_path` from the tree's ``dist`` and ``pred``)."""
        from dmgplan.geometry.graphs import DijkstraTree

        indptr, indices, w = self._arcs()
        return DijkstraTree(indptr, indices, w, int(source))

    def tree_path(self, source: int, target: int, dist, pred) -> tuple[list[int], float]:
        """The path ``source -> target`` read off a shortest-path tree from ``source``
        (:meth:`shortest_path_tree`, or a :meth:`lazy_tree` with ``target`` settled: arrays or lists)
        and its cost; :class:`UnreachableError` when unreachable."""
        source, target = int(source), int(target)
        if source == target:
            return [source], 0.0
        if not math.isfinite(dist[target]):
            comp = self.dmg.component
            same = comp[source] == comp[target]
            why = (
                "every path is blocked by obstacles" if same
                else f"it lies in component {comp[target]}, the start in component {comp[source]}"
            )
            raise UnreachableError(f"node {target} cannot be reached from node {source}: {why}")
        path = [target]
        while path[-1] != source:
            path.append(int(pred[path[-1]]))
        path.reverse()
        return path, float(dist[target])

    def n_components(self) -> int:
        """Number of connected components with the blocked edges left out (as in :meth:`graph`)."""
        return self.dmg.n_components(self.costs)

    def graph(self):
        """The networkx graph with these costs as edge attribute ``cost`` and the edge row as ``index``
        (built once). Blocked edges are left out."""
        if self._graph is None:
            import networkx as nx

            dmg = self.dmg
            g = nx.Graph()
            g.add_nodes_from(range(dmg.n_nodes))
            for i, (u, v) in enumerate(dmg.edges):
                if np.isfinite(self.costs[i]):
                    g.add_edge(int(u), int(v), cost=float(self.costs[i]), index=i)
            self._graph = g
        return self._graph
