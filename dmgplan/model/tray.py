"""A tray: its config, its mesh in metres, its own centre of mass.

:meth:`Tray.load` accepts a tray config (YAML, bundled name or path) or a bare mesh file (with
``units``); a bare mesh gets default regions (the two halves of the reachable band along x),
start grasps at the middle of the two x ends, the YuMi gripper and YuMi limits.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dmgplan.errors import ConfigError, InputError, MeshError
from dmgplan.geometry.polygons import Region
from dmgplan.model.config import STANDARD_GRAVITY, TrayConfig, load_tray, resolve_tray
from dmgplan.model.gripper import Limits, load_gripper
from dmgplan.model.mesh import SUPPORTED, TrayMesh, load_mesh

LOG = logging.getLogger("dmgplan")


@dataclass
class Tray:
    """A tray model.

    Attributes
    ----------
    config : TrayConfig
    mesh : TrayMesh
    com : ndarray, shape (3,)
        The tray's own centre of mass (m, tray frame): from the config, else from the mesh.
    """

    config: TrayConfig
    mesh: TrayMesh
    com: np.ndarray

    @classmethod
    def load(cls, ref: str | Path | None = None, units: str | None = None, scale: float | None = None,
             gripper: str | Path | None = None, mass: float | None = None) -> Tray:
        """Load a tray from a config (YAML / bundled name, default the paper tray) or a mesh file.

        ``units``, ``scale``, ``gripper`` and ``mass`` override the config's values.
        """
        path = resolve_tray(ref)
        if path.suffix.lower() in SUPPORTED:
            cfg = None
        elif path.suffix.lower() in (".yaml", ".yml"):
            cfg = load_tray(path)
        else:
            raise ConfigError(f"{path}: expected a tray config (.yaml) or a mesh ({', '.join(sorted(SUPPORTED))})")
        if cfg is None:
            s = 1.0 if scale is None else scale  # not `scale or 1.0`: --scale 0 is an error, not 1
            mesh = load_mesh(path, units=units, scale=s)
            cfg = _default_config(path, mesh, units, s)
        else:
            if units is not None:
                cfg.units = units
            if scale is not None:
                cfg.scale = scale
            mesh = load_mesh(cfg.mesh_path, units=cfg.units, scale=cfg.scale, transform=cfg.mesh_transform)
        if gripper is not None:
            cfg.gripper = load_gripper(gripper)
        if mass is not None:
            cfg.mass = float(mass)
        fill_defaults(cfg, mesh, given={"gripper": gripper is not None, "mass": mass is not None})
        check_defects(cfg, mesh)
        com = cfg.com if cfg.com is not None else mesh.center_of_mass()
        LOG.debug("tray %s: mesh %s (%s, scale %s), %d faces, %s kg, COM %s m", cfg.name, cfg.mesh_path,
                  cfg.units or "m", cfg.scale, len(mesh.faces), cfg.mass, np.round(com, 4).tolist())
        return cls(cfg, mesh, np.asarray(com, dtype=float))

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def up(self) -> np.ndarray:
        """Unit vector against gravity, shape (3,)."""
        g = self.config.gravity
        return -g / np.linalg.norm(g)

    @property
    def mid_z(self) -> float:
        """Height (m, along the tray's up axis, i.e. against gravity) of the tray's own centre of
        mass. A height, not a z coordinate: under tilted gravity it differs from
        :attr:`mid_plane_z`, which is what a point given by (x, y) gets as its z."""
        return float(self.com @ self.up)

    @property
    def mid_plane_z(self) -> float:
        """z (m, tray frame) of the tray's mid-plane: the z of its own centre of mass.

        The z given to COMs and start points given by (x, y) only, whatever the direction of
        gravity."""
        return float(self.com[2])

    def start_points(self) -> dict[int, np.ndarray]:
        """Default start grasp points {1: (3,), 2: (3,)} (m): config x, y; z at :attr:`mid_plane_z`
        when the config gives only x, y."""
        out = {}
        for i, p in self.config.start.items():
            out[i] = np.asarray(p, float) if p.size == 3 else np.array([p[0], p[1], self.mid_plane_z])
        return out

    def com_outside(self, com, mass_objects: float | None = None) -> str | None:
        """Check a COM of tray plus objects (m, tray frame, shape (3,)) against the tray: the one rule.

        Far outside the tray (beyond half its largest extent from its bounding box: a plate is
        thin, and objects standing on it put the COM well above it) raises :class:`InputError`;
        off the footprint (x, y outside the bounds, an overhanging load), or, with ``mass_objects``
        (kg) 0, more than 1 mm from the tray's own COM in x, y (no load to move it there) returns the
        warning text; else None.
        """
        c = np.asarray(com, float).reshape(3)
        said = [w for w in (self._com_off_footprint(c), self._com_without_load(c, mass_objects)) if w]
        return "; ".join(said) or None

    def _com_without_load(self, c: np.ndarray, mass_objects: float | None) -> str | None:
        if mass_objects is None or mass_objects > 0 or np.linalg.norm(c[:2] - self.com[:2]) <= 1e-3:
            return None
        return (f"the objects' mass is 0 but the COM {np.round(c, 4).tolist()} m differs from the tray's own COM "
                f"{np.round(self.com, 4).tolist()} m: give the objects' mass")

    def _com_off_footprint(self, c: np.ndarray) -> str | None:
        lo, hi = self.mesh.bounds
        margin = 0.5 * float((hi - lo).max())
        where = np.round(c, 4).tolist()
        if np.any(c < lo - margin) or np.any(c > hi + margin):
            raise InputError(
                f"the COM {where} m is far outside the tray (bounds {np.round(lo, 3).tolist()} .. "
                f"{np.round(hi, 3).tolist()} m); is it in metres in the tray frame?", param="com")
        if c[0] < lo[0] or c[0] > hi[0] or c[1] < lo[1] or c[1] > hi[1]:
            off = max(lo[0] - c[0], c[0] - hi[0], lo[1] - c[1], c[1] - hi[1])
            return (f"the COM {where} m lies {off * 1000:.0f} mm outside the tray's footprint (x {lo[0]:.3f}..{hi[0]:.3f}, "
                    f"y {lo[1]:.3f}..{hi[1]:.3f} m, tray frame): an overhanging load; is it in metres?")
        return None

    def describe(self) -> dict:
        """JSON description of the tray (config + mesh provenance)."""
        d = self.config.to_dict()
        d.update({"mesh": self.mesh.describe(), "com": self.com.tolist()})
        return d


def check_defects(cfg: TrayConfig, mesh: TrayMesh) -> None:
    """Refuse a mesh whose holes or self-intersections cut through a grasp region.

    Elsewhere the builder works on what is there (and ``info`` reports it); inside a grasp region a
    missing or crossing face would make the pinches there wrong. A defect cuts through region i
    when one of its points (a hole's vertices, a crossing face's centre) lies in the region's
    polygon (x, y in the tray frame).
    """
    d = mesh.defects or {}
    found = [("a hole", np.asarray(pts, float)) for pts in d.get("hole_points_m", [])]
    if d.get("self_intersection_points_m"):
        found.append(("a crossing of faces", np.asarray(d["self_intersection_points_m"], float)))
    for what, pts in found:
        for i, region in cfg.regions.items():
            inside = region.signed_distance(pts) <= 0.0
            if inside.any():
                x, y = pts[inside][0, :2] * 1000.0
                raise MeshError(
                    f"{mesh.source.name}: {what} in the mesh cuts through grasp region {i} (near x {x:.1f} mm, "
                    f"y {y:.1f} mm, tray frame); the pinches there would be wrong: close the mesh there "
                    "or move the grasp region"
                )


ALUMINIUM_DENSITY = 2700.0
"""kg/m^3: a bare mesh's assumed material."""


def mesh_defaults(mesh: TrayMesh, gripper) -> dict:
    """A bare mesh's defaults and how each was found: ``{key: (value, description)}``.

    ``mass``: the closed single-part mesh's volume times aluminium's density (else 0.2 kg);
    ``regions``: the two x halves, each no wider than the gripper's reach; ``start``: 10 mm in
    from the middle of each x end; ``limits``: a YuMi arm's (0.5 kg payload, 0.3 N m).
    """
    (x0, y0, _), (x1, y1, _) = mesh.bounds
    band = gripper.reach()
    cy = (y0 + y1) / 2
    solid = mesh.closed and mesh.parts == 1
    mass = float(max(mesh.volume, 0.0) * ALUMINIUM_DENSITY) if solid else 0.2
    limits = Limits(force=0.5 * STANDARD_GRAVITY, torque=0.3)
    regions = {1: Region.rectangle(x0, y0, min(x0 + band, (x0 + x1) / 2), y1),
               2: Region.rectangle(max(x1 - band, (x0 + x1) / 2), y0, x1, y1)}
    start = {1: np.array([x0 + 0.01, cy]), 2: np.array([x1 - 0.01, cy])}
    how_mass = (f"mass {mass:.3f} kg (the mesh's volume x aluminium, {ALUMINIUM_DENSITY:g} kg/m^3)" if solid
                else f"mass {mass:.3f} kg (the mesh is not one closed solid)")
    return {
        "mass": (mass, how_mass),
        "regions": (regions, "regions: the two x halves of the tray, each within the gripper's reach"),
        "start": (start, f"start grasps: 10 mm in from the middle of each x end (x {(x0 + 0.01) * 1000:.0f} and "
                         f"{(x1 - 0.01) * 1000:.0f} mm, y {cy * 1000:.0f} mm)"),
        "limits": (limits, f"limits: a YuMi arm's, {limits.force:.2f} N (0.5 kg payload) and {limits.torque:g} N m"),
    }


def fill_defaults(cfg: TrayConfig, mesh: TrayMesh, given: dict[str, bool]) -> None:
    """Fill the keys ``cfg.assumed`` lists (left out of its config) from :func:`mesh_defaults`; each
    entry of ``cfg.assumed`` becomes the sentence saying what was assumed (``given``: overridden by the caller)."""
    defaults = mesh_defaults(mesh, cfg.gripper)
    said = []
    for key in cfg.assumed:
        if given.get(key):
            continue
        if key == "gripper":
            said.append(f"gripper: {cfg.gripper.name} (none given)")
            continue
        value, how = defaults[key]
        if key == "limits":
            cfg.limits = value
        elif key == "mass":
            cfg.mass = value
        else:
            setattr(cfg, key, value)
        said.append(how)
    cfg.assumed = said


def _default_config(path: Path, mesh: TrayMesh, units: str | None, scale: float) -> TrayConfig:
    """Config for a bare mesh: every key but the mesh assumed (:func:`mesh_defaults`)."""
    return TrayConfig(
        name=path.stem,
        mesh_path=path.resolve(),
        units=units,
        scale=scale,
        mass=None,
        com=None,
        gravity=np.array([0.0, 0.0, -STANDARD_GRAVITY]),
        regions={},
        start={},
        start_normal=np.array([0.0, 0.0, 1.0]),
        limits=None,
        gripper=load_gripper("yumi"),
        source=str(path),
        assumed=["gripper", "mass", "regions", "start", "limits"],
    )
