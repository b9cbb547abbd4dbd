"""Target orientation at a DMG node (WB III-C.1).

The angle at a node is redundant for the balance; :func:`target_angle` picks the angle of the
node's arc that keeps the palm farthest from the tray (WB III-C.1: "maximizes the distance between
the gripper and the edge of the tray"), or the arc's middle.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple, get_args

import numpy as np

from dmgplan.balance.clearance import gripper_clearance
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InputError
from dmgplan.geometry.arcs import TWO_PI, arc_length, arc_middle, full_circle, wrap

AngleRule = Literal["clearance", "middle"]
"""A rule of :func:`target_angle`."""
ANGLE_RULES: tuple[str, ...] = get_args(AngleRule)
"""Rules of :func:`target_angle`."""


# ---------------------------------------------------------------------------- target angle
class TargetAngle(NamedTuple):
    """The orientation chosen at a target node.

    Attributes
    ----------
    angle : float
        Radians, ``[0, 2 pi)``, on the node's arc (:mod:`dmgplan.geometry.frames` convention).
    rule : str
        Rule actually used: ``clearance`` or ``middle`` (``middle`` also when ``clearance`` cannot
        apply: no tray given, or an arc of a single angle).
    clearance_m : float
        Distance (m) of the gripper from the tray (palm and body boxes) and from the obstacles
        (whole gripper) at ``angle``; NaN when not computed; negative when in collision (FCL).
    """

    angle: float
    rule: str
    clearance_m: float


def arc_samples(dmg: DMG, node: int) -> np.ndarray:
    """Angles (rad) sampled along a node's arc at the DMG's angle step, ends included, shape (m,)."""
    s, e = float(dmg.arc_start[node]), float(dmg.arc_end[node])
    L = float(arc_length(s, e))
    step = dmg.resolution.angle_step
    if _full_circle(dmg, node):
        L = TWO_PI - step
    m = max(int(round(L / step)), 0) + 1
    return wrap(s + np.linspace(0.0, L, m)) if m > 1 else np.array([float(wrap(s))])


_SAMPLES: dict[tuple[float, float, float, bool], np.ndarray] = {}


def _arc_samples_kept(dmg: DMG, node: int, full: bool) -> np.ndarray:
    """:func:`arc_samples` (read-only), kept per (arc start, arc end, angle step, full circle): the
    same arcs are sampled at every row of a batch. ``full``: :func:`_full_circle` of the node."""
    key = (float(dmg.arc_start[node]), float(dmg.arc_end[node]), dmg.resolution.angle_step, full)
    th = _SAMPLES.get(key)
    if th is None:
        th = arc_samples(dmg, node)
        th.setflags(write=False)
        if len(_SAMPLES) >= 50_000:
            _SAMPLES.clear()
        _SAMPLES[key] = th
    return th


def _full_circle(dmg: DMG, node: int) -> bool:
    """Whether the gripper is free at every angle at a node: an arc (0, 2 pi) (which wraps to length
    0) or the builder's form of it, every sampled angle free, ``(0, (K - 1) step)``."""
    return full_circle(dmg.arc_start[node], dmg.arc_end[node], dmg.resolution.angle_step)


def target_angle(dmg: DMG, node: int, tray=None, obstacles=None, rule: str = "clearance") -> TargetAngle:
    """Gripper orientation at a target node (WB III-C.1; docs/theory.md#target-angle).

    Any angle of the node's arc balances equally; the paper keeps the gripper farthest from the
    tray's edge.

    - ``clearance`` (default): among the arc sampled at the DMG's angle step (ends included), the
      angle of largest :func:`gripper_clearance` -- the palm's distance from the tray material and
      the gripper's from the obstacles. On a straight edge this is the direction normal to the edge.
      Ties (within 1e-6 m) go to the angle nearest the arc's middle.
    - ``middle``: the arc's middle (:func:`dmgplan.geometry.arcs.arc_middle`).

    Parameters
    ----------
    dmg : DMG
    node : int
    tray : Tray, optional
        Required by ``clearance``; without it ``middle`` is used (and reported).
    obstacles : sequence of Obstacle or fcl.CollisionObject, optional
        E.g. the other gripper at its pose, objects on the tray.
    rule : str
        ``clearance`` or ``middle``.

    Returns
    -------
    TargetAngle
        ``(angle, rule, clearance_m)``; ``rule`` says which rule was actually applied.
    """
    first, _, _ = _first_angle(dmg, node, tray, obstacles, rule)
    return first


def _first_angle(dmg: DMG, node: int, tray, obstacles, rule: str):
    """:func:`target_angle`'s choice, with the arc samples (m,) and their clearances (m,) when
    the ``clearance`` rule computed them (else None)."""
    if rule not in ANGLE_RULES:
        raise InputError(f"unknown target-angle rule {rule!r}; choose one of {', '.join(ANGLE_RULES)}")
    node = dmg.node_id(node)
    full = _full_circle(dmg, node)
    mid = float(arc_middle(dmg.arc_start[node], dmg.arc_end[node])) if not full else float(wrap(dmg.arc_start[node] + math.pi))
    th = _arc_samples_kept(dmg, node, full)
    if rule == "middle" or tray is None or len(th) < 2:
        clr = float(gripper_clearance(dmg, node, [mid], tray, obstacles)[0]) if tray is not None else math.nan
        return TargetAngle(mid, "middle", clr), th, None
    clr = gripper_clearance(dmg, node, th, tray, obstacles)
    best = np.nanmax(clr)
    ok = np.flatnonzero(clr >= best - 1e-6)
    off = np.abs(wrap(th[ok] - mid + math.pi) - math.pi)
    i = int(ok[np.argmin(off)])
    return TargetAngle(float(th[i]), "clearance", float(clr[i])), th, clr


def ranked_angles(dmg: DMG, node: int, tray, obstacles=None, rule: str = "clearance", limit: int = 4) -> list[TargetAngle]:
    """Orientations at a node to try in turn: :func:`target_angle`'s first, then the other angles of
    the arc that are clear of the tray and the ``obstacles``, by decreasing clearance.

    Parameters
    ----------
    limit : int
        Number of angles returned at most (>= 1).

    Returns
    -------
    list of TargetAngle
    """
    first, th, clr = _first_angle(dmg, node, tray, obstacles, rule)
    out = [first]
    if tray is None or len(th) < 2 or limit <= 1:
        return out
    if clr is None:  # the middle rule: the other angles still go by clearance
        clr = gripper_clearance(dmg, dmg.node_id(node), th, tray, obstacles)
    for i in np.argsort(-clr, kind="stable"):
        if len(out) >= limit or not clr[i] > 0:
            break
        if abs(float(wrap(th[i] - first.angle + math.pi)) - math.pi) > 1e-9:
            out.append(TargetAngle(float(th[i]), "clearance", float(clr[i])))
    return out
