"""Arcs of gripper orientations on the circle.

An arc is a pair ``(start, end)`` in radians, read counter-clockwise from ``start`` to ``end``;
``end < start`` means the arc wraps through 0. A DMG node holds one arc of *sampled* angles
``theta_k = k * 2 pi / K``; its arc runs from the first to the last feasible sample, so an arc of one
sample has zero length. Angles are normalised to ``[0, 2 pi)``.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * np.pi


def wrap(theta):
    """Normalise angles to ``[0, 2 pi)``.

    Parameters
    ----------
    theta : float or array_like
        Angles in radians.
    """
    if type(theta) is float:  # Python's float % is numpy's mod (fmod, then the divisor's sign)
        r = theta % TWO_PI
        return 0.0 if r >= TWO_PI else r
    out = np.mod(theta, TWO_PI)
    # mod can return 2 pi for tiny negative inputs
    return np.where(out >= TWO_PI, 0.0, out) if np.ndim(out) else (0.0 if out >= TWO_PI else float(out))


def arc_length(start, end):
    """Counter-clockwise length of the arc from ``start`` to ``end`` (radians, in ``[0, 2 pi)``)."""
    return wrap(np.asarray(end, dtype=float) - np.asarray(start, dtype=float))


def full_circle(start: float, end: float, step: float) -> bool:
    """Whether a node's arc of sampled angles is the whole circle (the gripper may turn either way round).

    True for an arc stored as the full circle (``end - start = 2 pi``) and for a builder's form of
    it, every sample free: ``(0, (K - 1) step)``.

    Parameters
    ----------
    start, end : float
        The arc (radians).
    step : float
        The angle step of the samples (radians).
    """
    s, e = float(start), float(end)
    if math.isclose(e - s, 2 * math.pi, abs_tol=1e-9):
        return True
    return wrap(e - s) >= 2 * math.pi - step * (1 + 1e-6)


def arc_contains(start, end, theta, tol: float = 1e-9):
    """Whether ``theta`` lies on the arc ``[start, end]`` (counter-clockwise), vectorised.

    All arguments broadcast. ``tol`` widens the arc on both ends (radians).
    """
    start = np.asarray(start, dtype=float)
    d = wrap(np.asarray(theta, dtype=float) - start + tol)
    return d <= arc_length(start, end) + 2 * tol


def arc_middle(start, end):
    """Angle halfway along the arc (radians, ``[0, 2 pi)``)."""
    return wrap(np.asarray(start, dtype=float) + 0.5 * arc_length(start, end))


def arc_intersection(a: tuple[float, float], b: tuple[float, float], tol: float = 1e-9) -> list[tuple[float, float]]:
    """Intersection of two arcs: a list of zero, one or two arcs.

    Two arcs that both cover more than half the circle can meet in two pieces.
    """
    out = []
    # the intersection pieces start at a start point that lies inside the other arc
    for s, other in ((a[0], b), (b[0], a)):
        if arc_contains(other[0], other[1], s, tol):
            # piece from s to whichever end comes first going ccw
            la = arc_length(s, a[1])
            lb = arc_length(s, b[1])
            end = s + min(la, lb)
            piece = (float(wrap(s)), float(wrap(end)))
            if not any(_same_arc(piece, p, tol) for p in out):
                out.append(piece)
    return out


def _same_arc(p, q, tol):
    return abs(wrap(p[0] - q[0] + tol) - tol) <= 2 * tol and abs(wrap(p[1] - q[1] + tol) - tol) <= 2 * tol


def arc_union(arcs: list[tuple[float, float]], tol: float = 1e-9) -> list[tuple[float, float]]:
    """Union of arcs as a sorted list of disjoint arcs (``[(0, 2 pi)]`` when they cover the circle)."""
    if not arcs:
        return []
    # unroll each arc to an interval [s, s + len] with s in [0, 2 pi)
    iv = sorted((float(wrap(s)), float(wrap(s)) + float(arc_length(s, e))) for s, e in arcs)
    merged: list[list[float]] = []
    for s, e in iv:
        if merged and s <= merged[-1][1] + tol:
            merged[-1][1] = max(merged[-1][1], e)
        else:
            merged.append([s, e])
    # the last interval may wrap onto the first ones
    while len(merged) > 1 and merged[-1][1] - TWO_PI >= merged[0][0] - tol:
        last = merged.pop()
        merged[0] = [last[0], max(last[1], merged[0][1] + TWO_PI)]
    # the wrapped first interval may now also cover the intervals that followed the old first one
    while len(merged) > 1 and merged[1][0] + TWO_PI <= merged[0][1] + tol:
        merged[0][1] = max(merged[0][1], merged.pop(1)[1] + TWO_PI)
    if len(merged) == 1 and merged[0][1] - merged[0][0] >= TWO_PI - tol:
        return [(0.0, TWO_PI)]
    return [(float(wrap(s)), float(wrap(e))) for s, e in merged]


def runs_on_circle(mask) -> list[tuple[int, int]]:
    """Maximal runs of True in a cyclic boolean sequence.

    Parameters
    ----------
    mask : array_like of bool, shape (K,)
        Feasibility of the K sampled angles ``theta_k = 2 pi k / K``.

    Returns
    -------
    list of (first, last)
        Index pairs, inclusive, counter-clockwise; ``last < first`` when the run wraps through 0.
        A mask that is all True gives one run ``(0, K - 1)``.
    """
    m = np.asarray(mask, dtype=bool)
    k = m.size
    if k == 0 or not m.any():
        return []
    if m.all():
        return [(0, k - 1)]
    # rotate so that index 0 is False; then runs do not wrap
    shift = int(np.flatnonzero(~m)[0])
    r = np.roll(m, -shift)
    d = np.diff(np.concatenate(([0], r.astype(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    runs = [((int(s) + shift) % k, (int(e) + shift) % k) for s, e in zip(starts, ends)]
    return sorted(runs)


def run_mask(first: int, last: int, k: int) -> np.ndarray:
    """Boolean mask of shape (k,) that is True on the cyclic run ``first..last`` (inclusive)."""
    idx = (np.arange(k) - first) % k
    return idx <= (last - first) % k


def arcs_to_mask(start, end, k: int, tol: float = 1e-6) -> np.ndarray:
    """Sampled-angle masks of arcs, vectorised.

    Parameters
    ----------
    start, end : array_like, shape (N,)
        Arcs in radians.
    k : int
        Number of sampled angles around the circle.

    Returns
    -------
    ndarray of bool, shape (N, k)
        ``mask[i, j]`` is True when ``2 pi j / k`` lies on arc i.
    """
    theta = TWO_PI * np.arange(k) / k
    return arc_contains(np.asarray(start, float)[:, None], np.asarray(end, float)[:, None], theta[None, :], tol)
