"""Collision check of a whole two-gripper motion: every slide and every in-place rotation.

The edge costs of a DMG (:mod:`dmgplan.dmg.obstacles`) only check slides at the edge's angle. A
plan also turns the grippers in place -- from the start angle to the first slide's angle, between
slides, and from the last slide to the target angle -- and ends with both grippers at rest. This
module samples every segment of a motion densely (at most :data:`SWEEP_STEP` along a slide and
:data:`SWEEP_ANGLE` per rotation, both ends included) and checks the moving gripper's whole body
(the DMG's gripper model, FCL) against every object and against the other gripper's body at its
pose at that moment; the final rest poses are checked too. A hit names the segment, the gripper,
the node (rotations) and the obstacle.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from dmgplan.dmg.collision import GripperGeometry
from dmgplan.dmg.graph import interpolate_contact
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.geometry.arcs import wrap
from dmgplan.geometry.vectors import unit_fractions

SWEEP_STEP = 1e-3
"""Largest distance (m) between checked poses along a slide."""

SWEEP_ANGLE = math.radians(1.0)
"""Largest rotation (rad) between checked poses of an in-place rotation."""


@dataclass
class SweepHit:
    """A pose of a motion where a gripper's body intersects something.

    Attributes
    ----------
    segment : int
        Index of the segment in execution order (-1: the final rest poses).
    gripper : int
        The gripper whose body hits.
    kind : str
        ``slide``, ``rotate`` or ``rest``.
    node : int or None
        The node a rotation turns at.
    obstacle : str
        Name of the object or ``gripper k``.
    position : list of float
        Contact (m) of the hitting pose.
    angle : float
        Orientation (rad) of the hitting pose.
    """

    segment: int
    gripper: int
    kind: str
    node: int | None
    obstacle: str
    position: list
    angle: float

    def describe(self) -> str:
        """One line: which gripper, doing what, hits which obstacle."""
        what = {"slide": "sliding", "rotate": f"turning in place at node {self.node}", "rest": "at rest"}[self.kind]
        return (f"gripper {self.gripper} {what} hits {self.obstacle} at angle {math.degrees(self.angle):.1f} deg, "
                f"contact {np.round(self.position, 4).tolist()} m")

    def to_dict(self) -> dict:
        return {"segment": self.segment, "gripper": self.gripper, "kind": self.kind, "node": self.node,
                "obstacle": self.obstacle, "position": list(map(float, self.position)), "angle_rad": float(self.angle)}


def segment_poses(seg, step: float = SWEEP_STEP, angle_step: float = SWEEP_ANGLE):
    """Poses along one segment, both ends included, at most ``step`` (m) / ``angle_step`` (rad) apart.

    Parameters
    ----------
    seg : dmgplan.planning.trajectory.Segment

    Returns
    -------
    points : ndarray, shape (n, 3)
    normals : ndarray, shape (n, 3)
    widths : ndarray, shape (n,)
    thetas : ndarray, shape (n,)
        Read-only, and shared by the calls for the same segment (kept per end poses and steps).
    """
    p0, n0 = np.asarray(seg.p0, float), np.asarray(seg.n0, float)
    if seg.kind == "slide":
        p1, n1 = np.asarray(seg.p1, float), np.asarray(seg.n1, float)
        key = ("slide", p0.tobytes(), p1.tobytes(), n0.tobytes(), n1.tobytes(), float(seg.w0), float(seg.w1),
               float(seg.theta0), float(step))
    else:
        key = (seg.kind, p0.tobytes(), n0.tobytes(), float(seg.w0), float(seg.theta0), float(seg.dtheta),
               float(angle_step))
    hit = _POSES.get(key)
    if hit is None:
        if len(_POSES) >= _POSES_MAX:
            _POSES.clear()
        hit = _POSES[key] = _segment_poses(seg, step, angle_step)
        for a in hit:
            a.setflags(write=False)
    return hit


_POSES: dict[tuple, tuple] = {}
"""Memo of :func:`segment_poses` by the segment's end poses and the steps (read-only arrays): the
motions of a batch's rows share most of their slides and turns."""

_POSES_MAX = 4096


def _segment_poses(seg, step: float, angle_step: float):
    if seg.kind == "slide":
        n = max(int(math.ceil(float(np.linalg.norm(seg.p1 - seg.p0)) / step)), 1)
        s = unit_fractions(n)
        p, nn, w = interpolate_contact(seg.p0, seg.p1, seg.n0, seg.n1, seg.w0, seg.w1, s)
        return p, nn, w, np.full(n + 1, float(seg.theta0))
    n = max(int(math.ceil(abs(seg.dtheta) / angle_step)), 1)
    th = wrap(seg.theta0 + np.linspace(0.0, seg.dtheta, n + 1))
    return (np.repeat(seg.p0[None], n + 1, 0), np.repeat(seg.n0[None], n + 1, 0),
            np.full(n + 1, float(seg.w0)), np.asarray(th, float))


_MEMO: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Per gripper geometry: its reach per width and its bodies at poses (obstacles are never modified)."""

_MEMO_MAX = 20_000


def _memo(geom: GripperGeometry) -> dict:
    m = _MEMO.get(geom)
    if m is None:
        m = _MEMO[geom] = {"reach": {}, "body": {}}
    return m


def _reach(geom: GripperGeometry, widths) -> float:
    """Radius (m) of a sphere about the contact that holds the gripper body at these widths."""
    memo = _memo(geom)["reach"]
    r = 0.0
    wr = np.round(np.asarray(widths, float), 6)
    lo, hi = float(wr.min()), float(wr.max())
    for w in ([lo] if lo == hi else np.unique(wr).tolist()):
        rw = memo.get(w)
        if rw is None:
            rw = 0.0
            for _, c, s in geom.gripper.boxes_at(float(w)):
                rw = max(rw, float(np.linalg.norm(c) + 0.5 * np.linalg.norm(s)))
            memo[w] = rw
        r = max(r, rw)
    return r


def gripper_body(geom: GripperGeometry, position, normal, width: float, theta: float, name: str) -> Obstacle:
    """:meth:`Obstacle.gripper` at a pose, built once per pose and name and then shared (a motion
    check asks for the other gripper's body at every segment, a batch at the same start poses)."""
    p = np.asarray(position, float)
    n = np.asarray(normal, float)
    key = (p.tobytes(), n.tobytes(), float(width), float(theta), name)
    bodies = _memo(geom)["body"]
    ob = bodies.get(key)
    if ob is None:
        if len(bodies) >= _MEMO_MAX:
            bodies.clear()
        ob = bodies[key] = Obstacle.gripper(geom, p, n, width, theta, name)
    return ob


def first_hit(geom: GripperGeometry, points, normals, widths, thetas, obstacles) -> tuple[int, str] | None:
    """The first pose (index) whose gripper body intersects one of ``obstacles``, and its name.

    A bounding-sphere broadphase, then FCL on every pose (:meth:`GripperGeometry.poses_collide`
    with full transforms). Answers are kept per poses and obstacles (obstacles are never
    modified), so that the motions a planner tries one after another -- which share most of their
    segments -- sweep each segment once.
    """
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (points, normals, widths, thetas)]
    key = (*(a.tobytes() for a in arrays), tuple(id(ob) for ob in obstacles))
    memo = _memo(geom).setdefault("hits", {})
    hit = memo.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[1], obstacles)):
        return hit[0]
    if len(memo) >= _MEMO_MAX:
        memo.clear()
    out = _first_hit(geom, *arrays, obstacles)
    memo[key] = (out, tuple(obstacles))
    return out


def _first_hit(geom: GripperGeometry, points, normals, widths, thetas, obstacles) -> tuple[int, str] | None:
    pts = np.asarray(points, float)
    r = _reach(geom, widths)
    lo, hi = pts.min(axis=0) - r, pts.max(axis=0) + r
    best: tuple[int, str] | None = None
    for ob in obstacles:
        if np.any(hi < ob.lo) or np.any(lo > ob.hi):
            continue
        for o in ob.objs:
            hits = geom.poses_collide(pts, normals, widths, None, o, thetas=thetas)
            if hits.any():
                i = int(np.argmax(hits))
                if best is None or i < best[0]:
                    best = (i, ob.name)
    return best


def motion_hits(geom: GripperGeometry, segments_by_gripper, start_pose: dict, objects=(),
                step: float = SWEEP_STEP, angle_step: float = SWEEP_ANGLE, stop_first: bool = False) -> list[SweepHit]:
    """Every segment of a two-gripper motion (and the final rest poses) that collides.

    Parameters
    ----------
    geom : GripperGeometry
        The grippers' model (both grippers use the DMG's model).
    segments_by_gripper : list of (gripper, list of Segment)
        In execution order (as :func:`dmgplan.planning.trajectory.time_plan` takes them).
    start_pose : dict
        ``gripper -> (position (3,), normal (3,), width, angle)`` before anything moves.
    objects : sequence of Obstacle
        Objects on the tray.
    stop_first : bool
        Return after the first colliding segment.

    Returns
    -------
    list of SweepHit
        At most one per segment (its first colliding pose), in execution order.
    """
    pose = {g: (np.asarray(p, float), np.asarray(n, float), float(w), float(a)) for g, (p, n, w, a) in start_pose.items()}
    objects = list(objects)
    hits: list[SweepHit] = []
    k = 0
    for g, segs in segments_by_gripper:
        for seg in segs:
            other = 3 - g
            body = gripper_body(geom, *pose[other], name=f"gripper {other}")
            P, N, W, T = segment_poses(seg, step, angle_step)
            h = first_hit(geom, P, N, W, T, [*objects, body])
            if h is not None:
                i, name = h
                hits.append(SweepHit(k, g, seg.kind, getattr(seg, "node", None), name, P[i].tolist(), float(T[i])))
                if stop_first:
                    return hits
            pose[g] = (P[-1], N[-1], float(W[-1]), float(T[-1]))
            k += 1
    for g in (1, 2):
        body = gripper_body(geom, *pose[3 - g], name=f"gripper {3 - g}")
        p, n, w, a = pose[g]
        h = first_hit(geom, p[None], n[None], np.array([w]), np.array([a]), [*objects, body])
        if h is not None:
            hits.append(SweepHit(-1, g, "rest", None, h[1], p.tolist(), a))
            break
    return hits
