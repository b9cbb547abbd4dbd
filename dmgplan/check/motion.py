"""The timed motion of both grippers, re-derived from the samples and the DMG, and re-sampled.

Start poses come from the DMG's start nodes (the plan's angle, which must lie in the node's arc);
each sample moves its gripper from its previous pose in a straight line (angle the short way);
between samples the motion is re-sampled at most :data:`STEP` and :data:`ANGLE_STEP` apart. Each
re-sampled contact is located on its gripper's path (the DMG nodes it walks), which gives its
pinch width and the node arcs its angle must lie in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STEP = 1e-3
"""Largest distance (m) between re-sampled poses."""
ANGLE_STEP = math.radians(1.0)
"""Largest rotation (rad) between re-sampled poses."""
ON_PATH_TOL = 5e-4
"""Largest distance (m) of a contact from its gripper's path."""
NORMAL_TOL = math.radians(0.5)
"""Largest angle (rad) between a contact's normal and its path's normal there."""
POSE_TOL = 1e-6
"""Largest difference (m, rad) of a pose from the one it must equal (start, target)."""
ARC_TOL = 1e-6
"""Slack (rad) of an angle at the ends of its node's arc."""
TWO_PI = 2.0 * math.pi


def wrap(a):
    """Angles (rad) into [0, 2 pi)."""
    return np.mod(a, TWO_PI)


def turn(a0: float, a1: float) -> float:
    """Signed rotation (rad) the short way from a0 to a1."""
    return float((a1 - a0 + math.pi) % TWO_PI - math.pi)


def angle_step_of(dmg) -> float:
    """The DMG's sampled-orientation spacing (rad), from its ``resolution`` record."""
    res = dmg.meta.get("resolution") or {}
    if res.get("angle_samples"):
        return TWO_PI / float(res["angle_samples"])
    return float(res.get("angle_step_rad") or math.radians(5.0))


def in_arcs(dmg, nodes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Whether each angle lies in its node's arc; an arc covering every sampled orientation
    (``end - start >= 2 pi - step``) is the whole circle. Shapes (N,) -> (N,) bool."""
    s, e = dmg.arc_start[nodes], dmg.arc_end[nodes]
    span = wrap(e - s)
    full = (np.abs(e - s - TWO_PI) < 1e-9) | (span >= TWO_PI - angle_step_of(dmg) * (1 + 1e-6))
    d = wrap(angles - s + ARC_TOL)
    return full | (d <= span + 2 * ARC_TOL)


@dataclass
class Motion:
    """Re-sampled poses of the moving gripper and the other's held pose.

    Attributes (N re-sampled poses)
    ----------
    sample : ndarray of int, shape (N,)
        Trajectory sample each pose leads to (-1: the start poses).
    gripper : ndarray of int, shape (N,)
        The gripper posed (1 or 2).
    what : list of str
        ``sliding``, ``turning in place`` or ``at rest``.
    P, Nrm : ndarray, shape (N, 3)
        Contact (m) and normal.
    W, A : ndarray, shape (N,)
        Pinch width (m) and angle (rad).
    node_a, node_b, frac : ndarray, shape (N,)
        The path edge (DMG nodes) the contact lies on and the fraction along it.
    other : tuple of ndarray
        The other gripper's (P, Nrm, W, A) at each pose.
    """

    sample: np.ndarray
    gripper: np.ndarray
    what: list
    P: np.ndarray
    Nrm: np.ndarray
    W: np.ndarray
    A: np.ndarray
    node_a: np.ndarray
    node_b: np.ndarray
    frac: np.ndarray
    other: tuple


class PathTracker:
    """Locates contacts on a gripper's path (its DMG nodes), moving forward only."""

    def __init__(self, dmg, nodes: list[int]):
        self.dmg = dmg
        self.nodes = list(nodes) if len(nodes) > 1 else [nodes[0], nodes[0]]
        self.k = 0

    def locate(self, p: np.ndarray, n: np.ndarray) -> tuple[int, int, float] | None:
        """(node a, node b, fraction) of the first path edge from the cursor within
        :data:`ON_PATH_TOL` of contact ``p`` whose normal there (the nodes' normals interpolated)
        is within :data:`NORMAL_TOL` of ``n``; None if there is none."""
        pos, nrm = self.dmg.positions, self.dmg.normals
        for k in range(self.k, len(self.nodes) - 1):
            ia, ib = self.nodes[k], self.nodes[k + 1]
            a, b = pos[ia], pos[ib]
            ab = b - a
            L2 = float(ab @ ab)
            f = 0.0 if L2 == 0 else min(max(float((p - a) @ ab) / L2, 0.0), 1.0)
            if float(np.linalg.norm(p - (a + f * ab))) > ON_PATH_TOL:
                continue
            m = nrm[ia] + f * (nrm[ib] - nrm[ia])
            if float(m @ n) >= math.cos(NORMAL_TOL) * float(np.linalg.norm(m)):
                self.k = k
                return ia, ib, f
        return None


def gripper_paths(doc: dict) -> dict[int, list[int]]:
    """Each gripper's walk: the nodes of its paths (plan) or runs (gait), in order."""
    runs = doc["gait"]["runs"] if "gait" in doc else doc["paths"]
    out: dict[int, list[int]] = {1: [], 2: []}
    for r in runs:
        g, nodes = int(r["gripper"]), [int(n) for n in r["nodes"]]
        out[g].extend(nodes if not out[g] else nodes[1:] if out[g][-1] == nodes[0] else nodes)
    for g in (1, 2):
        if not out[g]:
            out[g] = [int(doc["start"][str(g)]["node"])]
    return out


def start_poses(doc: dict, dmg) -> dict[int, list]:
    """Both grippers' start poses from the DMG's start nodes: [position, normal, width, angle]."""
    out = {}
    for g in (1, 2):
        n = int(doc["start"][str(g)]["node"])
        out[g] = [dmg.positions[n].copy(), dmg.normals[n].copy(), float(dmg.widths[n]), float(doc["start"][str(g)]["angle"])]
    return out


def _interp(p0, p1, n0, n1, a0, da, count):
    s = np.linspace(0.0, 1.0, count + 1)
    P = p0 + s[:, None] * (p1 - p0)
    N = n0 + s[:, None] * (n1 - n0)
    norm = np.linalg.norm(N, axis=1, keepdims=True)
    N = np.where(norm > 1e-9, N / np.where(norm > 1e-9, norm, 1.0), n0)  # a flip through 0 keeps n0 (then off its path)
    return P, N, a0 + s * da


def resample(doc: dict, dmg) -> tuple[Motion | None, str | None]:
    """The re-sampled motion, or (None, why) when a contact leaves its path."""
    samples = doc["trajectory"]["samples"]
    pose = start_poses(doc, dmg)
    trackers = {g: PathTracker(dmg, nodes) for g, nodes in gripper_paths(doc).items()}
    rows: list[tuple] = []
    for g in (1, 2):  # both start poses, at rest
        o = pose[3 - g]
        n0 = int(doc["start"][str(g)]["node"])
        rows.append((-1, g, "at rest", pose[g][0][None], pose[g][1][None], np.array([pose[g][2]]),
                     np.array([pose[g][3]]), [n0], [n0], [0.0], tuple(o)))
    for i, s in enumerate(samples):
        g = int(s["gripper"])
        p0, n0, _, a0 = pose[g]
        p1, n1, a1 = np.asarray(s["position"], float), np.asarray(s["normal"], float), float(s["angle"])
        da = turn(a0, a1)
        dist = float(np.linalg.norm(p1 - p0))
        count = max(int(math.ceil(max(dist / STEP, abs(da) / ANGLE_STEP))), 1)
        P, N, A = _interp(p0, p1, n0, n1 / max(np.linalg.norm(n1), 1e-300), a0, da, count)
        na, nb, fr, W = [], [], [], []
        for q, qn in zip(P, N):
            hit = trackers[g].locate(q, qn)
            if hit is None:
                return None, (f"sample {i} (t = {float(s['t']):.3f} s): gripper {g}'s contact passes "
                              f"{np.round(q, 4).tolist()} m, normal {np.round(qn, 3).tolist()}, off its path (more "
                              f"than {ON_PATH_TOL * 1000:.1f} mm or {math.degrees(NORMAL_TOL):.1f} deg) after node "
                              f"{trackers[g].nodes[trackers[g].k]}")
            a, b, f = hit
            na.append(a)
            nb.append(b)
            fr.append(f)
            W.append(dmg.widths[a] + f * (dmg.widths[b] - dmg.widths[a]))
        what = "sliding" if dist > 1e-9 else ("turning in place" if abs(da) > 1e-9 else "at rest")
        rows.append((i, g, what, P, N, np.array(W), A, na, nb, fr, tuple(pose[3 - g])))
        pose[g] = [P[-1], N[-1], float(W[-1]), float(a1)]
    return _stack(rows), None


def _stack(rows) -> Motion:
    cnt = [len(r[3]) for r in rows]
    rep = np.repeat
    other = tuple(np.array([r[10][k] for r, c in zip(rows, cnt) for _ in range(c)], float) for k in range(4))
    return Motion(rep([r[0] for r in rows], cnt), rep([r[1] for r in rows], cnt), [r[2] for r, c in zip(rows, cnt) for _ in range(c)],
                  np.concatenate([r[3] for r in rows]), np.concatenate([r[4] for r in rows]),
                  np.concatenate([r[5] for r in rows]), np.concatenate([r[6] for r in rows]),
                  np.concatenate([np.asarray(r[7], int) for r in rows]), np.concatenate([np.asarray(r[8], int) for r in rows]),
                  np.concatenate([np.asarray(r[9], float) for r in rows]), other)


def final_poses(doc: dict, dmg) -> dict[int, list]:
    """Each gripper's pose after the last sample (its start pose if it never moves)."""
    pose = start_poses(doc, dmg)
    for s in doc["trajectory"]["samples"]:
        pose[int(s["gripper"])] = [np.asarray(s["position"], float), np.asarray(s["normal"], float), None, float(s["angle"])]
    return pose
