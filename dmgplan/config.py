"""Tray and gripper configuration files (YAML), validated.

A tray config names a mesh (path relative to the YAML file), its units, the tray's mass, the two
grasp regions, the default start grasps, the arms' limits and the gripper model. See
``trays/paper_tray.yaml`` for a commented example and docs/trays.md for every key.

Validation reports the first wrong key with its path (``regions.1.rect``) and the expected type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import ConfigError

STANDARD_GRAVITY = 9.80665
"""m/s^2."""

DEFAULT_TRAY = "paper_tray"


# ---------------------------------------------------------------------------- bundled files
def bundled_dir() -> Path:
    """Folder of the bundled trays (the project's ``trays/``, installed as ``dmgplan_trays``)."""
    return Path(str(resources.files("dmgplan_trays")))


def resolve_tray(ref: str | Path | None) -> Path:
    """Path of a tray config or mesh from a path or a bundled name (``paper_tray``).

    ``None`` gives the bundled default tray.
    """
    if ref is None:
        ref = DEFAULT_TRAY
    p = Path(ref)
    if p.exists():
        return p
    for cand in (bundled_dir() / f"{ref}.yaml", bundled_dir() / str(ref)):
        if cand.is_file():
            return cand
    names = ", ".join(sorted(q.stem for q in bundled_dir().glob("*.yaml")))
    raise ConfigError(f"no such file or bundled tray: {ref} (bundled trays: {names})")


def resolve_gripper(ref: str | Path | None, base: Path | None = None) -> Path:
    """Path of a gripper YAML from a path (relative to ``base``) or a bundled name (``yumi``)."""
    if ref is None:
        ref = "yumi"
    p = Path(ref)
    if not p.is_absolute() and base is not None and (base / p).is_file():
        return base / p
    if p.is_file():
        return p
    cand = bundled_dir() / "grippers" / f"{ref}.yaml"
    if cand.is_file():
        return cand
    names = ", ".join(sorted(q.stem for q in (bundled_dir() / "grippers").glob("*.yaml")))
    raise ConfigError(f"no such gripper file or bundled gripper: {ref} (bundled grippers: {names})")


# ---------------------------------------------------------------------------- validation helpers
def _load_yaml(path: Path) -> Any:
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{path}: invalid YAML{where}: {getattr(exc, 'problem', exc)}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text file") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level, got {type(data).__name__}")
    return data


class _Reader:
    """Typed access to a nested mapping that names the offending key path on error."""

    def __init__(self, data: dict, source: str, path: str = ""):
        self.data, self.source, self.path = data, source, path

    def _where(self, key) -> str:
        return f"{self.path}.{key}" if self.path else str(key)

    def fail(self, key, expected: str, got: Any = None) -> ConfigError:
        got_s = "" if got is None else f", got {got!r}"
        return ConfigError(f"{self.source}: key '{self._where(key)}': expected {expected}{got_s}")

    def check_keys(self, allowed: set[str]) -> None:
        for k in self.data:
            if k not in allowed:
                raise ConfigError(
                    f"{self.source}: unknown key '{self._where(k)}' (allowed: {', '.join(sorted(set(map(str, allowed))))})"
                )

    def has(self, key) -> bool:
        return key in self.data and self.data[key] is not None

    def raw(self, key, default=None):
        return self.data.get(key, default)

    def number(self, key, default=None, positive=False, nonneg=False) -> float:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, "a number (missing)")
            return float(default)
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(key, "a finite number", v)
        if positive and v <= 0:
            raise self.fail(key, "a positive number", v)
        if nonneg and v < 0:
            raise self.fail(key, "a number >= 0", v)
        return float(v)

    def string(self, key, default=None, choices=None) -> str:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, "a string (missing)")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise self.fail(key, "a string", v)
        if choices and v not in choices:
            raise self.fail(key, "one of " + ", ".join(choices), v)
        return v

    def vector(self, key, n: int | tuple[int, ...], default=None) -> np.ndarray:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, f"a list of {n} numbers (missing)")
            return np.asarray(default, dtype=float)
        v = self.data[key]
        ns = (n,) if isinstance(n, int) else n
        if (
            not isinstance(v, list)
            or len(v) not in ns
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
        ):
            raise self.fail(key, f"a list of {' or '.join(map(str, ns))} finite numbers", v)
        return np.asarray(v, dtype=float)

    def boolean(self, key, default: bool) -> bool:
        if key not in self.data or self.data[key] is None:
            return default
        v = self.data[key]
        if not isinstance(v, bool):
            raise self.fail(key, "true or false", v)
        return v

    def sub(self, key, required=True) -> _Reader | None:
        if key not in self.data or self.data[key] is None:
            if required:
                raise self.fail(key, "a mapping (missing)")
            return None
        v = self.data[key]
        if not isinstance(v, dict):
            raise self.fail(key, "a mapping", v)
        return _Reader(v, self.source, self._where(key))


UNIT_SCALE = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}


# ---------------------------------------------------------------------------- regions
@dataclass(frozen=True)
class Region:
    """A grasp region ``g_i``: a polygon in the tray's x-y plane (m), used as ``g_i(p) <= 0``.

    Attributes
    ----------
    polygon : ndarray, shape (M, 3)... (M, 2)
        Vertices counter-clockwise (made so on load), metres, tray frame.
    """

    polygon: np.ndarray

    @classmethod
    def rectangle(cls, xmin: float, ymin: float, xmax: float, ymax: float) -> Region:
        """Axis-aligned rectangle ``[xmin, xmax] x [ymin, ymax]`` (m)."""
        if not (xmax > xmin and ymax > ymin):
            raise ConfigError(f"rectangle region needs xmin < xmax and ymin < ymax, got {[xmin, ymin, xmax, ymax]}")
        return cls(np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=float))

    @classmethod
    def from_polygon(cls, pts) -> Region:
        """Polygon region from vertices (m); orientation is made counter-clockwise."""
        p = np.asarray(pts, dtype=float).reshape(-1, 2)
        area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        if abs(area) < 1e-12:
            raise ConfigError("polygon region has zero area")
        return cls(p if area > 0 else p[::-1].copy())

    @property
    def is_rectangle(self) -> bool:
        """True when the polygon is an axis-aligned rectangle (4 corners on 2 distinct x and 2 y)."""
        p = np.round(self.polygon, 12)
        return len(p) == 4 and len(np.unique(p[:, 0])) == 2 and len(np.unique(p[:, 1])) == 2

    @property
    def bounds(self) -> np.ndarray:
        """``[xmin, ymin, xmax, ymax]`` (m)."""
        return np.concatenate([self.polygon.min(axis=0), self.polygon.max(axis=0)])

    def signed_distance(self, xy) -> np.ndarray:
        """``g(p)``: signed distance (m) from points to the polygon, negative inside; vectorised.

        Parameters
        ----------
        xy : array_like, shape (..., 2) or (..., 3)
            Points; only x, y are used.
        """
        q = np.asarray(xy, dtype=float)[..., :2]
        a = self.polygon
        b = np.roll(a, -1, axis=0)
        ab = b - a
        t = np.clip(np.einsum("...kj,kj->...k", q[..., None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
        proj = a + t[..., None] * ab
        d = np.linalg.norm(q[..., None, :] - proj, axis=-1).min(axis=-1)
        return np.where(self.contains(q), -d, d)

    def contains(self, xy) -> np.ndarray:
        """Whether points (x, y) lie inside or on the polygon, vectorised (even-odd rule)."""
        q = np.asarray(xy, dtype=float)[..., :2]
        x, y = q[..., 0:1], q[..., 1:2]
        a = self.polygon
        b = np.roll(a, -1, axis=0)
        cond = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        inside = np.sum(cond & (x < xc), axis=-1) % 2 == 1
        # points on the boundary count as inside
        ab = b - a
        t = np.clip(np.einsum("...kj,kj->...k", q[..., None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
        on = (np.linalg.norm(q[..., None, :] - (a + t[..., None] * ab), axis=-1) < 1e-9).any(axis=-1)
        return inside | on

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``{"polygon": [[x, y], ...]}`` (m)."""
        return {"polygon": self.polygon.tolist()}


def _read_region(r: _Reader, key, scale: float) -> Region:
    sub = r.sub(key)
    sub.check_keys({"rect", "polygon"})
    if sub.has("rect"):
        v = sub.vector("rect", 4) * scale
        try:
            return Region.rectangle(*v)
        except ConfigError as exc:
            raise sub.fail("rect", "[xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax", sub.raw("rect")) from exc
    if sub.has("polygon"):
        pts = sub.raw("polygon")
        if not isinstance(pts, list) or len(pts) < 3 or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
            for p in pts
        ):
            raise sub.fail("polygon", "a list of at least 3 [x, y] points", pts)
        try:
            return Region.from_polygon(np.asarray(pts, float) * scale)
        except ConfigError as exc:
            raise sub.fail("polygon", "a polygon of non-zero area", pts) from exc
    raise sub.fail("rect", "'rect: [xmin, ymin, xmax, ymax]' or 'polygon: [[x, y], ...]'")


# ---------------------------------------------------------------------------- gripper
@dataclass(frozen=True)
class Box:
    """A box of the gripper model.

    Attributes
    ----------
    name : str
    attach : str
        ``finger1`` (moves with the contact finger, z >= 0 side), ``finger2`` (shifted by
        ``-opening`` along z), or ``palm`` (centred on the pinch mid-plane, shifted by
        ``-opening / 2``).
    center : ndarray, shape (3,)
        Box centre in the gripper frame (m), before the attach shift.
    size : ndarray, shape (3,)
        Full extents along the gripper's x, y, z (m).
    """

    name: str
    attach: str
    center: np.ndarray
    size: np.ndarray

    def center_at(self, opening: float) -> np.ndarray:
        """Centre (m, gripper frame) of this box for a given finger opening (m)."""
        shift = {"finger1": 0.0, "finger2": -opening, "palm": -opening / 2.0}[self.attach]
        return self.center + np.array([0.0, 0.0, shift])


@dataclass(frozen=True)
class GripperModel:
    """A parallel gripper made of boxes in the gripper frame (see :mod:`dmgplan.frames`).

    Attributes
    ----------
    name : str
    max_opening : float
        Largest distance between the finger pads (m).
    finger_length : float
        Finger length from tip to palm (m).
    clearance : float
        Gap (m) kept between a finger pad and the surface it grips, so that a pad resting on the
        surface is not reported as a collision.
    boxes : tuple of Box
    symmetric : bool
        Both fingers identical: a pinch seen from either face is the same grasp, so the DMG is
        built on one face of each opposing pair (the one whose normal points most against gravity).
    """

    name: str
    max_opening: float
    finger_length: float
    clearance: float
    boxes: tuple[Box, ...]
    symmetric: bool = True
    source: str = ""

    def opening_for(self, width: float) -> float:
        """Finger opening (m) that pinches a material of ``width`` (m) with the clearance."""
        return width + 2.0 * self.clearance

    def boxes_at(self, width: float) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """``(name, center, size)`` of every box (m, gripper frame) pinching a width ``width``.

        The frame origin is the contact; finger 1 pads lie at ``z = clearance`` above it and
        finger 2 pads at ``z = -(width + clearance)``.
        """
        opening = width + 2 * self.clearance
        out = []
        for b in self.boxes:
            c = b.center_at(opening) + np.array([0.0, 0.0, self.clearance])
            out.append((b.name, c, b.size.copy()))
        return out

    def reach(self) -> float:
        """Largest distance (m) from the contact to the near face of the palm along x."""
        xs = [b.center[0] - b.size[0] / 2 for b in self.boxes if b.attach == "palm"]
        return float(min(xs)) if xs else self.finger_length

    def radius(self, width: float = 0.0) -> float:
        """Radius (m) of a sphere about the contact that holds the whole gripper."""
        r = 0.0
        for _, c, s in self.boxes_at(width):
            r = max(r, float(np.linalg.norm(np.abs(c) + s / 2)))
        return r

    def to_dict(self) -> dict[str, Any]:
        """JSON form (metres)."""
        return {
            "name": self.name,
            "max_opening": self.max_opening,
            "finger_length": self.finger_length,
            "clearance": self.clearance,
            "symmetric": self.symmetric,
            "boxes": [
                {"name": b.name, "attach": b.attach, "center": b.center.tolist(), "size": b.size.tolist()}
                for b in self.boxes
            ],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "gripper") -> GripperModel:
        """Parse and validate a gripper mapping (the YAML's content or a DMG JSON's ``gripper``)."""
        r = _Reader(d, source)
        r.check_keys({"name", "units", "max_opening", "finger_length", "clearance", "symmetric", "boxes"})
        units = r.string("units", "m", choices=list(UNIT_SCALE))
        s = UNIT_SCALE[units]
        boxes_raw = r.raw("boxes")
        if not isinstance(boxes_raw, list) or not boxes_raw:
            raise r.fail("boxes", "a non-empty list of boxes", boxes_raw)
        boxes = []
        for i, bd in enumerate(boxes_raw):
            if not isinstance(bd, dict):
                raise r.fail(f"boxes.{i}", "a mapping with name, attach, center, size", bd)
            br = _Reader(bd, source, f"boxes.{i}")
            br.check_keys({"name", "attach", "center", "size"})
            size = br.vector("size", 3) * s
            if np.any(size <= 0):
                raise br.fail("size", "three positive extents", bd["size"])
            boxes.append(
                Box(
                    br.string("name", f"box{i}"),
                    br.string("attach", "palm", choices=["finger1", "finger2", "palm"]),
                    br.vector("center", 3) * s,
                    size,
                )
            )
        return cls(
            name=r.string("name", "gripper"),
            max_opening=r.number("max_opening", positive=True) * s,
            finger_length=r.number("finger_length", positive=True) * s,
            clearance=r.number("clearance", 1e-4 / s, nonneg=True) * s,
            boxes=tuple(boxes),
            symmetric=r.boolean("symmetric", True),
            source=source,
        )


def load_gripper(ref: str | Path | None = None, base: Path | None = None) -> GripperModel:
    """Load a gripper YAML by path or bundled name (default: ``yumi``)."""
    path = resolve_gripper(ref, base)
    return GripperModel.from_dict(_load_yaml(path), source=str(path))


# ---------------------------------------------------------------------------- tray
@dataclass(frozen=True)
class Limits:
    """Per-arm limits: payload force (N) and torque (N m) each arm may carry."""

    force: float
    torque: float

    def to_dict(self) -> dict[str, float]:
        return {"force_N": self.force, "torque_Nm": self.torque}


@dataclass
class TrayConfig:
    """A tray: mesh, mass, regions, start grasps, limits, gripper.

    Attributes
    ----------
    name : str
    mesh_path : Path
        Absolute path of the mesh file.
    units : str or None
        Unit of the mesh file's coordinates (``mm``, ``m``, ...); None = not given.
    scale : float
        Extra scale factor applied after the unit (e.g. a URDF's 0.5).
    mass : float
        The tray's own mass (kg); objects are added to it.
    com : ndarray, shape (3,) or None
        The tray's own centre of mass (m); None = computed from the mesh.
    gravity : ndarray, shape (3,)
        Gravity acceleration vector (m/s^2), tray frame.
    regions : dict {1: Region, 2: Region}
    start : dict {1: ndarray (2,) or (3,), 2: ...}
        Default start grasp points of grippers 1 and 2 (m, x y [z]), snapped to the nearest DMG
        node (x, y only when two numbers are given).
    start_normal : ndarray, shape (3,)
        Which face the finger of each start grasp is on (for symmetric grippers: ignored).
    limits : Limits
    gripper : GripperModel
    dmg : dict
        Default build parameters (``step``, ``angle_step`` in m / rad).
    mesh_transform : ndarray (4, 4)
        Pose of the mesh in the tray frame (applied after scaling); YAML ``pose: {xyz: [...] (units),
        rpy: [...] (degrees, extrinsic x-y-z)}``.
    """

    name: str
    mesh_path: Path
    units: str | None
    scale: float
    mass: float
    com: np.ndarray | None
    gravity: np.ndarray
    regions: dict[int, Region]
    start: dict[int, np.ndarray]
    start_normal: np.ndarray
    limits: Limits
    gripper: GripperModel
    dmg: dict[str, float] = field(default_factory=dict)
    mesh_transform: np.ndarray = field(default_factory=lambda: np.eye(4))
    source: str = ""

    @property
    def weight(self) -> float:
        """Magnitude of the tray's weight (N)."""
        return float(self.mass * np.linalg.norm(self.gravity))

    def to_dict(self) -> dict[str, Any]:
        """JSON description (for plan provenance)."""
        return {
            "name": self.name,
            "source": self.source,
            "mesh": str(self.mesh_path.name),
            "units": self.units,
            "scale": self.scale,
            "mass_kg": self.mass,
            "gravity": self.gravity.tolist(),
            "limits": self.limits.to_dict(),
        }


TRAY_KEYS = {
    "name", "mesh", "units", "scale", "mass", "com", "gravity", "pose", "regions", "start", "start_normal",
    "limits", "gripper", "dmg", "description",
}


def tray_from_dict(data: dict[str, Any], source: str, base: Path) -> TrayConfig:
    """Validate a tray mapping (YAML content); ``base`` resolves relative paths."""
    r = _Reader(data, source)
    r.check_keys(TRAY_KEYS)
    mesh_rel = r.string("mesh")
    mesh_path = (base / mesh_rel).resolve() if not Path(mesh_rel).is_absolute() else Path(mesh_rel)
    if not mesh_path.is_file():
        raise ConfigError(f"{source}: key 'mesh': file not found: {mesh_path}")
    units = r.string("units", "", choices=list(UNIT_SCALE)) or None
    # lengths in the config itself (regions, start, com, pose, dmg.step) are in the config's units,
    # in the tray frame: `scale` applies to the mesh file only
    cs = UNIT_SCALE[units] if units else 1.0
    scale = r.number("scale", 1.0, positive=True)
    mass = r.number("mass", positive=True)
    gravity = r.vector("gravity", 3, default=[0.0, 0.0, -STANDARD_GRAVITY])
    if np.linalg.norm(gravity) == 0:
        raise r.fail("gravity", "a non-zero vector (m/s^2)", data.get("gravity"))
    regs = r.sub("regions")
    regs.check_keys({"1", "2", 1, 2})
    regions = {}
    for i in (1, 2):
        key = i if i in regs.data else str(i)
        if key not in regs.data:
            raise regs.fail(i, f"a region for gripper {i} (rect or polygon)")
        regions[i] = _read_region(regs, key, cs)
    st = r.sub("start")
    st.check_keys({"1", "2", 1, 2})
    start = {}
    for i in (1, 2):
        key = i if i in st.data else str(i)
        start[i] = st.vector(key, (2, 3)) * cs
    lim = r.sub("limits")
    lim.check_keys({"force", "torque", "payload_kg"})
    if lim.has("payload_kg") and lim.has("force"):
        raise lim.fail("force", "either 'force' (N) or 'payload_kg', not both")
    force = (
        lim.number("payload_kg", positive=True) * STANDARD_GRAVITY if lim.has("payload_kg") else lim.number("force", positive=True)
    )
    limits = Limits(force=force, torque=lim.number("torque", positive=True))
    try:
        gripper = load_gripper(r.string("gripper", "yumi"), base)
    except ConfigError as exc:
        raise ConfigError(f"{source}: key 'gripper': {exc}") from exc
    dmg_r = r.sub("dmg", required=False)
    dmg = {}
    if dmg_r is not None:
        dmg_r.check_keys({"step", "angle_step"})
        if dmg_r.has("step"):
            dmg["step"] = dmg_r.number("step", positive=True) * cs
        if dmg_r.has("angle_step"):
            dmg["angle_step"] = math.radians(dmg_r.number("angle_step", positive=True))
    pose = np.eye(4)
    if r.has("pose"):
        pr = r.sub("pose")
        pr.check_keys({"xyz", "rpy"})
        from scipy.spatial.transform import Rotation

        pose[:3, :3] = Rotation.from_euler("xyz", pr.vector("rpy", 3, [0, 0, 0]), degrees=True).as_matrix()
        pose[:3, 3] = pr.vector("xyz", 3, [0, 0, 0]) * cs
    com = r.vector("com", 3) * cs if r.has("com") else None
    start_normal = r.vector("start_normal", 3, [0, 0, 1])
    return TrayConfig(
        name=r.string("name", base.stem if base else "tray"),
        mesh_path=mesh_path,
        units=units,
        scale=scale,
        mass=mass,
        com=com,
        gravity=gravity,
        regions=regions,
        start=start,
        start_normal=start_normal / np.linalg.norm(start_normal),
        limits=limits,
        gripper=gripper,
        dmg=dmg,
        mesh_transform=pose,
        source=source,
    )


def load_tray(ref: str | Path | None = None) -> TrayConfig:
    """Load a tray config by path or bundled name (default: the paper tray).

    Raises :class:`ConfigError` naming the first wrong key.
    """
    path = resolve_tray(ref)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"{path} is not a tray config (.yaml); to use a bare mesh, call dmgplan.mesh.load_mesh")
    data = _load_yaml(path)
    cfg = tray_from_dict(data, str(path), path.parent)
    if "name" not in data:
        cfg.name = path.stem
    return cfg
