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
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dmgplan.dmg.obstacles import Obstacle
from dmgplan.errors import ConfigError, InputError
from dmgplan.model.reader import UNIT_SCALE, ConfigReader, load_yaml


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
    obstacle : Obstacle
    """

    name: str
    mass: float
    com: np.ndarray
    obstacle: Obstacle

    def to_dict(self) -> dict:
        return {"name": self.name, "mass_kg": self.mass, "com": self.com.tolist(), "geometry": self.obstacle.spec}


def box_object(center, size, mass: float = 0.0, name: str = "box") -> TrayObject:
    """A box object (centre (3,), size (3,), m, tray frame); its COM is its centre."""
    if not (np.isfinite(mass) and mass >= 0):
        raise InputError(f"object {name}: mass must be >= 0 kg, got {mass}")
    ob = Obstacle.box(center, size, name=name)
    return TrayObject(name, float(mass), np.asarray(center, float).reshape(3), ob)


def load_object(path: str | Path) -> TrayObject:
    """Load an object YAML (see the module docstring); errors name the offending key."""
    path = Path(path)
    r = ConfigReader(load_yaml(path), str(path))
    r.check_keys({"name", "mass", "units", "box", "mesh", "pose", "com"})
    name = r.string("name", path.stem)
    s = UNIT_SCALE[r.string("units", "m", choices=list(UNIT_SCALE))]
    mass = r.number("mass", 0.0, nonneg=True)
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
        ob = Obstacle.box(c, size, rotation=rot, name=name)
        com = r.vector("com", 3) * s if r.has("com") else c
    else:
        from dmgplan.model.mesh import load_mesh

        mesh_path = (path.parent / r.string("mesh")).resolve()
        T = r.pose("pose", s)
        try:
            tm = load_mesh(mesh_path, units=r.string("units", "m"), transform=T)
        except InputError as exc:
            raise ConfigError(f"{path}: key 'mesh': {exc}") from exc
        ob = Obstacle.from_mesh(tm.mesh, name=name)
        com = r.vector("com", 3) * s if r.has("com") else tm.center_of_mass()
    return TrayObject(name, mass, np.asarray(com, float), ob)
