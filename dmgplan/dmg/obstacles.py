"""Obstacles on a built DMG: raising (or blocking) the cost of edges whose slide hits them.

An edge's slide is the gripper body moving from node u to node v at the edge's angle; it is
sampled at both ends and every ``slide_step`` in between (the same samples as the build). An
obstacle -- a box, a mesh, or another gripper at a pose -- raises the cost of every edge with a
sample at which the **whole gripper body** (fingers, palm, body) intersects it, checked with
python-fcl after a vectorised bounding-box broadphase. Adding or removing an obstacle rechecks only
the edges whose samples' bounds overlap it; the graph is never rebuilt.

Costs: ``cost = length * factor`` for a penalised edge (``factor`` default 1000), or ``inf`` when
blocking. The penalty lets a path go through when nothing else exists, and the planner reports
which edges of a path were penalised and by which obstacle.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import fcl
import numpy as np

from dmgplan.dmg.collision import GripperGeometry, box_objects, bvh_model
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InputError
from dmgplan.geometry.arcs import arcs_to_mask
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.model.gripper import GripperModel

DEFAULT_FACTOR = 1000.0
"""Default multiplier of the length of an edge whose slide hits an obstacle."""


@dataclass
class Obstacle:
    """Something the sliding gripper must not sweep through.

    Attributes
    ----------
    name : str
    objs : list of fcl.CollisionObject
        FCL geometry at its pose (tray frame). Boxes are FCL box primitives, which are solid: a
        gripper wholly inside a box obstacle is a collision too.
    lo, hi : ndarray, shape (3,)
        Axis-aligned bounds (m).
    kind : str
        ``box``, ``mesh`` or ``gripper``.
    spec : dict
        JSON description (for plans).
    """

    name: str
    objs: list
    lo: np.ndarray
    hi: np.ndarray
    kind: str
    spec: dict = field(default_factory=dict)
    part_lo: np.ndarray | None = None
    part_hi: np.ndarray | None = None

    def __post_init__(self):
        if self.part_lo is None:
            self.part_lo = self.lo[None, :].copy()
            self.part_hi = self.hi[None, :].copy()

    @classmethod
    def box(cls, center, size, rotation=None, name: str = "box") -> Obstacle:
        """A box obstacle: centre (3,) m, full extents (3,) m, rotation (3, 3) in the tray frame."""
        c = np.asarray(center, float).reshape(3)
        s = np.asarray(size, float).reshape(3)
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(s))):
            raise InputError(f"obstacle {name}: centre and size must be finite numbers")
        if np.any(s <= 0):
            raise InputError(f"obstacle {name}: box size must be positive in x, y and z, got {s.tolist()}")
        R = np.eye(3) if rotation is None else np.asarray(rotation, float)
        spec = {"type": "box", "center": c.tolist(), "size": s.tolist()}
        if rotation is not None:
            spec["rotation"] = R.tolist()
        # the box centre is given in the tray frame: rotate the box about its own centre
        return cls._from_boxes([(np.zeros(3), s)], R, c, name, "box", spec)

    @classmethod
    def from_mesh(cls, mesh, transform=None, name: str = "mesh") -> Obstacle:
        """A mesh obstacle (m, tray frame), optionally moved by a 4x4 ``transform``."""
        m = mesh.copy()
        if transform is not None:
            m.apply_transform(np.asarray(transform, float))
        return cls._from_mesh(m, name, "mesh", {"type": "mesh", "faces": int(len(m.faces))})

    @classmethod
    def gripper(cls, geom: GripperGeometry, position, normal, width: float, theta: float,
                name: str = "gripper") -> Obstacle:
        """The whole body of a gripper grasping at ``position`` (m) with ``normal``, pinch
        ``width`` (m) and orientation ``theta`` (rad)."""
        R = gripper_rotation(np.asarray(normal, float), float(theta))
        boxes = [(c, s) for _, c, s in geom.gripper.boxes_at(width)]
        spec = {"type": "gripper", "position": [float(x) for x in position], "normal": [float(x) for x in normal],
                "width": float(width), "angle": float(theta)}
        return cls._from_boxes(boxes, R, np.asarray(position, float), name, "gripper", spec)

    @classmethod
    def _from_boxes(cls, boxes, R, t, name: str, kind: str, spec: dict) -> Obstacle:
        """Solid FCL boxes ``(center, size)`` given in a frame at rotation R, translation t."""
        corners = []
        signs = np.array(list(itertools.product((-1, 1), repeat=3)), float)
        objs = box_objects(boxes, R, t)
        for c, s in boxes:
            wc = R @ np.asarray(c, float) + t
            corners.append(wc + (signs * np.asarray(s, float) / 2) @ R.T)
        plo = np.array([c.min(axis=0) for c in corners])
        phi = np.array([c.max(axis=0) for c in corners])
        ob = cls(name, objs, plo.min(axis=0), phi.max(axis=0), kind, {"name": name, **spec}, plo, phi)
        ob._recipe = ("_from_boxes", ([(np.asarray(c, float), np.asarray(s, float)) for c, s in boxes],
                                      np.asarray(R, float), np.asarray(t, float), name, kind, spec))
        return ob

    @classmethod
    def _from_mesh(cls, m, name: str, kind: str, spec: dict) -> Obstacle:
        return cls._from_arrays(np.asarray(m.vertices, float), np.asarray(m.faces), name, kind, spec)

    @classmethod
    def _from_arrays(cls, vertices: np.ndarray, faces: np.ndarray, name: str, kind: str, spec: dict) -> Obstacle:
        """A triangle mesh obstacle from vertices (V, 3) (m) and faces (F, 3)."""
        obj = fcl.CollisionObject(bvh_model(vertices, faces), fcl.Transform())
        used = vertices[np.unique(faces)] if len(faces) else vertices
        ob = cls(name, [obj], used.min(axis=0), used.max(axis=0), kind, {"name": name, **spec})
        ob._recipe = ("_from_arrays", (vertices, faces, name, kind, spec))
        return ob

    def __reduce__(self):
        """Pickled as the recipe it was made from (FCL objects cannot be pickled), so that a planner
        can be sent to other processes (a Dask cluster); the copy is rebuilt with the same geometry."""
        recipe = getattr(self, "_recipe", None)
        if recipe is None:
            raise TypeError(f"obstacle {self.name!r} was not made by Obstacle.box/gripper/from_mesh and cannot be pickled")
        return (_rebuild_obstacle, recipe)


def _rebuild_obstacle(method: str, args: tuple) -> Obstacle:
    return getattr(Obstacle, method)(*args)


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


class ObstacleSet:
    """Obstacles attached to a DMG; keeps the DMG's edge costs in step with them.

    Parameters
    ----------
    dmg : DMG
        Its :attr:`DMG.costs` are updated in place on every add/remove.
    gripper : GripperModel
        The sliding gripper (its whole body is checked).
    factor : float
        Cost multiplier of a penalised edge.
    block : bool
        Block (infinite cost) instead of penalising.
    """

    def __init__(self, dmg: DMG, gripper: GripperModel, factor: float = DEFAULT_FACTOR, block: bool = False,
                 samples: SlideSamples | None = None):
        if not (math.isfinite(factor) and factor >= 1.0):
            raise InputError(f"penalty factor must be a number >= 1, got {factor}")
        self.dmg = dmg
        self.factor = float(factor)
        self.block = bool(block)
        self.samples = samples or SlideSamples(dmg, gripper)
        self._hits: dict[int, tuple[Obstacle, np.ndarray]] = {}
        self._count = np.zeros(dmg.n_edges, dtype=int)
        self._next = 0
        self._memo: dict[str, np.ndarray] = {}
        self._edge_memo: dict[str, dict[int, bool]] = {}  # per obstacle state: edge -> hit (lazy checks)
        self._grippers: dict[tuple, Obstacle] = {}  # gripper bodies by (node, angle, name)
        self.path_memo: dict[tuple, tuple] = {}
        self.tree_memo: dict[tuple, tuple] = {}  # shortest-path trees by (cost_key, start)
        self._keys: dict[int, tuple] = {}  # handle -> geometry key (cost_key)
        """Shortest paths under the current obstacle state (:func:`dmgplan.planning.ordering`)."""

    @property
    def geometry(self) -> GripperGeometry:
        """FCL geometry of the sliding gripper (to build gripper obstacles)."""
        return self.samples.geom

    def add(self, obstacle: Obstacle) -> int:
        """Add an obstacle; returns a handle for :meth:`remove`. Rechecks only nearby edges.

        The edges hit by a box or gripper obstacle are remembered by its geometry, so adding the
        same obstacle again (Algorithm 1 does) costs nothing.
        """
        key = self._key(obstacle)
        if key is not None and key in self._memo:
            hit = self._memo[key]
        else:
            hit = self.samples.edges_hitting(obstacle)
            if key is not None:
                self._memo[key] = hit
        h = self._next
        self._next += 1
        self._hits[h] = (obstacle, hit)
        np.add.at(self._count, hit, 1)
        self._apply(hit)
        return h

    def remove(self, handle: int) -> None:
        """Remove an obstacle by handle; its edges get their previous cost back exactly."""
        if handle not in self._hits:
            raise KeyError(f"no obstacle with handle {handle}")
        _, hit = self._hits.pop(handle)
        self._keys.pop(handle, None)
        np.subtract.at(self._count, hit, 1)
        self._apply(hit)

    @staticmethod
    def _key(obstacle: Obstacle) -> str | None:
        """Geometry key of a box or gripper obstacle (its spec without the name); None for meshes."""
        if obstacle.kind not in ("box", "gripper"):
            return None
        import json

        return json.dumps({k: v for k, v in obstacle.spec.items() if k != "name"}, sort_keys=True)

    def hits_among(self, obstacle: Obstacle, edges) -> np.ndarray:
        """Which of ``edges`` the obstacle hits (sorted ids), without attaching it.

        Answers are remembered per obstacle geometry and edge, so asking again about the same
        edges (Algorithm 1's lazy checks, every row of a batch) costs nothing.
        """
        edges = np.asarray(edges, dtype=int)
        key = self._key(obstacle)
        if key is None:
            return self.samples.edges_hitting(obstacle, edges)
        if key in self._memo:
            return np.intersect1d(self._memo[key], edges)
        known = self._edge_memo.setdefault(key, {})
        unknown = [int(e) for e in edges if int(e) not in known]
        if unknown:
            hit = set(self.samples.edges_hitting(obstacle, unknown).tolist())
            for e in unknown:
                known[e] = e in hit
        return np.array(sorted({int(e) for e in edges if known[int(e)]}), dtype=int)

    def state(self) -> tuple[int, ...]:
        """Handles of the attached obstacles: equal states mean equal edge costs (handles are never
        reused)."""
        return tuple(self._hits)

    def cost_key(self, names: bool = False) -> tuple:
        """What the edge costs depend on: the attached obstacles' geometry keys (a mesh obstacle,
        which has none, by its handle). Equal keys mean equal edge costs, whatever the handles, so
        results computed on the costs (shortest-path trees) can be reused when the same obstacles
        are attached again. ``names``: the obstacles' names too (for results that report them)."""
        key = self._keys
        out = []
        for h, (obstacle, _) in self._hits.items():
            if h not in key:
                g = self._key(obstacle)
                key[h] = ("g", g) if g is not None else ("h", str(h))
            out.append(key[h] + ((obstacle.name,) if names else ()))
        return tuple(sorted(set(out)))

    def clear(self) -> None:
        """Remove every obstacle."""
        for h in list(self._hits):
            self.remove(h)

    def _apply(self, edges: np.ndarray) -> None:
        costs = self.dmg.costs.copy()
        base = self.dmg.base_costs[edges]
        hit = self._count[edges] > 0
        raised = np.inf if self.block else base * self.factor
        costs[edges] = np.where(hit, raised, base)
        self.dmg.set_costs(costs)

    def penalised(self, edges=None) -> dict[int, list[str]]:
        """Penalised edges (all, or among ``edges``) -> names of the obstacles they hit."""
        out: dict[int, list[str]] = {}
        want = None if edges is None else set(int(e) for e in edges)
        for obstacle, hit in self._hits.values():
            for e in hit.tolist():
                if want is None or e in want:
                    out.setdefault(e, []).append(obstacle.name)
        return dict(sorted(out.items()))

    def obstacles(self) -> list[Obstacle]:
        """The obstacles currently attached."""
        return [o for o, _ in self._hits.values()]

    def gripper_obstacle(self, node: int, theta: float, name: str) -> Obstacle:
        """The sliding gripper's body standing at DMG ``node`` with angle ``theta``, as an obstacle
        (built once per node, angle and name, then reused: obstacles are never modified)."""
        key = (int(node), float(theta), name)
        cache = self._grippers
        if key not in cache:
            d = self.dmg
            cache[key] = Obstacle.gripper(self.geometry, d.positions[node], d.normals[node], d.widths[node], theta, name)
        return cache[key]
