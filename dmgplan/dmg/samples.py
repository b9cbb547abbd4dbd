"""Gripper poses sampled along every edge of a DMG, with their world bounds (the obstacle checks' input).

An edge's slide is the gripper body moving from node u to node v at the edge's angle; it is
sampled at both ends and every ``slide_step`` in between (the same samples as the build). An
obstacle hits an edge when the **whole gripper body** (fingers, palm, body) intersects it at one of
the samples, checked with python-fcl after a vectorised bounding-box broadphase.
"""

from __future__ import annotations

from functools import cached_property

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
        self._dmg = dmg
        self._transforms: dict[int, fcl.Transform] = {}  # built on first use, reused across obstacles

    @cached_property
    def _index(self) -> dict[str, np.ndarray]:
        """Which edge each sample belongs to and where along it (cheap; the poses come on demand)."""
        dmg = self._dmg
        u, v = dmg.edges[:, 0], dmg.edges[:, 1]
        d = np.linalg.norm(dmg.positions[v] - dmg.positions[u], axis=1)
        n = np.maximum(np.ceil(d / self.slide_step - 1e-9).astype(int), 1) + 1  # samples incl. both ends
        edge = np.repeat(np.arange(dmg.n_edges), n)
        first = np.cumsum(n) - n  # index of each edge's first sample, shape (E,)
        s = (np.arange(len(edge)) - np.repeat(first, n)) / np.repeat(n - 1, n) if len(n) else np.zeros(0)
        S, nb = len(edge), len(self.geom.gripper.boxes)
        return {"edge": edge, "first": first, "count": n, "s": s, "thetas": self.angles[edge],
                "points": np.empty((S, 3)), "normals": np.empty((S, 3)), "widths": np.empty(S),
                "rotations": np.empty((S, 3, 3)), "box_lo": np.empty((S, nb, 3)), "box_hi": np.empty((S, nb, 3)),
                "all_lo": np.empty((S, 3)), "all_hi": np.empty((S, 3)), "done": np.zeros(S, dtype=bool)}

    def _ensure(self, idx=None) -> dict[str, np.ndarray]:
        """The pose arrays with the samples ``idx`` (all when None) computed: each sample's values
        depend on it alone, so samples computed now or with others are the same to the bit."""
        a = self._index
        if idx is None:
            need = np.flatnonzero(~a["done"])
        else:  # the asked samples not yet computed, each once, ascending
            ask = np.zeros(len(a["done"]), dtype=bool)
            ask[idx] = True
            need = np.flatnonzero(ask & ~a["done"])
        if len(need):
            pts, nrm, wid = self._dmg.edge_samples(a["edge"][need], a["s"][need])
            R = gripper_rotation(nrm, a["thetas"][need])  # (k, 3, 3)
            lo, hi = self._box_bounds(pts, R, wid)
            a["points"][need], a["normals"][need], a["widths"][need], a["rotations"][need] = pts, nrm, wid, R
            a["box_lo"][need], a["box_hi"][need] = lo, hi
            a["all_lo"][need], a["all_hi"][need] = lo.min(axis=1), hi.max(axis=1)
            a["done"][need] = True
        return a

    edge = property(lambda self: self._index["edge"], doc="Edge of each sample, shape (S,).")
    first = property(lambda self: self._index["first"], doc="Index of each edge's first sample, shape (E,).")
    count = property(lambda self: self._index["count"], doc="Samples of each edge (both ends included), shape (E,).")
    s = property(lambda self: self._index["s"], doc="Position of each sample along its edge, 0..1, shape (S,).")
    thetas = property(lambda self: self._index["thetas"], doc="Gripper angle of each sample (rad), shape (S,).")
    points = property(lambda self: self._ensure()["points"], doc="Contact of each sample (m), shape (S, 3).")
    normals = property(lambda self: self._ensure()["normals"], doc="Outward normal of each sample, shape (S, 3).")
    widths = property(lambda self: self._ensure()["widths"], doc="Pinch width of each sample (m), shape (S,).")
    rotations = property(lambda self: self._ensure()["rotations"], doc="Gripper rotation of each sample, (S, 3, 3).")
    box_lo = property(lambda self: self._ensure()["box_lo"], doc="Lower corner of each box at each sample (m), (S, B, 3).")
    box_hi = property(lambda self: self._ensure()["box_hi"], doc="Upper corner of each box at each sample (m), (S, B, 3).")
    all_lo = property(lambda self: self._ensure()["all_lo"], doc="Lower corner of the whole gripper per sample (m), (S, 3).")
    all_hi = property(lambda self: self._ensure()["all_hi"], doc="Upper corner of the whole gripper per sample (m), (S, 3).")

    def _box_bounds(self, points, rotations, widths) -> tuple[np.ndarray, np.ndarray]:
        """World bounds of each gripper box at each sample, shapes (S, B, 3) (m).

        A box with centre c and half extents h (gripper frame) has world centre ``p + R c`` and
        world half extents ``|R| h`` (entry-wise absolute value of R).
        """
        S = len(points)
        nb = len(self.geom.gripper.boxes)
        lo = np.empty((S, nb, 3))
        hi = np.empty((S, nb, 3))
        absR = np.abs(rotations)
        wkey = np.round(widths, 6)
        srt = np.sort(wkey)
        for w in srt[np.concatenate(([True], srt[1:] != srt[:-1]))] if len(srt) else srt:  # distinct widths, ascending
            sel = np.flatnonzero(wkey == w)
            for b, (_, c, size) in enumerate(self.geom.gripper.boxes_at(w)):
                centre = points[sel] + rotations[sel] @ c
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
            a = self._ensure()
            idx = np.arange(len(a["edge"]))
            near = np.all(a["all_lo"] <= obstacle.hi, axis=1) & np.all(a["all_hi"] >= obstacle.lo, axis=1)
        else:
            e = np.asarray(edges, dtype=int)
            cnt = self.count[e]
            idx = np.repeat(self.first[e], cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
            a = self._ensure(idx)
            near = np.all(a["all_lo"][idx] <= obstacle.hi, axis=1) & np.all(a["all_hi"][idx] >= obstacle.lo, axis=1)
        idx = idx[near]
        lo, hi = a["box_lo"][idx][:, :, None, :], a["box_hi"][idx][:, :, None, :]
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
        a = self._index  # the candidates' poses are computed (candidates)
        rot, pts, wid = a["rotations"], a["points"], a["widths"]
        for i, e, pm in zip(cand.tolist(), self.edge[cand].tolist(), parts.tolist()):
            if e == done:
                continue
            tf = tfs.get(i)
            if tf is None:
                tf = tfs[i] = fcl.Transform(rot[i], pts[i])
            o = self.geom.free_object(wid[i])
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
