"""From node paths to timed gripper poses, and the wrench profile along them (docs/theory.md#along-the-plan).

A gripper's path is cut into *segments*: straight slides (consecutive edges along one direction at
one angle are merged) and in-place rotations at nodes where the slide angle changes (turning the
short way round, inside the node's arc). Each segment starts and ends at rest and is timed with a
trapezoidal velocity profile (max speed, max acceleration; triangular when the segment is too
short to reach the max speed). Arms move one at a time, in the plan's order. While one slides, the
other holds still, so the wrench model (WB eq. 1-9) applies at every sampled pose.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from dmgplan.dmg.graph import DMG, interpolate_contact
from dmgplan.errors import InputError
from dmgplan.geometry.arcs import TWO_PI, full_circle, wrap
from dmgplan.geometry.vectors import unit_fractions
from dmgplan.mechanics.wrench import grasp_wrenches


@dataclass(frozen=True)
class MotionLimits:
    """Speed and acceleration limits of a sliding gripper.

    Attributes
    ----------
    vmax : float
        Max sliding speed (m/s).
    amax : float
        Max sliding acceleration (m/s^2).
    wmax : float
        Max rotation speed about the normal (rad/s).
    alpha_max : float
        Max angular acceleration (rad/s^2).
    """

    vmax: float = 0.02
    amax: float = 0.05
    wmax: float = 0.5
    alpha_max: float = 1.0

    def __post_init__(self):
        for k in ("vmax", "amax", "wmax", "alpha_max"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"{k} must be a positive number, got {v}")


def trapezoid_duration(distance: float, vmax: float, amax: float) -> float:
    """Duration (s) of a rest-to-rest move over ``distance`` with a trapezoidal (or triangular)
    velocity profile."""
    d = abs(distance)
    if d == 0:
        return 0.0
    d_acc = vmax * vmax / amax  # distance to accelerate and decelerate fully
    if d <= d_acc:
        return 2.0 * math.sqrt(d / amax)  # triangular
    return d / vmax + vmax / amax


def trapezoid_time(s, distance: float, vmax: float, amax: float):
    """Times (s) at which a rest-to-rest trapezoidal move has covered distances ``s``, vectorised
    (the inverse of :func:`trapezoid_progress`)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, abs(distance))
    d = abs(distance)
    T = trapezoid_duration(d, vmax, amax)
    if T == 0:
        return np.zeros_like(s)
    vpk = math.sqrt(d * amax) if d <= vmax * vmax / amax else vmax
    ta = vpk / amax
    sa = 0.5 * amax * ta * ta
    acc = np.sqrt(2.0 * s / amax)
    cruise = ta + (s - sa) / vpk
    dec = T - np.sqrt(np.maximum(2.0 * (d - s) / amax, 0.0))
    return np.where(s < sa, acc, np.where(s <= d - sa, cruise, dec))


def trapezoid_progress(t, distance: float, vmax: float, amax: float):
    """Distance covered at times ``t`` (s) of a rest-to-rest trapezoidal move, vectorised."""
    t = np.asarray(t, dtype=float)
    d = abs(distance)
    T = trapezoid_duration(d, vmax, amax)
    if T == 0:
        return np.zeros_like(t)
    if d <= vmax * vmax / amax:
        vpk = math.sqrt(d * amax)
        ta = T / 2
    else:
        vpk = vmax
        ta = vmax / amax
    t = np.clip(t, 0.0, T)
    acc = 0.5 * amax * t**2
    cruise = 0.5 * amax * ta**2 + vpk * (t - ta)
    dec = d - 0.5 * amax * (T - t) ** 2
    return np.where(t < ta, acc, np.where(t <= T - ta, cruise, dec))


@dataclass
class Segment:
    """A rest-to-rest motion of one gripper: a straight slide or an in-place rotation."""

    gripper: int
    kind: str  # "slide" or "rotate"
    p0: np.ndarray
    p1: np.ndarray
    n0: np.ndarray
    n1: np.ndarray
    w0: float
    w1: float
    theta0: float
    dtheta: float  # signed rotation (rad)
    duration: float = 0.0
    node: int | None = None  # the node a rotation turns at


def free_all_round(dmg: DMG, node: int) -> bool:
    """Whether a node's gripper is free at every angle (it may turn either way round).

    True for an arc stored as the full circle (``end - start = 2 pi``) and for the builder's form
    of it, every sampled angle free: ``(0, (K - 1) step)`` (:func:`dmgplan.geometry.arcs.full_circle`).
    """
    return full_circle(dmg.arc_start[node], dmg.arc_end[node], dmg.resolution.angle_step)


def _wrap(x: float) -> float:
    """:func:`dmgplan.geometry.arcs.wrap` of one float, in plain floats (Python's ``%`` is numpy's
    ``mod``: fmod, then the divisor added when the signs differ)."""
    out = x % TWO_PI
    return 0.0 if out >= TWO_PI else out


def _turn(arc_start: float, arc_end: float, a: float, b: float, full: bool = False) -> float:
    """Signed rotation (rad) from angle ``a`` to ``b`` that stays inside the arc ``[arc_start, arc_end]``.

    With both angles on the arc, unrolling the arc from its start makes the rotation
    ``wrap(b - start) - wrap(a - start)``; otherwise, and on a node free at every angle (``full``),
    the shorter way round is taken.
    """
    tol = 1e-9
    s, e, a, b = float(arc_start), float(arc_end), float(a), float(b)
    span = _wrap(e - s) + 2 * tol  # arc_contains, in plain floats
    if not full and _wrap(a - s + tol) <= span and _wrap(b - s + tol) <= span:
        return _wrap(b - s + tol) - _wrap(a - s + tol)
    d = _wrap(b - a)
    return d - 2 * math.pi if d > math.pi else d


def _isclose(x: float, y: float, atol: float = 1e-8, rtol: float = 1e-5) -> bool:
    """``numpy.isclose`` of two floats, in plain floats (the same operations, so the same answer)."""
    return (abs(x - y) <= atol + rtol * abs(y) and math.isfinite(y)) or x == y


def _continues(last: Segment, pa, pb) -> bool:
    """Whether the slide ``pa -> pb`` (m) goes straight on from slide ``last``: it starts at its end
    (``numpy.allclose``), and its direction is parallel (cross product within 1e-12 m^2 of 0) and
    forward. Plain floats for three coordinates, with numpy's operations."""
    e, q, a, b = last.p1.tolist(), last.p0.tolist(), pa.tolist(), pb.tolist()
    if not all(_isclose(e[k], a[k]) for k in range(3)):
        return False
    u0, u1, u2 = e[0] - q[0], e[1] - q[1], e[2] - q[2]
    v0, v1, v2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    cross = (u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0)
    if not all(_isclose(c, 0.0, atol=1e-12) for c in cross):
        return False
    return float(np.dot(last.p1 - last.p0, pb - pa)) > 0


def path_segments(dmg: DMG, gripper: int, nodes: list[int], start_angle: float, goal_angle: float,
                  edge_angles: np.ndarray, flips: frozenset[int] = frozenset(),
                  slide_angles: Mapping[int, float] | None = None) -> list[Segment]:
    """Segments of one gripper's path: rotations at nodes and merged straight slides.

    Parameters
    ----------
    dmg : DMG
    gripper : int
    nodes : list of int
        The node path (one node: only the rotation from start to goal angle, if any).
    start_angle, goal_angle : float
        Orientation (rad) at the first and last node.
    edge_angles : ndarray, shape (E,)
        Slide angle of each DMG edge (rad).
    flips : frozenset of int
        Indices (in path order, among the rotations) of rotations to turn the long way round;
        honoured only at nodes free at every angle (:func:`free_all_round`), where both ways stay
        collision-free with the tray.
    slide_angles : mapping {int: float}, optional
        Slide angle (rad) of some edges of the path (by position: edge ``m`` joins ``nodes[m]`` and
        ``nodes[m + 1]``) instead of the edge's own, e.g. to turn at another node
        (:mod:`dmgplan.planning.placement`, which checks that the angle suits those edges).
    """
    segs: list[Segment] = []
    moved = slide_angles or {}
    P, N, W = dmg.positions, dmg.normals, dmg.widths
    theta = float(start_angle)
    count = 0

    def rotate(node: int, to: float):
        nonlocal theta, count
        full = free_all_round(dmg, node)
        d = _turn(dmg.arc_start[node], dmg.arc_end[node], theta, to, full)
        if abs(d) > 1e-12:
            if full and count in flips:
                d -= math.copysign(2 * math.pi, d)
            segs.append(Segment(gripper, "rotate", P[node], P[node], N[node], N[node], W[node], W[node], theta, d,
                                node=int(node)))
            count += 1
        theta = float(wrap(to))

    for m, (a, b) in enumerate(zip(nodes[:-1], nodes[1:])):
        ang = float(moved[m]) if m in moved else float(edge_angles[dmg.edge_index(a, b)])
        rotate(a, ang)
        last = segs[-1] if segs else None
        if last is not None and last.kind == "slide" and abs(last.theta0 - ang) < 1e-12 and _continues(last, P[a], P[b]):
            last.p1, last.n1, last.w1 = P[b], N[b], W[b]
        else:
            segs.append(Segment(gripper, "slide", P[a], P[b], N[a], N[b], W[a], W[b], ang, 0.0))
    rotate(nodes[-1], goal_angle)
    return segs


@dataclass
class Trajectory:
    """Timed poses of both grippers (tray frame).

    Attributes
    ----------
    t : ndarray, shape (T,)
        Time (s).
    gripper : ndarray of int, shape (T,)
        The gripper that moves at that sample.
    positions : ndarray, shape (T, 2, 3)
        Contact point of gripper 1 and 2 at each sample (m).
    normals : ndarray, shape (T, 2, 3)
    widths : ndarray, shape (T, 2)
    angles : ndarray, shape (T, 2)
        Orientation of each gripper (rad).
    segment : ndarray of int, shape (T,)
        Index of the segment of each sample.
    """

    t: np.ndarray
    gripper: np.ndarray
    positions: np.ndarray
    normals: np.ndarray
    widths: np.ndarray
    angles: np.ndarray
    segment: np.ndarray

    @property
    def grasp_points(self) -> np.ndarray:
        """Grasp points (pinch mid-points), shape (T, 2, 3) (m)."""
        return self.positions - self.normals * self.widths[..., None] / 2

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


def time_plan(dmg: DMG, segments_by_gripper: list[tuple[int, list[Segment]]], start_pose: dict[int, tuple],
              limits: MotionLimits = MotionLimits(), spacing: float = 0.002, angle_spacing: float = math.radians(5)) -> Trajectory:
    """Time the segments (grippers one after the other) and sample poses.

    Parameters
    ----------
    segments_by_gripper : list of (gripper, segments)
        In execution order.
    start_pose : dict
        ``gripper -> (position (3,), normal (3,), width, angle)`` before anything moves.
    limits : MotionLimits
    spacing : float
        Max distance between samples along a slide (m): samples are uniform in distance.
    angle_spacing : float
        Max rotation between samples of a rotation (rad).
    """
    pose = {g: [np.asarray(p, float), np.asarray(n, float), float(w), float(a)] for g, (p, n, w, a) in start_pose.items()}
    t = 0.0
    first_g = segments_by_gripper[0][0] if segments_by_gripper else 1
    blocks = [_samples(pose, np.zeros(1), first_g, -1)]
    k = 0
    for g, segs in segments_by_gripper:
        for seg in segs:
            seg.duration, tt, moving = _segment_samples(seg, limits, spacing, angle_spacing)
            blocks.append(_samples(pose, t + tt, g, k, moving))
            if seg.kind == "slide":
                P, N, W, _ = moving
                pose[g] = [P[-1], N[-1], float(W[-1]), seg.theta0]
            else:
                pose[g][3] = float(moving[3][-1])
            t += seg.duration
            k += 1
    return Trajectory(*(np.concatenate(parts) for parts in zip(*blocks)))


_SEGMENT_SAMPLES: dict[tuple, tuple] = {}
"""Memo of :func:`_segment_samples` by the segment's end poses, the limits and the spacings: a
batch's rows share most of their slides and turns (read-only arrays)."""


def _segment_samples(seg: Segment, limits: MotionLimits, spacing: float, angle_spacing: float) -> tuple:
    """Duration (s) of one segment, the times (n,) of its samples after its start and the moving
    gripper's ``(points, normals, widths, angles)`` there (None for what a rotation keeps)."""
    p0, n0 = np.asarray(seg.p0, float), np.asarray(seg.n0, float)
    lim = (limits.vmax, limits.amax, limits.wmax, limits.alpha_max, float(spacing), float(angle_spacing))
    if seg.kind == "slide":
        key = ("slide", p0.tobytes(), np.asarray(seg.p1, float).tobytes(), n0.tobytes(),
               np.asarray(seg.n1, float).tobytes(), float(seg.w0), float(seg.w1), float(seg.theta0), lim)
    else:
        key = (seg.kind, float(seg.theta0), float(seg.dtheta), lim)
    hit = _SEGMENT_SAMPLES.get(key)
    if hit is not None:
        return hit
    if seg.kind == "slide":
        dist = float(np.linalg.norm(seg.p1 - seg.p0))
        duration = trapezoid_duration(dist, limits.vmax, limits.amax)
        n = max(int(math.ceil(dist / spacing)), 1)
    else:
        dist = abs(seg.dtheta)
        duration = trapezoid_duration(dist, limits.wmax, limits.alpha_max)
        n = max(int(math.ceil(dist / angle_spacing)), 1)
    # samples uniform in distance (so that the spacing is a true maximum); times from the trapezoid
    frac = unit_fractions(n)[1:]
    vmax, amax = (limits.vmax, limits.amax) if seg.kind == "slide" else (limits.wmax, limits.alpha_max)
    tt = trapezoid_time(frac * dist, dist, vmax, amax) if dist > 0 else np.full(len(frac), duration)
    if seg.kind == "slide":
        P, N, W = interpolate_contact(seg.p0, seg.p1, seg.n0, seg.n1, seg.w0, seg.w1, frac)
        moving = (P, N, W, np.full(len(frac), float(seg.theta0)))
    else:
        moving = (None, None, None, wrap(seg.theta0 + frac * seg.dtheta))
    for a in (tt, *moving):
        if a is not None:
            a.setflags(write=False)
    if len(_SEGMENT_SAMPLES) >= 4096:
        _SEGMENT_SAMPLES.clear()
    hit = _SEGMENT_SAMPLES[key] = (duration, tt, moving)
    return hit


def _samples(pose: dict, times: np.ndarray, g: int, seg_i: int, moving=None) -> tuple:
    """Trajectory arrays of ``len(times)`` samples: both grippers at ``pose``, gripper ``g``'s
    contacts (n, 3), normals (n, 3), widths (n,) and angles (n,) replaced by ``moving`` (None
    entries keep its pose)."""
    n = len(times)
    pos, nrm, wid, ang = np.empty((n, 2, 3)), np.empty((n, 2, 3)), np.empty((n, 2)), np.empty((n, 2))
    for h in (1, 2):
        p, nn, w, a = pose[h]
        pos[:, h - 1], nrm[:, h - 1], wid[:, h - 1], ang[:, h - 1] = p, nn, w, a
    if moving is not None:
        for arr, value in zip((pos, nrm, wid, ang), moving):
            if value is not None:
                arr[:, g - 1] = value
    return (np.asarray(times, float), np.full(n, g, dtype=int), pos, nrm, wid, ang, np.full(n, seg_i, dtype=int))


@dataclass
class WrenchProfile:
    """Forces and torques each arm carries along a trajectory.

    Attributes
    ----------
    force : ndarray, shape (T, 2)
        ``|f1|, |f2|`` (N).
    torque : ndarray, shape (T,)
        ``|tau|`` each arm carries (N m; equal for both arms under rigid grasps, WB eq. 6).
    force_error : ndarray, shape (T,)
        ``|f_e|`` (N).
    torque_error : ndarray, shape (T,)
        ``|tau_e|`` (N m).
    violations : list of dict
        Samples where an arm exceeds its force or torque limit.
    """

    force: np.ndarray
    torque: np.ndarray
    force_error: np.ndarray
    torque_error: np.ndarray
    violations: list[dict]

    @property
    def peak_force(self) -> np.ndarray:
        """Per-arm peak force (N), shape (2,)."""
        return self.force.max(axis=0) if len(self.force) else np.zeros(2)

    @property
    def peak_torque(self) -> float:
        return float(self.torque.max()) if len(self.torque) else 0.0


def wrench_profile(traj: Trajectory, p_com, f_com, force_limit: float, torque_limit: float) -> WrenchProfile:
    """Wrenches at every trajectory sample (WB eq. 1-9) and the samples exceeding the limits.

    Parameters
    ----------
    traj : Trajectory
    p_com : array_like, shape (3,)
        COM (m).
    f_com : array_like, shape (3,)
        Force at the COM (N).
    force_limit, torque_limit : float
        Per-arm limits (N, N m).
    """
    gp = traj.grasp_points
    w = grasp_wrenches(gp[:, 0], gp[:, 1], np.asarray(p_com, float), np.asarray(f_com, float))
    force = np.stack([w.force1, w.force2], axis=1)
    torque = w.torque
    viol = []
    over = np.flatnonzero((force > force_limit).any(axis=1) | (torque > torque_limit)).tolist()
    if over:  # Python floats (the same values) for the per-sample tests and the records
        fl, tq, t, grip = force.tolist(), torque.tolist(), traj.t.tolist(), traj.gripper.tolist()
    for i in over:
        f, q = fl[i], tq[i]
        arms = [a + 1 for a in range(2) if f[a] > force_limit or q > torque_limit]
        viol.append({
            "index": i, "t": t[i], "moving_gripper": grip[i], "arms": arms, "force_N": f, "torque_Nm": q,
            "exceeds": sorted({"force" for a in range(2) if f[a] > force_limit} | ({"torque"} if q > torque_limit else set())),
        })
    return WrenchProfile(force, torque, w.force_error, w.torque_error, viol)
