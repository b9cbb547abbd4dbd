"""Obstacles: the things a sliding gripper must not sweep through (boxes, meshes, gripper bodies).

An :class:`Obstacle` is FCL geometry at its pose in the tray frame with its axis-aligned bounds (and
per-part bounds, for the broadphase of :meth:`dmgplan.dmg.samples.SlideSamples.candidates`). An
:class:`dmgplan.dmg.overlay.ObstacleSet` raises the cost of the DMG's edges whose slides hit them.
"""

from __future__ import annotations

import itertools
import weakref
from dataclasses import dataclass, field

import fcl
import numpy as np

from dmgplan.dmg.collision import GripperGeometry, box_objects, bvh_model
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.model.objects import ObjectGeometry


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
        g = ObjectGeometry.box(center, size, rotation, name)  # the one check of a box's numbers
        c, s = g.center, g.size
        R = np.eye(3) if rotation is None else g.rotation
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
        ``width`` (m) and orientation ``theta`` (rad).

        The FCL boxes and bounds of a pose are built once per gripper geometry and shared by the
        bodies of that pose under other names (:meth:`renamed`; obstacles are never modified).
        """
        p, n = np.asarray(position, float), np.asarray(normal, float)
        key = (p.tobytes(), n.tobytes(), float(width), float(theta))
        memo = _BODIES.get(geom)
        if memo is None:
            memo = _BODIES[geom] = {}
        body = memo.get(key)
        if body is None:
            if len(memo) >= _BODIES_MAX:
                memo.clear()
            body = memo[key] = cls._gripper(geom, p, n, width, theta, name)
        return body if body.name == name else body.renamed(name)

    def renamed(self, name: str) -> Obstacle:
        """The same geometry (the same FCL objects, bounds and spec) under another name."""
        ob = Obstacle(name, list(self.objs), self.lo, self.hi, self.kind, {**self.spec, "name": name},
                      self.part_lo, self.part_hi)
        recipe = getattr(self, "_recipe", None)
        if recipe is not None:
            method, args = recipe
            ob._recipe = (method, (*args[:3], name, *args[4:])) if method == "_from_boxes" else recipe
        return ob

    @classmethod
    def _gripper(cls, geom: GripperGeometry, position, normal, width: float, theta: float, name: str) -> Obstacle:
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


_BODIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Per gripper geometry: the gripper bodies built, by pose (:meth:`Obstacle.gripper`)."""

_BODIES_MAX = 20_000


def _rebuild_obstacle(method: str, args: tuple) -> Obstacle:
    return getattr(Obstacle, method)(*args)
