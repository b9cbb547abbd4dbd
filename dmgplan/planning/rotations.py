"""Rotation directions: one motion turning either way round at the nodes free at every angle.

A gripper turns in place at its start, between slides and at its target. At a node whose arc is
the full circle (:func:`dmgplan.planning.trajectory.free_all_round`) the turn may go either way;
:func:`dmgplan.planning.motion.choose_motion` takes the shorter way and turns the other way only to
get clear of a collision. A caller that ranks motions by what the planner does not know (a robot's
joint limits, :mod:`dmgplan.robot.reach`) gets here every combination of directions of one motion
(:func:`direction_variants`), each swept whole (:func:`dmgplan.planning.sweep.motion_hits`), and
the turns of each (:func:`motion_turns`) to record which way they go.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import Any

from dmgplan.planning.motion import Motion
from dmgplan.planning.sweep import motion_hits
from dmgplan.planning.trajectory import free_all_round

MAX_VARIANTS = 16
"""Direction combinations looked at per motion (the motion's own included): the fewest reversed turns first."""


@dataclass(frozen=True)
class Turn:
    """An in-place rotation of a motion.

    Attributes
    ----------
    gripper : int
    node : int
        The node it turns at.
    turn_rad : float
        Signed rotation about the node's normal (rad; positive counter-clockwise).
    free : bool
        The node is free at every angle: the turn could go the other way round.
    """

    gripper: int
    node: int
    turn_rad: float
    free: bool

    def to_dict(self) -> dict[str, Any]:
        return {"gripper": self.gripper, "node": self.node, "turn_rad": self.turn_rad,
                "direction": "counter-clockwise" if self.turn_rad > 0 else "clockwise",
                "long_way": abs(self.turn_rad) > math.pi}


def motion_turns(planner, motion: Motion) -> list[Turn]:
    """The in-place rotations of ``motion``, in execution order."""
    return [Turn(g, int(s.node), float(s.dtheta), free_all_round(planner.dmg, s.node))
            for g, segs in motion.segments for s in segs if s.kind == "rotate"]


def _reversed(motion: Motion, which: frozenset[int]) -> list:
    """``motion``'s segments with the rotations numbered ``which`` (execution order) turned the other way."""
    out, k = [], 0
    for g, segs in motion.segments:
        new = []
        for s in segs:
            if s.kind == "rotate":
                if k in which:
                    s = dataclasses.replace(s, dtheta=s.dtheta - math.copysign(2 * math.pi, s.dtheta), duration=0.0)
                k += 1
            new.append(s)
        out.append((g, new))
    return out


def direction_variants(planner, motion: Motion, start_pose: dict, objects, limit: int = MAX_VARIANTS) -> list[Motion]:
    """``motion`` and the same paths and final angles turning the other way round at free nodes.

    Every combination of directions of the rotations at nodes free at every angle, fewest reversed
    first, at most ``limit`` of them (``motion`` itself the first); each swept whole with the objects
    and the other gripper. A variant is kept when it hits no more than ``motion`` does and no
    rotation or rest pose of it is blocked (so a collision-free motion gets collision-free variants
    only).

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
    motion : Motion
        The motion :func:`~dmgplan.planning.motion.choose_motion` chose (not changed).
    start_pose : dict
        ``gripper -> (position (3,), normal (3,), width, angle)`` before anything moves.
    objects : sequence of Obstacle

    Returns
    -------
    list of Motion
        ``motion`` first, then the kept variants.
    """
    free = [k for k, t in enumerate(motion_turns(planner, motion)) if t.free]
    combos = (frozenset(c) for r in range(1, len(free) + 1) for c in itertools.combinations(free, r))
    out = [motion]
    geom = planner.obstacles.geometry
    for which in itertools.islice(combos, max(limit - 1, 0)):
        segs = _reversed(motion, which)
        hits = motion_hits(geom, segs, start_pose, objects)
        m = Motion(list(motion.paths), dict(motion.goal_angles), segs, hits)
        if len(hits) <= len(motion.hits) and not m.rotation_blocked:
            out.append(m)
    return out
