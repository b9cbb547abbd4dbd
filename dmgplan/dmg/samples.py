"""Gripper poses sampled along every edge of a DMG, with their world bounds (the obstacle checks' input).

An edge's slide is the gripper body moving from node u to node v at the edge's angle; it is
sampled at both ends and every ``slide_step`` in between (the same samples as the build). An
obstacle hits an edge when the **whole gripper body** (fingers, palm, body) intersects it at one of
the samples, checked with python-fcl after a vectorised bounding-box broadphase.
"""

from __future__ import annotations

import fcl
import numpy as np

from dmgplan.dmg.collision import GripperGeometry
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.geometry.arcs import arcs_to_mask
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.model.gripper import GripperModel


class SlideSamples:
    """Gripper poses sampled along every edge of a DMG, with their world bounding boxes.

    Parameters
    ----------
    dmg : DMG
    gripper : GripperModel
    slide_step : float
        Sample spacing along an edge (m); the build's value by default.
    """

    def __init__(self, dmg: DMG, gripper: GripperModel, slide_step: float | None = None):
        res = dmg.resolution
        k = res.angle_samples
        self.geom = GripperGeometry(gripper, k)
        self.slide_step = float(slide_step or res.slide_step)
        self.angles = edge_angles(dmg, k)
        u, v = dmg.edges[:, 0], dmg.edges[:, 1]
        d = np.linalg.norm(dmg.positions[v] - dmg.positions[u], axis=1)
        n = np.maximum(np.ceil(d / self.slide_step - 1e-9).astype(int), 1) + 1  # samples incl. both ends
        self.edge = np.repeat(np.arange(dmg.n_edges), n)
        self.first = np.cumsum(n) - n  # index of each edge's first sample, shape (E,)
        self.count = n
        first = np.repeat(self.first, n)
        s = (np.arange(len(self.edge)) - first) / np.repeat(n - 1, n) if len(n) else np.zeros(0)
        self.s = s
        self.points, self.normals, self.widths = dmg.edge_samples(self.edge, s)
        self.thetas = self.angles[self.edge]
        self.rotations = gripper_rotation(self.normals, self.thetas)  # (S, 3, 3)
        self.box_lo, self.box_hi = self._box_bounds()
        self._transforms: dict[int, fcl.Transform] = {}  # built on first use, reused across obstacles
        self.all_lo = self.box_lo.min(axis=1)
        self.all_hi = self.box_hi.max(axis=1)

    def _box_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World bounds of each gripper box at each sample, shapes (S, B, 3) (m).

        A box with centre c and half extents h (gripper frame) has world centre ``p + R c`` and
        world half extents ``|R| h`` (entry-wise absolute value of R).
        """
        S = len(self.points)
        nb = len(self.geom.gripper.boxes)
        lo = np.empty((S, nb, 3))
        hi = np.empty((S, nb, 3))
        absR = np.abs(self.rotations)
        wkey = np.round(self.widths, 6)
        for w in np.unique(wkey):
            sel = np.flatnonzero(wkey == w)
            for b, (_, c, size) in enumerate(self.geom.gripper.boxes_at(w)):
                centre = self.points[sel] + self.rotations[sel] @ c
                half = absR[sel] @ (size / 2)
                lo[sel, b] = centre - half
                hi[sel, b] = centre + half
        return lo, hi

    def candidates(self, obstacle: Obstacle, edges=None) -> tuple[np.ndarray, np.ndarray]:
        """Broadphase: samples where some gripper box's bounds overlap some obstacle part's bounds.

        ``edges`` restricts the search to those edges' samples. Returns the sample indices (C,) and
        which obstacle parts they overlap, bool (C, M).
        """
        if edges is None:
            idx = np.arange(len(self.points))
        else:
            e = np.asarray(edges, dtype=int)
            idx = np.repeat(self.first[e], self.count[e]) + (np.arange(self.count[e].sum()) - np.repeat(np.cumsum(self.count[e]) - self.count[e], self.count[e]))
        if edges is None:
            near = np.all(self.all_lo <= obstacle.hi, axis=1) & np.all(self.all_hi >= obstacle.lo, axis=1)
        else:
            near = np.all(self.all_lo[idx] <= obstacle.hi, axis=1) & np.all(self.all_hi[idx] >= obstacle.lo, axis=1)
        idx = idx[near]
        lo, hi = self.box_lo[idx][:, :, None, :], self.box_hi[idx][:, :, None, :]
        ov = np.all(lo <= obstacle.part_hi[None, None], axis=3) & np.all(hi >= obstacle.part_lo[None, None], axis=3)
        parts = ov.any(axis=1)  # (C, M)
        keep = parts.any(axis=1)
        return idx[keep], parts[keep]

    def edges_hitting(self, obstacle: Obstacle, edges=None) -> np.ndarray:
        """Sorted ids of the edges (all, or among ``edges``) with a sample where the gripper body
        intersects ``obstacle``.

        Broadphase on box bounds, then FCL on the candidates of each edge until one hits.
        """
        cand, parts = self.candidates(obstacle, edges)
        if len(cand) == 0:
            return np.zeros(0, dtype=int)
        order = np.lexsort((self.s[cand], self.edge[cand]))
        cand, parts = cand[order], parts[order]
        hit_edges = []
        done = -1
        res = fcl.CollisionResult()
        req = fcl.CollisionRequest()
        objs = obstacle.objs
        single = parts.shape[1] == 1
        tfs = self._transforms
        for i, e, pm in zip(cand.tolist(), self.edge[cand].tolist(), parts.tolist()):
            if e == done:
                continue
            tf = tfs.get(i)
            if tf is None:
                tf = tfs[i] = fcl.Transform(self.rotations[i], self.points[i])
            o = self.geom.free_object(self.widths[i])
            o.setTransform(tf)
            for j in ((0,) if single else (j for j, on in enumerate(pm) if on)):
                if fcl.collide(o, objs[j], req, res):
                    hit_edges.append(e)
                    done = e
                    break
            if len(res.contacts) > 64:
                res = fcl.CollisionResult()
        return np.array(hit_edges, dtype=int)


def edge_angles(dmg: DMG, k: int) -> np.ndarray:
    """Slide angle of every edge (rad): the DMG's own where known, else the middle of the largest
    common run of the two arcs sampled at K angles (imported DMGs)."""
    ang = dmg.edge_angles.copy()
    missing = np.flatnonzero(~np.isfinite(ang))
    if len(missing):
        from dmgplan.dmg.build import largest_run_middle

        u, v = dmg.edges[missing, 0], dmg.edges[missing, 1]
        mu = arcs_to_mask(dmg.arc_start[u], dmg.arc_end[u], k)
        mv = arcs_to_mask(dmg.arc_start[v], dmg.arc_end[v], k)
        inter = mu & mv
        empty = ~inter.any(axis=1)
        inter[empty] = mu[empty]
        inter[~inter.any(axis=1)] = True
        ang[missing] = 2 * np.pi * largest_run_middle(inter) / k
    return ang
