"""Objects placed on the tray: their mass, centre of mass and geometry (an obstacle for the fingers).

An object file is YAML::

    name: mug
    mass: 0.25                 # kg
    units: m                   # of the lengths below (m, mm, cm, in)
    box: {center: [0.10, 0.0, 0.055], size: [0.08, 0.08, 0.10]}   # tray frame
    # or: mesh: mug.stl (relative to this file), pose: {xyz: [...], rpy: [...] (degrees)}
    com: [0.10, 0.0, 0.05]     # optional; default the box centre / the mesh's centre of mass

Objects are obstacles for the sliding grippers (Algorithm 1) and, when the COM is not given, their
masses and COMs are combined with the tray's to get the COM of the whole (docs/theory.md#frames).
An object carries its geometry as plain arrays (:class:`ObjectGeometry`); the collision geometry
(FCL) is made from it by :func:`dmgplan.dmg.objects.object_obstacle`, so reading an object loads no
collision library.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from dmgplan.errors import ConfigError, InputError, check_mass
from dmgplan.model.reader import UNIT_SCALE, ConfigReader, load_yaml


@dataclass(frozen=True, eq=False)
class ObjectGeometry:
    """The shape of an object on the tray, in the tray frame (m): a box, or a triangle mesh.

    Attributes
    ----------
    kind : {"box", "mesh"}
    center : ndarray, shape (3,), or None
        Box centre (box only).
    size : ndarray, shape (3,), or None
        Box full extents (box only).
    rotation : ndarray, shape (3, 3), or None
        Box rotation about its centre; None for axis-aligned (box only).
    vertices : ndarray, shape (V, 3), or None
        Mesh vertices (mesh only).
    faces : ndarray, shape (F, 3), or None
        Mesh triangles, indices into ``vertices`` (mesh only).

    Compared by identity: the collision geometry made from it is kept per instance.
    """

    kind: Literal["box", "mesh"]
    center: np.ndarray | None = None
    size: np.ndarray | None = None
    rotation: np.ndarray | None = None
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    @classmethod
    def box(cls, center, size, rotation=None, name: str = "box") -> ObjectGeometry:
        """A box: centre (3,) m, full extents (3,) m, rotation (3, 3), tray frame; checked finite and positive."""
        c = np.asarray(center, float).reshape(3)
        s = np.asarray(size, float).reshape(3)
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(s))):
            raise InputError(f"obstacle {name}: centre and size must be finite numbers")
        if np.any(s <= 0):
            raise InputError(f"obstacle {name}: box size must be positive in x, y and z, got {s.tolist()}")
        R = None if rotation is None else np.asarray(rotation, float)
        return cls("box", center=c, size=s, rotation=R)

    @classmethod
    def mesh(cls, vertices, faces) -> ObjectGeometry:
        """A triangle mesh: vertices (V, 3) m, faces (F, 3), tray frame."""
        return cls("mesh", vertices=np.array(vertices, dtype=float), faces=np.array(faces))

    def spec(self, name: str) -> dict:
        """Its JSON description (in plans): type, and centre/size/rotation of a box or the face count of a mesh."""
        if self.kind == "box":
            out = {"name": name, "type": "box", "center": self.center.tolist(), "size": self.size.tolist()}
            if self.rotation is not None:
                out["rotation"] = self.rotation.tolist()
            return out
        return {"name": name, "type": "mesh", "faces": int(len(self.faces))}


@dataclass
class TrayObject:
    """An object on the tray.

    Attributes
    ----------
    name : str
    mass : float
        kg (0 for a pure obstacle).
    com : ndarray, shape (3,)
        Its centre of mass (m, tray frame).
    geometry : ObjectGeometry
        Its shape (an obstacle for the grippers: :func:`dmgplan.dmg.objects.object_obstacle`).
    """

    name: str
    mass: float
    com: np.ndarray
    geometry: ObjectGeometry

    def to_dict(self) -> dict:
        return {"name": self.name, "mass_kg": self.mass, "com": self.com.tolist(), "geometry": self.geometry.spec(self.name)}


def box_object(center, size, mass: float = 0.0, name: str = "box") -> TrayObject:
    """A box object (centre (3,), size (3,), m, tray frame); its COM is its centre."""
    mass = check_mass(mass, f"object {name}'s mass")
    geo = ObjectGeometry.box(center, size, name=name)
    return TrayObject(name, float(mass), np.asarray(center, float).reshape(3), geo)


def load_object(path: str | Path) -> TrayObject:
    """Load an object YAML (see the module docstring); errors name the offending key."""
    path = Path(path)
    r = ConfigReader(load_yaml(path), str(path))
    r.check_keys({"name", "mass", "units", "box", "mesh", "pose", "com"})
    name = r.string("name", path.stem)
    s = UNIT_SCALE[r.string("units", "m", choices=list(UNIT_SCALE))]
    mass = r.mass("mass", 0.0)
    if r.has("box") == r.has("mesh"):
        raise r.fail("box", "exactly one of 'box' or 'mesh'")
    if r.has("box"):
        b = r.sub("box")
        b.check_keys({"center", "size", "rpy"})
        c = b.vector("center", 3) * s
        size = b.vector("size", 3) * s
        rot = None
        if b.has("rpy"):
            from scipy.spatial.transform import Rotation

            rot = Rotation.from_euler("xyz", b.vector("rpy", 3), degrees=True).as_matrix()
        geo = ObjectGeometry.box(c, size, rotation=rot, name=name)
        com = r.vector("com", 3) * s if r.has("com") else c
    else:
        from dmgplan.model.mesh import load_mesh

        mesh_path = (path.parent / r.string("mesh")).resolve()
        T = r.pose("pose", s)
        try:
            tm = load_mesh(mesh_path, units=r.string("units", "m"), transform=T)
        except InputError as exc:
            raise ConfigError(f"{path}: key 'mesh': {exc}") from exc
        geo = ObjectGeometry.mesh(tm.mesh.vertices, tm.mesh.faces)
        com = r.vector("com", 3) * s if r.has("com") else tm.center_of_mass()
    return TrayObject(name, mass, np.asarray(com, float), geo)
