"""One gripper's in-hand path on a DMG, around obstacles (the building block of WB Algorithm 1).

:func:`plan_inhand_path` puts the obstacles in a cost overlay of the DMG
(:class:`~dmgplan.dmg.overlay.ObstacleSet`: edges whose slide sweeps the gripper body through an
obstacle are penalised or blocked), runs Dijkstra from one node to another on the overlay's costs
and reports which edges of the path were penalised and by which obstacle. The DMG is only read.
The gripper whose body is checked is the one the DMG was built for (its ``meta``), unless one is
given.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmgplan.core.schemas import PATH as PATH_SCHEMA
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.overlay import DEFAULT_FACTOR, ObstacleSet
from dmgplan.dmg.search import PathSearch
from dmgplan.errors import InputError
from dmgplan.model.gripper import GripperModel, load_gripper

LOG = logging.getLogger("dmgplan")

__all__ = ["InHandPath", "dmg_gripper", "plan_inhand_path"]


def dmg_gripper(dmg: DMG, gripper: GripperModel | str | None = None) -> GripperModel:
    """The gripper model to check a DMG's slides with.

    Parameters
    ----------
    dmg : DMG
    gripper : GripperModel, str or None
        A model, a gripper YAML path / bundled name, or None for the model recorded in the DMG's
        ``meta["gripper"]`` (the bundled ``yumi`` when the DMG records none, e.g. an imported one).
    """
    if isinstance(gripper, GripperModel):
        return gripper
    if gripper is not None:
        return load_gripper(gripper)
    rec = (dmg.meta or {}).get("gripper") or {}
    if not rec:
        LOG.warning("the DMG records no gripper model; checking obstacles with the bundled 'yumi' gripper")
        return load_gripper("yumi")
    return GripperModel.from_dict(rec, source="the DMG's gripper")


@dataclass
class InHandPath:
    """A one-gripper path on a DMG.

    Attributes
    ----------
    nodes : list of int
        Node ids from start to goal (one node for a null path).
    edges : ndarray of int
        Edge rows of the DMG along the path, shape (len(nodes) - 1,).
    cost : float
        Sum of the current (obstacle-raised) edge costs.
    length : float
        Sum of the edge lengths (m, plus the rotation term if the DMG has one), without penalties.
    penalised : dict {int: list of str}
        Edges of the path whose cost obstacles raised -> the obstacles' names.
    costs : ndarray
        Cost of each path edge, shape (len(nodes) - 1,).
    obstacles : list of dict
        Specs of the obstacles that were attached.
    factor : float
    block : bool
    gripper : str or None
        Name of the gripper model used for the obstacle checks (None without obstacles).
    """

    nodes: list[int]
    edges: np.ndarray
    cost: float
    length: float
    penalised: dict[int, list[str]]
    costs: np.ndarray
    obstacles: list[dict] = field(default_factory=list)
    factor: float = DEFAULT_FACTOR
    block: bool = False
    gripper: str | None = None

    def to_dict(self, dmg: DMG) -> dict[str, Any]:
        """JSON form (schema ``dmgplan.path/1``): the DMG's tray record, nodes, positions, arcs, edges (with costs and obstacles), length_m, cost, penalised_edges."""
        n = self.nodes
        edges = []
        for k, e in enumerate(self.edges.tolist()):
            ed = {"index": int(e), "u": int(n[k]), "v": int(n[k + 1]), "length_m": float(dmg.lengths[e]),
                  "cost": float(self.costs[k]), "penalised_by": self.penalised.get(int(e), [])}
            if np.isfinite(dmg.edge_angles[e]):
                ed["angle_rad"] = float(dmg.edge_angles[e])
            edges.append(ed)
        tray = dmg.meta.get("tray") if isinstance(dmg.meta.get("tray"), dict) else None
        out = {
            "schema": PATH_SCHEMA,
            **({"tray": dict(tray)} if tray else {}),
            "from": int(n[0]),
            "to": int(n[-1]),
            "nodes": [int(i) for i in n],
            "positions": dmg.positions[n].tolist(),
            "normals": dmg.normals[n].tolist(),
            "arcs": [[float(dmg.arc_start[i]), float(dmg.arc_end[i])] for i in n],
            "steps": len(n) - 1,
            "length_m": float(self.length),
            "cost": float(self.cost),
            "edges": edges,
            "penalised_edges": {str(e): names for e, names in self.penalised.items()},
            "obstacles": self.obstacles,
            "penalty": {"factor": self.factor, "block": self.block},
            "gripper": self.gripper,
            "dmg_identity": dmg.identity(),
        }
        if dmg.labels is not None:
            out["labels"] = [dmg.labels[i] for i in n]
        return out


def plan_inhand_path(dmg: DMG, source: int | str, target: int | str, obstacles: Iterable[Obstacle] = (),
                     gripper: GripperModel | str | None = None, factor: float = DEFAULT_FACTOR,
                     block: bool = False) -> InHandPath:
    """Shortest in-hand path of one gripper from ``source`` to ``target``, around obstacles.

    Parameters
    ----------
    dmg : DMG
        Only read (the obstacles' costs are an overlay of this call's).
    source, target : int or str
        Node ids or labels (``"sv:ac"``), see :meth:`DMG.node_id`.
    obstacles : iterable of Obstacle
        Boxes, meshes or gripper bodies in the tray frame.
    gripper : GripperModel, str or None
        The sliding gripper (see :func:`dmg_gripper`); only used when there are obstacles.
    factor : float
        Cost multiplier of an edge whose slide hits an obstacle (>= 1).
    block : bool
        Block such edges (infinite cost) instead.

    Returns
    -------
    InHandPath

    Raises
    ------
    InputError
        Unknown node reference, bad factor.
    UnreachableError
        No path (another component, or every path blocked); the message names the target and why.
    """
    if not (math.isfinite(factor) and factor >= 1.0):
        raise InputError(f"penalty factor must be a number >= 1, got {factor}")
    s, t = dmg.node_id(source), dmg.node_id(target)
    obstacles = list(obstacles)
    oset = None
    model = None
    search = PathSearch(dmg)
    if obstacles:
        model = dmg_gripper(dmg, gripper)
        oset = ObstacleSet(dmg, model, factor=factor, block=block)
        for ob in obstacles:
            oset.add(ob)
        search = oset.search
    nodes, cost = search.shortest_path(s, t)
    rows = dmg.path_edges(nodes) if len(nodes) > 1 else np.zeros(0, dtype=int)
    costs = search.costs[rows].copy()
    penal = oset.penalised(rows) if oset is not None else {}
    return InHandPath(
        nodes=nodes, edges=rows, cost=cost, length=dmg.path_length(nodes), penalised=penal, costs=costs,
        obstacles=[ob.spec for ob in obstacles], factor=float(factor), block=bool(block),
        gripper=model.name if model is not None else None,
    )
