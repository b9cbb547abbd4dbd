"""Obstacle costs on a DMG: an overlay of edge costs, raised (or blocked) where a slide hits an obstacle.

The DMG is never written: an :class:`ObstacleSet` holds its own cost array (read-only, replaced on
every change), starting from the DMG's base costs, and hands it to the path search
(:attr:`ObstacleSet.search`, a :class:`dmgplan.dmg.search.PathSearch`). Adding or removing an
obstacle rechecks only the edges whose slide samples' bounds overlap it
(:class:`dmgplan.dmg.samples.SlideSamples`); the graph is never rebuilt.

Costs: ``cost = base_cost * factor`` for a penalised edge (``factor`` default 1000), or ``inf`` when
blocking. The penalty lets a path go through when nothing else exists, and the planner reports
which edges of a path were penalised and by which obstacle.
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.dmg.collision import GripperGeometry
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.samples import SlideSamples
from dmgplan.dmg.search import PathSearch
from dmgplan.errors import InputError
from dmgplan.model.gripper import GripperModel

DEFAULT_FACTOR = 1000.0
"""Default multiplier of the length of an edge whose slide hits an obstacle."""


class ObstacleSet:
    """Obstacles on a DMG and the edge costs they make (the DMG itself is only read).

    Parameters
    ----------
    dmg : DMG
        Read, never written: the costs live in :attr:`costs`.
    gripper : GripperModel
        The sliding gripper (its whole body is checked).
    factor : float
        Cost multiplier of a penalised edge.
    block : bool
        Block (infinite cost) instead of penalising.
    samples : SlideSamples, optional
        Precomputed slide samples of this DMG and gripper.

    Attributes
    ----------
    costs : ndarray, shape (E,)
        The edge costs under the attached obstacles (read-only; a new array after every change).
    """

    def __init__(self, dmg: DMG, gripper: GripperModel, factor: float = DEFAULT_FACTOR, block: bool = False,
                 samples: SlideSamples | None = None):
        if not (math.isfinite(factor) and factor >= 1.0):
            raise InputError(f"penalty factor must be a number >= 1, got {factor}")
        self.dmg = dmg
        self.factor = float(factor)
        self.block = bool(block)
        self.samples = samples or SlideSamples(dmg, gripper)
        self._hits: dict[int, tuple[Obstacle, np.ndarray]] = {}
        self._count = np.zeros(dmg.n_edges, dtype=int)
        self._next = 0
        self._memo: dict[str, np.ndarray] = {}
        self._edge_memo: dict[str, dict[int, bool]] = {}  # per obstacle state: edge -> hit (lazy checks)
        self._grippers: dict[tuple, Obstacle] = {}  # gripper bodies by (node, angle, name)
        self._keys: dict[int, tuple] = {}  # handle -> geometry key (cost_key)
        self.costs: np.ndarray = dmg.base_costs
        self._search: PathSearch | None = None

    @property
    def search(self) -> PathSearch:
        """The path search on the current :attr:`costs` (made once per obstacle state)."""
        if self._search is None:
            self._search = PathSearch(self.dmg, self.costs)
        return self._search

    @property
    def geometry(self) -> GripperGeometry:
        """FCL geometry of the sliding gripper (to build gripper obstacles)."""
        return self.samples.geom

    def add(self, obstacle: Obstacle) -> int:
        """Add an obstacle; returns a handle for :meth:`remove`. Rechecks only nearby edges.

        The edges hit by a box or gripper obstacle are remembered by its geometry, so adding the
        same obstacle again (Algorithm 1 does) costs nothing.
        """
        key = self._key(obstacle)
        if key is not None and key in self._memo:
            hit = self._memo[key]
        else:
            hit = self.samples.edges_hitting(obstacle)
            if key is not None:
                self._memo[key] = hit
        h = self._next
        self._next += 1
        self._hits[h] = (obstacle, hit)
        np.add.at(self._count, hit, 1)
        self._apply(hit)
        return h

    def remove(self, handle: int) -> None:
        """Remove an obstacle by handle; its edges get their previous cost back exactly."""
        if handle not in self._hits:
            raise KeyError(f"no obstacle with handle {handle}")
        _, hit = self._hits.pop(handle)
        self._keys.pop(handle, None)
        np.subtract.at(self._count, hit, 1)
        self._apply(hit)

    @staticmethod
    def _key(obstacle: Obstacle) -> str | None:
        """Geometry key of a box or gripper obstacle (its spec without the name); None for meshes."""
        if obstacle.kind not in ("box", "gripper"):
            return None
        import json

        return json.dumps({k: v for k, v in obstacle.spec.items() if k != "name"}, sort_keys=True)

    def hits_among(self, obstacle: Obstacle, edges) -> np.ndarray:
        """Which of ``edges`` the obstacle hits (sorted ids), without attaching it.

        Answers are remembered per obstacle geometry and edge, so asking again about the same
        edges (Algorithm 1's lazy checks, every row of a batch) costs nothing.
        """
        edges = np.asarray(edges, dtype=int)
        key = self._key(obstacle)
        if key is None:
            return self.samples.edges_hitting(obstacle, edges)
        if key in self._memo:
            return np.intersect1d(self._memo[key], edges)
        known = self._edge_memo.setdefault(key, {})
        unknown = [int(e) for e in edges if int(e) not in known]
        if unknown:
            hit = set(self.samples.edges_hitting(obstacle, unknown).tolist())
            for e in unknown:
                known[e] = e in hit
        return np.array(sorted({int(e) for e in edges if known[int(e)]}), dtype=int)

    def state(self) -> tuple[int, ...]:
        """Handles of the attached obstacles: equal states mean equal edge costs (handles are never
        reused)."""
        return tuple(self._hits)

    def cost_key(self, names: bool = False) -> tuple:
        """What the edge costs depend on: the attached obstacles' geometry keys (a mesh obstacle,
        which has none, by its handle). Equal keys mean equal edge costs, whatever the handles, so
        results computed on the costs (shortest-path trees) can be reused when the same obstacles
        are attached again. ``names``: the obstacles' names too (for results that report them)."""
        key = self._keys
        out = []
        for h, (obstacle, _) in self._hits.items():
            if h not in key:
                g = self._key(obstacle)
                key[h] = ("g", g) if g is not None else ("h", str(h))
            out.append(key[h] + ((obstacle.name,) if names else ()))
        return tuple(sorted(set(out)))

    def clear(self) -> None:
        """Remove every obstacle."""
        for h in list(self._hits):
            self.remove(h)

    def _apply(self, edges: np.ndarray) -> None:
        """Recompute the costs of ``edges`` from the base costs and the obstacles hitting them."""
        costs = self.costs.copy()
        base = self.dmg.base_costs[edges]
        hit = self._count[edges] > 0
        raised = np.inf if self.block else base * self.factor
        costs[edges] = np.where(hit, raised, base)
        costs.setflags(write=False)
        self.costs = costs
        self._search = None

    def penalised(self, edges=None) -> dict[int, list[str]]:
        """Penalised edges (all, or among ``edges``) -> names of the obstacles they hit."""
        out: dict[int, list[str]] = {}
        want = None if edges is None else set(int(e) for e in edges)
        for obstacle, hit in self._hits.values():
            for e in hit.tolist():
                if want is None or e in want:
                    out.setdefault(e, []).append(obstacle.name)
        return dict(sorted(out.items()))

    def obstacles(self) -> list[Obstacle]:
        """The obstacles currently attached."""
        return [o for o, _ in self._hits.values()]

    def gripper_obstacle(self, node: int, theta: float, name: str) -> Obstacle:
        """The sliding gripper's body standing at DMG ``node`` with angle ``theta``, as an obstacle
        (built once per node, angle and name, then reused: obstacles are never modified)."""
        key = (int(node), float(theta), name)
        cache = self._grippers
        if key not in cache:
            d = self.dmg
            cache[key] = Obstacle.gripper(self.geometry, d.positions[node], d.normals[node], d.widths[node], theta, name)
        return cache[key]
