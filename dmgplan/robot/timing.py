"""Joint-space timing of a two-arm path: the plan's timing, slowed down where a joint would be too fast.

The joint path follows the plan's own timing (its trapezoidal slides and turns, one gripper at a
time: docs/plan.md), re-sampled with the poses. Two limits are then enforced:

1. **velocity**: an interval between two samples lasts at least ``max_j |dq_j| / v_j`` (the URDF's
   velocity limit ``v_j`` of each joint that moves);
2. **acceleration**: each motion (a run of samples of one moving gripper) is slowed down uniformly,
   by ``k = sqrt(max_j |ddq_j| / a_max)`` when that exceeds 1, the joint accelerations estimated by
   finite differences of the samples (``a_max``: :data:`DEFAULT_ACCEL_LIMIT` unless given; URDFs
   carry no acceleration limits); where the join of two motions is still above ``a_max`` (an arm
   stopping as the other starts), both are slowed down further until it is not.

Slowing a motion down by ``k`` divides its speeds by ``k`` and its accelerations by ``k^2`` and
keeps its velocity profile's shape (trapezoidal, starting and ending at rest). The static arm does
not move during another arm's motion: its joints are copied, not re-solved.
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_ACCEL_LIMIT = 2.0
"""Joint acceleration limit (rad/s^2 or m/s^2) applied to every joint."""


def _accel(q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Finite-difference accelerations (n-2, J) of samples ``q`` (n, J) at times ``t`` (n,)."""
    if len(t) < 3:
        return np.zeros((0, q.shape[1]))
    dt = np.diff(t)
    v = np.diff(q, axis=0) / np.where(dt > 0, dt, np.inf)[:, None]
    tm = (t[2:] - t[:-2]) / 2.0
    return np.diff(v, axis=0) / np.where(tm > 0, tm, np.inf)[:, None]


def _motions(moving: np.ndarray) -> list[slice]:
    """The intervals of each motion (a run of samples of one moving gripper); interval ``i`` ends at sample ``i + 1``."""
    out, start = [], 0
    n = len(moving) - 1
    for i in range(1, n + 1):
        if i == n or moving[i + 1] != moving[start + 1]:
            out.append(slice(start, i))
            start = i
    return out


def retime(t: np.ndarray, moving: np.ndarray, q: np.ndarray, vmax: np.ndarray,
           amax: float = DEFAULT_ACCEL_LIMIT) -> np.ndarray:
    """New sample times within the joints' velocity and acceleration limits.

    Parameters
    ----------
    t : ndarray, shape (T,)
        The plan's times (s), non-decreasing.
    moving : ndarray of int, shape (T,)
        The gripper moving into each sample.
    q : ndarray, shape (T, J)
        Both arms' joints at each sample.
    vmax : ndarray, shape (J,)
        Velocity limits (rad/s or m/s); non-positive or non-finite entries are not enforced.
    amax : float
        Acceleration limit of every joint.

    Returns
    -------
    ndarray, shape (T,)
        Times (s), starting at ``t[0]``, non-decreasing. Every joint's finite-difference speed is
        within its limit and, ``amax > 0``, its finite-difference acceleration (the whole path's,
        across the joins of two motions too) within ``amax``.
    """
    t = np.asarray(t, float)
    dq = np.abs(np.diff(q, axis=0))
    v = np.where((vmax > 0) & np.isfinite(vmax), vmax, np.inf)
    need = np.max(dq / v, axis=1) if dq.size else np.zeros(0)
    dt = np.maximum(np.diff(t), need * (1.0 + 1e-9))
    motions = _motions(moving)
    for seg in motions:
        tt = np.concatenate([[0.0], np.cumsum(dt[seg])])
        a = _accel(q[seg.start:seg.stop + 1], tt)
        peak = float(np.max(np.abs(a))) if a.size else 0.0
        if amax > 0 and peak > amax:
            dt[seg] *= math.sqrt(peak / amax) * (1.0 + 1e-9)
    # a join of two motions: the motions on either side are slowed down together until it is within amax
    for _ in range(60):
        a = np.max(np.abs(_accel(q, np.concatenate([[0.0], np.cumsum(dt)]))), axis=1) if amax > 0 else np.zeros(0)
        over = np.flatnonzero(a > amax * (1.0 + 1e-6))
        if not over.size:
            break
        for i in over:            # the acceleration at sample i + 1: intervals i and i + 1
            k = math.sqrt(a[i] / amax) * (1.0 + 1e-6)
            for seg in motions:
                if seg.start <= i + 1 and i < seg.stop:
                    dt[seg] *= k
    return t[0] + np.concatenate([[0.0], np.cumsum(dt)])


def peak_speeds(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Largest finite-difference speed of each joint (J,) over samples ``q`` (T, J) at times ``t``."""
    dt = np.diff(t)
    if not dt.size:
        return np.zeros(q.shape[1])
    v = np.abs(np.diff(q, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(dt[:, None] > 0, v / dt[:, None], np.where(v > 0, np.inf, 0.0))
    return np.max(r, axis=0)


def peak_accelerations(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Largest finite-difference acceleration of each joint (J,)."""
    a = _accel(q, t)
    return np.max(np.abs(a), axis=0) if a.size else np.zeros(q.shape[1])
