"""Collision checks of the gripper body with python-fcl.

The gripper model (boxes, :class:`dmgplan.model.config.GripperModel`) becomes one triangle mesh in the
gripper frame for each pinch width. For a planar face (one normal) the mesh is pre-rotated once to
each of the K sampled orientations -- a *fan* of K BVHs built once -- so that checking a pose only
moves a BVH by a translation. Poses with their own normal (curved faces) use one BVH and a full
transform. The tray and the obstacles are FCL objects built once and placed by transforms.

FCL tests surfaces: a gripper box wholly inside the tray's material touches no triangle. The DMG
builder therefore also tests a probe point inside the palm against the solid (winding number), see
:func:`dmgplan.dmg.build.build_dmg`.
"""

from __future__ import annotations

import fcl
import numpy as np

from dmgplan.geometry.frames import gripper_rotation
from dmgplan.model.gripper import GripperModel

_REQUEST = fcl.CollisionRequest()

TOUCH_TOL = 1e-6
"""Contact tolerance (m): gripper boxes are grown by this much per side in collision checks."""


def bvh_model(vertices, faces) -> fcl.BVHModel:
    """An FCL BVH (OBB-RSS) of a triangle mesh; vertices (V, 3) m, faces (F, 3) int."""
    m = fcl.BVHModel()
    v = np.ascontiguousarray(vertices, dtype=float)
    f = np.ascontiguousarray(faces, dtype=np.int32)
    m.beginModel(len(v), len(f))
    m.addSubModel(v, f)
    m.endModel()
    return m


def tray_object(tray_mesh) -> fcl.CollisionObject:
    """FCL object of a tray mesh (:class:`dmgplan.model.mesh.TrayMesh`) at the identity pose.

    The BVH is built once per mesh and kept on it, so the builder, the target-angle clearance and
    any later query share it. It holds :meth:`dmgplan.model.mesh.TrayMesh.collision_triangles`: convex
    parts by their hull, so that a finely tessellated plate costs as little to test as a coarse one.
    """
    obj = tray_mesh.derived.get("fcl_object")
    if obj is None:
        tri = tray_mesh.collision_triangles()
        faces = np.arange(3 * len(tri)).reshape(-1, 3)
        obj = tray_mesh.derived["fcl_object"] = fcl.CollisionObject(bvh_model(tri.reshape(-1, 3), faces), fcl.Transform())
    return obj


def box_objects(boxes, rotation, translation) -> list[fcl.CollisionObject]:
    """Solid FCL boxes placed by one rigid transform: the only place boxes become FCL objects.

    Parameters
    ----------
    boxes : iterable of (center, size)
        Box centres (3,) and full extents (3,) in a local frame (m), e.g. the gripper frame.
    rotation : array_like, shape (3, 3)
        Rotation of the local frame in the tray frame.
    translation : array_like, shape (3,)
        Origin of the local frame in the tray frame (m).
    """
    R = np.asarray(rotation, float)
    t = np.asarray(translation, float)
    return [fcl.CollisionObject(fcl.Box(*map(float, s)), fcl.Transform(R, R @ np.asarray(c, float) + t))
            for c, s in boxes]


def place_box(obj: fcl.CollisionObject, center, rotation, translation) -> None:
    """Move an FCL box made by :func:`box_objects` to another rigid transform, as
    ``box_objects([(center, size)], rotation, translation)`` would place it (the same transform,
    so every query gives the same answer), without making a new object."""
    R = np.asarray(rotation, float)
    obj.setTransform(fcl.Transform(R, R @ np.asarray(center, float) + np.asarray(translation, float)))


_BOX_CORNERS = np.array([[-1, -1, -1], [-1, -1, 1], [-1, 1, -1], [-1, 1, 1],
                         [1, -1, -1], [1, -1, 1], [1, 1, -1], [1, 1, 1]], dtype=float) / 2.0
_BOX_FACES = np.array([[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4],
                       [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]], dtype=np.int64)
"""The unit box's 8 corners and 12 outward triangles (trimesh's vertex and face order)."""


def box_mesh(center, size, rotation=None) -> tuple[np.ndarray, np.ndarray]:
    """A box as a triangle mesh: vertices (8, 3) m and outward faces (12, 3).

    Parameters
    ----------
    center : array_like, shape (3,)
        m.
    size : array_like, shape (3,)
        Full extents (m).
    rotation : array_like, shape (3, 3), optional
    """
    v = _BOX_CORNERS * np.asarray(size, float)
    if rotation is not None:
        v = v @ np.asarray(rotation, float).T
    return v + np.asarray(center, float), _BOX_FACES.copy()


def _row_groups(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, axis=0, return_inverse=True)`` (rows sorted lexicographically, compared as
    floats) by one lexsort, several times faster: distinct rows (G, C) and each row's group (N,)."""
    order = np.lexsort(keys.T[::-1])
    s = keys[order]
    new = np.r_[True, np.any(s[1:] != s[:-1], axis=1)]
    inv = np.empty(len(keys), dtype=np.intp)
    inv[order] = np.cumsum(new) - 1
    return s[new], inv


class _Fan:
    """The gripper pre-rotated to each of K sampled angles: one BVH per angle, built when first used."""

    def __init__(self, vertices, faces, rotations):
        self.v, self.f, self.R = vertices, faces, rotations
        self.objects: dict[int, fcl.CollisionObject] = {}

    def __getitem__(self, k: int) -> fcl.CollisionObject:
        o = self.objects.get(k)
        if o is None:
            o = self.objects[k] = fcl.CollisionObject(bvh_model(self.v @ self.R[k].T, self.f), fcl.Transform())
        return o

    def __len__(self) -> int:
        return len(self.R)


class GripperGeometry:
    """FCL geometry of a gripper model, cached per pinch width and face normal.

    Parameters
    ----------
    gripper : GripperModel
    angle_samples : int
        K, the number of sampled orientations ``theta_k = 2 pi k / K``.
    """

    def __init__(self, gripper: GripperModel, angle_samples: int):
        self.gripper = gripper
        self.k = int(angle_samples)
        self.thetas = 2.0 * np.pi * np.arange(self.k) / self.k
        self._local: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._fans: dict[tuple, _Fan] = {}
        self._free: dict[float, fcl.CollisionObject] = {}

    @staticmethod
    def _wkey(width: float) -> float:
        return round(float(width), 6)

    def local_mesh(self, width: float) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (V, 3) and faces (F, 3) of the gripper in its own frame for a pinch width (m).

        Each box is grown by :data:`TOUCH_TOL` per side, so that a box exactly touching a surface
        (a palm face flush with the tray's rim on a lattice point) is decided the same way whatever
        the floating-point round-off: touching counts as a collision (the safe side for a robot).
        """
        key = self._wkey(width)
        if key not in self._local:
            boxes = [box_mesh(c, s + 2 * TOUCH_TOL) for _, c, s in self.gripper.boxes_at(key)]
            self._local[key] = (np.concatenate([v for v, _ in boxes]),
                                np.concatenate([f + 8 * i for i, (_, f) in enumerate(boxes)]))
        return self._local[key]

    def fan(self, normal, width: float) -> _Fan:
        """K FCL objects of the gripper pre-rotated to each sampled angle about ``normal``.

        Indexed by the angle; each BVH is built the first time its angle is asked for (a pose
        decided without FCL costs none).
        """
        key = (tuple(np.round(np.asarray(normal, float), 9)), self._wkey(width))
        if key not in self._fans:
            v, f = self.local_mesh(width)
            self._fans[key] = _Fan(v, f, gripper_rotation(np.asarray(normal, float), self.thetas))  # (K, 3, 3)
        return self._fans[key]

    def free_object(self, width: float) -> fcl.CollisionObject:
        """One FCL object of the gripper (own frame) to be placed with full transforms."""
        key = self._wkey(width)
        if key not in self._free:
            v, f = self.local_mesh(key)
            self._free[key] = fcl.CollisionObject(bvh_model(v, f), fcl.Transform())
        return self._free[key]

    def poses_collide(self, points, normals, widths, angle_index, target: fcl.CollisionObject,
                      thetas=None, group_min: int = 8, known=None) -> np.ndarray:
        """Whether the gripper at each pose hits ``target``.

        Parameters
        ----------
        points, normals : array_like, shape (N, 3)
            Contacts (m) and outward normals.
        widths : array_like, shape (N,)
            Pinch widths (m).
        angle_index : array_like of int, shape (N,)
            Sampled angle of each pose (``theta = 2 pi k / K``); ignored where ``thetas`` is given.
        target : fcl.CollisionObject
        thetas : array_like, shape (N,), optional
            Arbitrary angles (rad): then every pose uses a full transform.
        group_min : int
            Poses sharing a normal and width use a pre-rotated fan when at least this many, and
            more than K (a fan costs K BVHs: for the poses of a single point it only costs time
            and memory, e.g. on meshes whose pinch width varies from point to point).
        known : array_like of int, shape (N,), optional
            Verdicts already certain (1 collides, 0 free, -1 unknown), e.g. from
            :class:`dmgplan.dmg.precheck.PoseCheck`: only the unknown poses go to FCL, each by the same
            path (fan or full transform) as without it, so the verdicts are the same.

        Returns
        -------
        ndarray of bool, shape (N,)
        """
        pts = np.asarray(points, float).reshape(-1, 3)
        nrm = np.asarray(normals, float).reshape(-1, 3)
        wid = np.asarray(widths, float).reshape(-1)
        out = np.zeros(len(pts), dtype=bool)
        if len(pts) == 0:
            return out
        todo = np.ones(len(pts), dtype=bool)
        if known is not None:
            known = np.asarray(known).reshape(-1)
            out[:] = known == 1
            todo = known < 0
        if not todo.any():
            return out
        if thetas is not None:
            sel = np.flatnonzero(todo)
            self._free_loop(pts, nrm, wid, np.asarray(thetas, float).reshape(-1), sel, target, out)
            return out
        kidx = np.asarray(angle_index, dtype=int).reshape(-1)
        keys = np.concatenate([np.round(nrm, 9), np.round(wid, 6)[:, None]], axis=1)
        uniq, inv = _row_groups(keys)
        size = np.bincount(inv, minlength=len(uniq))
        # the poses to check, by group (in their own order within a group)
        need = np.flatnonzero(todo)
        need = need[np.argsort(inv[need], kind="stable")]
        cut = np.flatnonzero(np.r_[True, inv[need][1:] != inv[need][:-1], True])
        for a, b in zip(cut[:-1].tolist(), cut[1:].tolist()):
            sel = need[a:b]
            g = inv[sel[0]]
            if size[g] >= max(group_min, self.k + 1):
                fan = self.fan(uniq[g, :3], uniq[g, 3])
                res = fcl.CollisionResult()
                hits = []
                append = hits.append
                fcl_collide = fcl.collide
                for p, k in zip(pts[sel], kidx[sel].tolist()):
                    o = fan[k]
                    o.setTranslation(p)
                    append(fcl_collide(o, target, _REQUEST, res))
                    if len(res.contacts) > 64:  # the result object accumulates contacts: reset it
                        res = fcl.CollisionResult()
                out[sel] = np.asarray(hits) > 0
            else:
                self._free_loop(pts, nrm, wid, self.thetas[kidx], sel, target, out)
        return out

    def _free_loop(self, pts, nrm, wid, th, sel, target, out) -> None:
        if len(sel) == 0:
            return
        Rs = gripper_rotation(nrm[sel], th[sel])
        for j, i in enumerate(sel):
            o = self.free_object(wid[i])
            o.setTransform(fcl.Transform(Rs[j], pts[i]))
            out[i] = fcl.collide(o, target, _REQUEST, fcl.CollisionResult()) > 0
