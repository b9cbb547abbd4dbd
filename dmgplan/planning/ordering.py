"""Ordered in-hand paths for two grippers (WB Algorithm 1, docs/theory.md#algorithm-1).

``PATHS(n_start, n_goal, m_start, m_goal)`` plans the gripper that moves first (n) with the other
gripper's whole body as an obstacle at ``m_start``, then the second (m) with the first's body at
``n_goal``. ``ORDERED`` tries both orders, and the result is the best of ``ORDERED`` on the targets
as given and swapped: four alternatives in all. They are compared by total cost (path lengths with
obstacle penalties; the paper compares path size, available as ``compare="size"``). A null path
(start = goal) is legal. Objects on the tray stay attached to the obstacle set of the
:class:`~dmgplan.planning.paths.PathFinder` throughout.

A gripper never leaves its own region: given the regions, an assignment that puts a gripper's
target outside its region (the swapped one, unless each target lies in the other gripper's region)
is infeasible and says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from dmgplan.dmg.graph import DMG
from dmgplan.errors import InputError, UnreachableError
from dmgplan.planning.paths import GripperPath, PathFinder

Compare = Literal["cost", "size"]
"""How Algorithm 1 compares alternatives: total cost (lengths with penalties) or size (node count)."""
COMPARES: tuple[str, ...] = get_args(Compare)
"""Names of the comparisons of Algorithm 1."""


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


def _path_avoiding(finder: PathFinder, gripper: int, start: int, goal: int, other) -> GripperPath:
    """Shortest path with the ``other`` gripper's body as an obstacle, checked lazily.

    Penalties only raise costs, so when the shortest path without the obstacle has no edge that
    hits it, that path is also shortest with it; only otherwise is the obstacle attached to the
    whole graph (every nearby edge rechecked) and the path planned again.
    """
    obs = finder.obstacles
    p = finder.path(gripper, start, goal)
    edges = obs.dmg.path_edges(p.nodes) if len(p.nodes) > 1 else np.zeros(0, int)
    if len(edges) == 0 or len(obs.hits_among(other, edges)) == 0:
        return p
    h = obs.add(other)
    try:
        return finder.path(gripper, start, goal)
    finally:
        obs.remove(h)


def paths(finder: PathFinder, first: int, n_start: int, n_goal: int, m_start: int, m_goal: int,
          angles: dict[tuple[int, int], float]) -> list[GripperPath]:
    """``PATHS`` of WB Algorithm 1: the first gripper's path, then the second's.

    Parameters
    ----------
    finder : PathFinder
        Objects on the tray are attached to its obstacle set already; the other gripper is added
        and removed here.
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
    obs = finder.obstacles
    other = obs.gripper_obstacle(m_start, angles[(second, m_start)], f"gripper {second} at node {m_start}")
    pn = _path_avoiding(finder, first, n_start, n_goal, other)
    other = obs.gripper_obstacle(n_goal, angles[(first, n_goal)], f"gripper {first} at node {n_goal}")
    pm = _path_avoiding(finder, second, m_start, m_goal, other)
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


def _alternative(finder: PathFinder, order, starts, targets, angles, regions=None) -> Alternative:
    first, second = order
    why = region_error(finder.dmg, targets, regions)
    if why is not None:
        return Alternative(order, dict(targets), [], why)
    try:
        ps = paths(finder, first, starts[first], targets[first], starts[second], targets[second], angles)
        return Alternative(order, dict(targets), ps)
    except UnreachableError as exc:
        return Alternative(order, dict(targets), [], str(exc))


def find_in_hand_paths(finder: PathFinder, starts: dict[int, int], targets: tuple[int, int],
                       angles: dict[tuple[int, int], float], compare: str = "cost",
                       regions=None) -> tuple[Alternative, list[Alternative]]:
    """WB Algorithm 1: the best of four alternatives (two orders x as-given/swapped targets).

    Parameters
    ----------
    finder : PathFinder
        The path search on the costs of the objects on the tray (and its memos).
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
            alts.append(_alternative(finder, order, starts, tg, angles, regions))
    best = min(alts, key=lambda a: a.key(compare))
    return best, alts
