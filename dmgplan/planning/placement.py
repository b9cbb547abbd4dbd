"""Doing a needed rotation at another node of the path (docs/theory.md#collision-free-motion).

A gripper's path turns in place where its slide angle changes: at its start (from the start angle
to the first slide's), between slides and at its target (to the target angle). When such a turn
hits an object or the other gripper, the same change of angle can often be made at another node of
the path instead: earlier (the slides in between then run at the angle the turn went to) or later
(they keep the angle it came from). The slides in between are the same edges at another angle, so
the move is only offered where that angle is tray-safe all along them:

- it lies in the arc of every node from the turn's node to the new one (the DMG's own rule for a
  slide between two nodes, WB III-C.2); the new turn then starts and ends on its node's arc and
  turns inside it (:func:`dmgplan.planning.trajectory.path_segments`);
- the gripper body at that angle clears the tray at both ends and every ``slide_step`` in between
  of each re-angled edge (FCL, the build's check of a slide; memoised per edge and angle).

Whether the moved motion is clear of the objects and the other gripper is the caller's check of
the whole motion (:func:`dmgplan.planning.sweep.motion_hits`). :func:`moves` generates the
alternatives of one blocked turn, nearest node first, lazily.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from dmgplan.dmg.collision import tray_object
from dmgplan.dmg.graph import interpolate_contact
from dmgplan.geometry.arcs import arc_contains
from dmgplan.planning.trajectory import free_all_round


@dataclass(frozen=True)
class Move:
    """A turn done at another node of a gripper's path.

    Attributes
    ----------
    gripper : int
    from_node, to_node : int
        Where the path turned, and where it turns instead.
    angle : float
        Slide angle (rad) of the edges in between.
    slide_angles : dict {int: float}
        Every re-angled edge of the path (by position, as
        :func:`~dmgplan.planning.trajectory.path_segments` takes them), earlier moves included.
    """

    gripper: int
    from_node: int
    to_node: int
    angle: float
    slide_angles: dict

    def to_dict(self) -> dict:
        return {"gripper": self.gripper, "from_node": self.from_node, "to_node": self.to_node,
                "slide_angle_rad": self.angle, "edges": len(self.slide_angles)}


def angle_profile(dmg, nodes: list[int], start_angle: float, goal_angle: float, edge_angles,
                  slide_angles: dict) -> list[float]:
    """Angles ``phi_0 .. phi_{k+1}`` (rad) of a path of ``k`` edges: the start angle, each edge's slide
    angle (``slide_angles`` first) and the goal angle. The path turns at node ``m`` from ``phi_m`` to
    ``phi_{m+1}``."""
    out = [float(start_angle)]
    for m, (a, b) in enumerate(zip(nodes[:-1], nodes[1:])):
        out.append(float(slide_angles[m]) if m in slide_angles else float(edge_angles[dmg.edge_index(a, b)]))
    out.append(float(goal_angle))
    return out


def _on_arc(dmg, node: int, angle: float) -> bool:
    return free_all_round(dmg, node) or bool(arc_contains(dmg.arc_start[node], dmg.arc_end[node], angle))


def _tray_clear(planner, a: int, b: int, angle: float) -> bool:
    """The gripper body at ``angle`` clear of the tray along the slide ``a -> b`` (ends included)."""
    memo = planner.slide_tray_clear
    key = (min(a, b), max(a, b), round(float(angle), 12))
    if key not in memo:
        d = planner.dmg
        P, N, W = d.positions, d.normals, d.widths
        n = max(int(math.ceil(float(np.linalg.norm(P[b] - P[a])) / d.resolution.slide_step - 1e-9)), 1)
        s = np.linspace(0.0, 1.0, n + 1)
        p, nn, w = interpolate_contact(P[a], P[b], N[a], N[b], W[a], W[b], s)
        geom = planner.obstacles.geometry
        hit = geom.poses_collide(p, nn, w, None, tray_object(planner.tray.mesh), thetas=np.full(n + 1, float(angle)))
        memo[key] = not bool(np.any(hit))
    return memo[key]


def slide_allowed(planner, a: int, b: int, angle: float) -> bool:
    """Whether the edge ``a -> b`` may be slid at ``angle`` (rad): on both nodes' arcs, and clear of
    the tray all along."""
    d = planner.dmg
    return _on_arc(d, a, angle) and _on_arc(d, b, angle) and _tray_clear(planner, a, b, angle)


def _moved(planner, nodes, phis, j: int, i: int, slide_angles: dict) -> dict | None:
    """``slide_angles`` with the turn at path position ``j`` moved to position ``i``; None when the
    angle does not suit an edge in between (arcs, tray)."""
    d = planner.dmg
    angle, edges = (phis[j + 1], range(i, j)) if i < j else (phis[j], range(j, i))
    out = dict(slide_angles)
    for m in edges:
        a, b = nodes[m], nodes[m + 1]
        if not (_on_arc(d, a, angle) and _on_arc(d, b, angle)):
            return None
        if abs(phis[m + 1] - angle) > 1e-12 and not _tray_clear(planner, a, b, angle):
            return None
        out[m] = angle
    return out


def moves(planner, gripper: int, nodes: list[int], start_angle: float, goal_angle: float, node: int,
          slide_angles: dict | None = None) -> Iterator[Move]:
    """The ways to make the turn at ``node`` of a gripper's path at another node, nearest first
    (the earlier node first at equal distance).

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
        Its DMG, tray, gripper geometry and slide angles.
    gripper : int
    nodes : list of int
        The gripper's node path.
    start_angle, goal_angle : float
        Its angles (rad) at the first and last node.
    node : int
        The node of the blocked turn.
    slide_angles : dict or None
        Edges already re-angled (earlier moves).

    Yields
    ------
    Move
        Each changes the slide angle of the edges between ``node`` and the new node; a direction
        ends at the first edge the angle does not suit (farther moves re-angle it too).
    """
    if node not in nodes or len(nodes) < 2:
        return
    base = dict(slide_angles or {})
    phis = angle_profile(planner.dmg, nodes, start_angle, goal_angle, planner.obstacles.samples.angles, base)
    j = nodes.index(node)
    if abs(phis[j] - phis[j + 1]) < 1e-12:
        return
    open_dir = {-1: True, 1: True}
    for dist in range(1, len(nodes)):
        for sign in (-1, 1):
            i = j + sign * dist
            if not open_dir[sign] or not 0 <= i < len(nodes):
                continue
            out = _moved(planner, nodes, phis, j, i, base)
            if out is None:
                open_dir[sign] = False
                continue
            yield Move(gripper, int(node), int(nodes[i]), phis[j + 1] if i < j else phis[j], out)
