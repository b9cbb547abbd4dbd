"""The gripper poses of a plan, re-sampled finely enough for joint trajectories.

A plan's trajectory (``dmgplan.plan/1``, ``trajectory.samples``) gives, per sample, the moving
gripper's contact point ``p`` (m, tray frame), outward normal ``n`` and orientation angle
``theta`` (rad); the other gripper holds its last pose (its start grasp before its first sample).
Between two samples the moving gripper's contact point and angle are interpolated linearly (the
angle the short way round: angles are modulo 2 pi) and its normal along the great circle, with as
many steps as needed for at most :data:`MAX_STEP_M` of travel and :data:`MAX_STEP_RAD` of rotation
of the gripper frame per step: the count is first estimated from the travel, the turn of the
angle and of the normal, then doubled until every step's measured travel and frame rotation are
within the bounds (the tangent basis the angle is measured in turns with the normal, so the
frame's rotation is measured, not assumed; a frame that jumps, at a normal along the tray's x axis
where the basis switches, is left at 64 times the estimate). Times are interpolated the same way, so the plan's own
timing is kept.

The pose of a gripper is the gripper frame of the plan (as ``dmgplan export`` writes it):
origin at the contact, rotation :func:`dmgplan.geometry.frames.gripper_rotation` (columns ``x``
towards the palm, ``y = z x x``, ``z = n``); in the robot base frame
``T_base_gripper = T_base_tray T_tray_gripper``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.errors import InputError
from dmgplan.geometry.frames import gripper_rotation

MAX_STEP_M = 1e-3
"""Largest contact travel between two re-sampled poses (m)."""
MAX_STEP_RAD = math.radians(1.0)
"""Largest rotation between two re-sampled poses (rad)."""


def quat_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``(qx, qy, qz, qw)`` (normalised first); shape (3, 3)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_tray_pose(T: np.ndarray) -> tuple[float, ...]:
    """A tray pose ``x y z qx qy qz qw`` (m, unit quaternion scalar last, ``qw >= 0``) of a 4x4 rigid
    transform (the inverse of :func:`tray_pose_matrix`); values within 1e-12 of a round number are rounded."""
    R = np.asarray(T, float)[:3, :3]
    # Shepperd's method: the largest of the four squared components first, for accuracy
    d = np.array([1 + R[0, 0] - R[1, 1] - R[2, 2], 1 - R[0, 0] + R[1, 1] - R[2, 2], 1 - R[0, 0] - R[1, 1] + R[2, 2],
                  1 + R[0, 0] + R[1, 1] + R[2, 2]])
    k = int(np.argmax(d))
    s = 2.0 * math.sqrt(d[k])
    if k == 0:
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif k == 1:
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    elif k == 2:
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    else:
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return tuple(round(float(v), 12) + 0.0 for v in (*np.asarray(T, float)[:3, 3], *q))


def tray_pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """4x4 transform of a tray pose ``x y z qx qy qz qw`` (m, unit quaternion scalar last).

    Raises
    ------
    InputError
        Not 7 finite numbers, or a quaternion whose norm is more than 1 % from 1.
    """
    v = np.asarray(pose, dtype=float).reshape(-1)
    if v.size != 7 or not np.all(np.isfinite(v)):
        raise InputError(f"a tray pose is 7 finite numbers x y z qx qy qz qw (m, quaternion scalar last), got {v.tolist()}",
                         param="tray_pose")
    nq = float(np.linalg.norm(v[3:]))
    if abs(nq - 1.0) > 0.01:
        raise InputError(f"the tray pose's quaternion {v[3:].tolist()} has norm {nq:.4g}; give a unit quaternion "
                         "(scalar last, e.g. 0 0 0 1)", param="tray_pose")
    T = np.eye(4)
    T[:3, :3] = quat_matrix(v[3:])
    T[:3, 3] = v[:3]
    return T


@dataclass(frozen=True)
class GripperPath:
    """Both grippers' poses at the re-sampled instants of a plan.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Plan time (s).
    moving : ndarray of int, shape (T,)
        The gripper that moves into that sample (1 or 2).
    plan_index : ndarray of int, shape (T,)
        The plan sample each re-sampled pose ends on or lies before.
    poses : ndarray, shape (T, 2, 4, 4)
        Gripper 1's and 2's pose, tray frame.
    """

    t: np.ndarray
    moving: np.ndarray
    plan_index: np.ndarray
    poses: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def in_base(self, T_base_tray: np.ndarray) -> np.ndarray:
        """The poses (T, 2, 4, 4) in the robot base frame."""
        return np.einsum("ij,tkjl->tkil", T_base_tray, self.poses)


def _grasp(d: Mapping[str, Any], what: str) -> tuple[np.ndarray, np.ndarray, float]:
    try:
        p = np.asarray(d["position"], dtype=float).reshape(3)
        n = np.asarray(d["normal"], dtype=float).reshape(3)
        a = float(d["angle"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{what}: expected position, normal and angle; re-run dmgplan balance") from None
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n)) and math.isfinite(a)) or np.linalg.norm(n) < 1e-9:
        raise InputError(f"{what}: not finite numbers or a zero normal")
    return p, n / np.linalg.norm(n), a


def _pose(p: np.ndarray, n: np.ndarray, a: float, R: np.ndarray | None = None) -> np.ndarray:
    """The 4 x 4 pose of a grasp ``(p, n, a)``; ``R``: its rotation when already computed."""
    T = np.eye(4)
    T[:3, :3] = gripper_rotation(n, a) if R is None else R
    T[:3, 3] = p
    return T


def _slerp(n0: np.ndarray, n1: np.ndarray, u: float) -> np.ndarray:
    """The unit vector a fraction ``u`` of the way from ``n0`` to ``n1`` along their great circle."""
    phi = math.acos(float(np.clip(n0 @ n1, -1.0, 1.0)))
    if phi < 1e-9 or math.pi - phi < 1e-9:      # the same normal, or opposite ones (no unique circle)
        n = n0 + u * (n1 - n0)
        nn = float(np.linalg.norm(n))
        return n / nn if nn > 1e-12 else n0
    return (math.sin((1 - u) * phi) * n0 + math.sin(u * phi) * n1) / math.sin(phi)


def _segment(start, end) -> tuple[list[list], np.ndarray]:
    """The steps ``[p, n, angle]`` from grasp ``start`` to grasp ``end`` (``end`` the last), each at most
    :data:`MAX_STEP_M` of travel and :data:`MAX_STEP_RAD` of gripper-frame rotation from the one before,
    and their rotations (k, 3, 3) (:func:`~dmgplan.geometry.frames.gripper_rotation` of all at once:
    the same bits as one at a time, an element-wise computation)."""
    (p0, n0, a0), (p1, n1, a1) = start, end
    da = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi     # angles are modulo 2 pi: the short way
    turn = abs(da) + math.acos(float(np.clip(n0 @ n1, -1.0, 1.0)))
    steps = first = max(1, math.ceil(max(np.linalg.norm(p1 - p0) / MAX_STEP_M, turn / MAX_STEP_RAD) - 1e-9))
    while True:
        out = [[p0 + u * (p1 - p0), _slerp(n0, n1, u), a0 + u * da] for u in np.arange(1, steps + 1) / steps]
        R = gripper_rotation(np.array([n0] + [s[1] for s in out]), np.array([a0] + [s[2] for s in out]))
        cos = (np.einsum("kij,kij->k", R[:-1], R[1:]) - 1.0) / 2.0       # cos of each step's rotation angle
        # 64 times the estimate: the frame jumps (the tangent basis at a normal along the tray's x axis)
        if float(np.min(cos)) >= math.cos(MAX_STEP_RAD) - 1e-12 or steps >= 64 * first:
            return out, R[1:]
        steps *= 2


def resample_plan(plan: Mapping[str, Any], source: str = "plan") -> GripperPath:
    """The re-sampled gripper poses of a plan (see the module docstring).

    Raises
    ------
    InputError
        No trajectory samples, a sample without ``t``, ``gripper``, ``position``, ``angle``, a
        gripper other than 1 or 2, times that go back.
    """
    try:
        samples = plan["trajectory"]["samples"]
        cur = {g: list(_grasp(plan["start"][str(g)], f"{source}: start grasp {g}")) for g in (1, 2)}
    except (KeyError, TypeError):
        raise InputError(f"{source}: not a plan with a trajectory and start grasps; give a dmgplan balance plan") from None
    if not samples:
        raise InputError(f"{source}: the plan's trajectory has no samples")
    t_out, mv, idx, poses = [], [], [], []
    t_prev = None
    for i, s in enumerate(samples):
        try:
            g = int(s["gripper"])
            t = float(s["t"])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{source}: trajectory sample {i}: expected t, gripper, position, angle") from None
        if g not in (1, 2):
            raise InputError(f"{source}: trajectory sample {i} names gripper {g}; expected 1 or 2")
        s_full = {"normal": cur[g][1], **s}
        p1, n1, a1 = _grasp(s_full, f"{source}: trajectory sample {i}")
        p0, n0, a0 = cur[g]
        t0 = t if t_prev is None else t_prev
        if t < t0 - 1e-12:
            raise InputError(f"{source}: trajectory sample {i} goes back in time ({t} s after {t0} s)")
        steps, rotations = _segment(cur[g], (p1, n1, a1))
        still = _pose(*cur[3 - g])  # the other gripper stands still
        for k, step in enumerate(steps, start=1):
            cur[g] = step
            t_out.append(t0 + k / len(steps) * (t - t0))
            mv.append(g)
            idx.append(i)
            moved = _pose(*step, rotations[k - 1])
            poses.append([moved, still] if g == 1 else [still, moved])
        cur[g] = [p1, n1, a1]
        t_prev = t
    return GripperPath(np.array(t_out), np.array(mv, dtype=int), np.array(idx, dtype=int), np.array(poses))
