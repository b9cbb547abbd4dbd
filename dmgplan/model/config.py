"""Tray configuration files (YAML), validated.

A tray config names a mesh (path relative to the YAML file), its units, the tray's mass, the two
grasp regions, the default start grasps, the arms' limits and the gripper model. See
``trays/paper_tray.yaml`` for a commented example of every key.

Validation reports the first wrong key with its path (``regions.1.rect``) and the expected type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import ConfigError
from dmgplan.geometry.polygons import Region
from dmgplan.model.gripper import GripperModel, Limits, load_gripper
from dmgplan.model.placement import RobotPlacement, read_placement
from dmgplan.model.reader import UNIT_SCALE, ConfigReader, bundled_dir, load_yaml

STANDARD_GRAVITY = 9.80665
"""m/s^2."""

DEFAULT_TRAY = "paper_tray"


# ---------------------------------------------------------------------------- bundled files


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


# ---------------------------------------------------------------------------- regions


def _read_region(r: ConfigReader, key, scale: float) -> Region:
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
        Default build parameters (``step``, ``angle_step`` in m / rad), from the YAML ``dmg`` block
        whose values carry their unit (``step_mm: 5`` or ``step: 5 mm``; ``angle_step_deg: 5``).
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
    assumed: list[str] = field(default_factory=list)
    """What was not given and was assumed (``"gripper: yumi (none given)"``), said once and recorded."""
    robot: RobotPlacement | None = None
    """The config's placement of the tray for a robot (its ``robot`` block, :mod:`dmgplan.model.placement`)."""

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
            **({"assumed": list(self.assumed)} if self.assumed else {}),
        }


TRAY_KEYS = {
    "name", "mesh", "units", "scale", "mass", "com", "gravity", "pose", "regions", "start", "start_normal",
    "limits", "gripper", "dmg", "description", "robot",
}


LENGTH_UNITS = {**UNIT_SCALE, "um": 1e-6}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}


def parse_quantity(text: str, units: dict[str, float]) -> float | None:
    """A positive quantity written with its unit (``"5 mm"``, ``"0.5cm"``, ``"5 deg"``) in SI units.

    Parameters
    ----------
    text : str
    units : dict
        Unit name -> factor to metres (lengths) or radians (angles).

    Returns
    -------
    float or None
        None when the text is not a finite positive number followed by one of ``units``.
    """
    t = text.strip().replace("\u00b0", " deg")
    for name in sorted(units, key=len, reverse=True):
        if t.endswith(name):
            try:
                v = float(t[: -len(name)].strip())
            except ValueError:
                return None
            return v * units[name] if math.isfinite(v) and v > 0 else None
    return None


def _read_dmg(r: ConfigReader | None, units: str | None) -> dict[str, float]:
    """The ``dmg`` block: default DMG resolution, each value with an explicit unit.

    ``step_mm: 5`` or ``step: 5 mm`` (also ``m``, ``cm``, ``in``, ``um``); ``angle_step_deg: 5``,
    ``angle_step: 5`` (degrees) or ``angle_step: 5 deg`` / ``0.087 rad``. A bare ``step: 5`` is
    refused: it would be read in the file's ``units`` (5 m in a metres config), which is easy to
    get wrong. Returns ``step`` (m) and ``angle_step`` (rad) where given.
    """
    out: dict[str, float] = {}
    if r is None:
        return out
    r.check_keys({"step", "step_mm", "angle_step", "angle_step_deg"})
    for plain, suffixed in (("step", "step_mm"), ("angle_step", "angle_step_deg")):
        if r.has(plain) and r.has(suffixed):
            raise r.fail(suffixed, f"either '{plain}' or '{suffixed}', not both")
    if r.has("step_mm"):
        out["step"] = r.number("step_mm", positive=True) * 1e-3
    elif r.has("step"):
        v = r.raw("step")
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            raise ConfigError(
                f"{r.source}: key '{r._where('step')}': a bare number ({v!r}) would be in the file's units "
                f"({units or 'm, none given'}); give the unit: 'step_mm: {v}' or 'step: {v} mm' (or m, cm, in)"
            )
        q = parse_quantity(v, LENGTH_UNITS) if isinstance(v, str) else None
        if q is None:
            raise r.fail("step", "a positive length with its unit, e.g. '5 mm' or '0.005 m' (or use step_mm: 5)", v)
        out["step"] = q
    if r.has("angle_step_deg"):
        out["angle_step"] = math.radians(r.number("angle_step_deg", positive=True))
    elif r.has("angle_step"):
        v = r.raw("angle_step")
        if isinstance(v, str):
            q = parse_quantity(v, ANGLE_UNITS)
            if q is None:
                raise r.fail("angle_step", "a positive angle, e.g. 5 (degrees), '5 deg' or '0.087 rad'", v)
            out["angle_step"] = q
        else:
            out["angle_step"] = math.radians(r.number("angle_step", positive=True))
    return out



DEFAULTED_KEYS = ("mass", "regions", "start", "limits")
"""Keys a tray config may leave out: the tray then gets a bare mesh's defaults for them
(:func:`dmgplan.model.tray.mesh_defaults`)."""


def missing_keys(data: dict[str, Any]) -> list[str]:
    """Every required key that ``data`` (a tray mapping) lacks, as ``key 'path': what (missing)``, at once."""
    out = [] if "mesh" in data else ["key 'mesh': the mesh file, relative to the config (missing)"]
    what = {"regions": "a region for gripper {k} (rect or polygon)", "start": "the start grasp of gripper {k}, [x, y] or [x, y, z]"}
    for block, text in what.items():
        sub = data.get(block)
        if isinstance(sub, dict):
            out += [f"key '{block}.{k}': {text.format(k=k)} (missing)" for k in (1, 2) if k not in sub and str(k) not in sub]
    lim = data.get("limits")
    if isinstance(lim, dict):
        if "force" not in lim and "payload_kg" not in lim:
            out.append("key 'limits.force': a number, N (or limits.payload_kg, kg) (missing)")
        if "torque" not in lim:
            out.append("key 'limits.torque': a number, N m (missing)")
    return out


def _read_regions(r: ConfigReader, cs: float) -> dict[int, Region]:
    regs = r.sub("regions")
    regs.check_keys({"1", "2", 1, 2})
    return {i: _read_region(regs, i if i in regs.data else str(i), cs) for i in (1, 2)}


def _read_start(r: ConfigReader, cs: float) -> dict[int, np.ndarray]:
    st = r.sub("start")
    st.check_keys({"1", "2", 1, 2})
    return {i: st.vector(i if i in st.data else str(i), (2, 3)) * cs for i in (1, 2)}


def _read_limits(r: ConfigReader) -> Limits:
    lim = r.sub("limits")
    lim.check_keys({"force", "torque", "payload_kg"})
    if lim.has("payload_kg") and lim.has("force"):
        raise lim.fail("force", "either 'force' (N) or 'payload_kg', not both")
    force = (
        lim.number("payload_kg", positive=True) * STANDARD_GRAVITY if lim.has("payload_kg") else lim.number("force", positive=True)
    )
    return Limits(force=force, torque=lim.number("torque", positive=True))


def tray_from_dict(data: dict[str, Any], source: str, base: Path) -> TrayConfig:
    """Validate a tray mapping (YAML content); ``base`` resolves relative paths.

    Only ``mesh`` is required; every missing required key is named at once. ``mass``, ``regions``,
    ``start`` and ``limits`` left out are None / empty here and listed in ``assumed``: the tray
    fills them from its mesh as for a bare mesh (:func:`dmgplan.model.tray.mesh_defaults`).
    """
    r = ConfigReader(data, source)
    r.check_keys(TRAY_KEYS)
    for block, keys in (("regions", {"1", "2", 1, 2}), ("start", {"1", "2", 1, 2}),
                        ("limits", {"force", "torque", "payload_kg"})):
        if r.has(block):  # a wrong key is named before the missing ones
            r.sub(block).check_keys(keys)
    missing = missing_keys(data)
    if missing:
        raise ConfigError(f"{source}: {len(missing)} required key(s) missing: {'; '.join(missing)} (a tray config "
                          "needs 'mesh'; mass, regions, start and limits left out get a bare mesh's defaults)")
    mesh_rel = r.string("mesh")
    mesh_path = (base / mesh_rel).resolve() if not Path(mesh_rel).is_absolute() else Path(mesh_rel)
    if not mesh_path.is_file():
        raise ConfigError(f"{source}: key 'mesh': file not found: {mesh_path}")
    units = r.string("units", "", choices=list(UNIT_SCALE)) or None
    # lengths in the config itself (regions, start, com, pose) are in the config's units, in the
    # tray frame: `scale` applies to the mesh file only; the DMG resolution carries its own unit
    cs = UNIT_SCALE[units] if units else 1.0
    scale = r.number("scale", 1.0, positive=True)
    gravity = r.vector("gravity", 3, default=[0.0, 0.0, -STANDARD_GRAVITY])
    if np.linalg.norm(gravity) == 0:
        raise r.fail("gravity", "a non-zero vector (m/s^2)", data.get("gravity"))
    try:
        gripper = load_gripper(r.string("gripper", "yumi"), base)
    except ConfigError as exc:
        raise ConfigError(f"{source}: key 'gripper': {exc}") from exc
    dmg = _read_dmg(r.sub("dmg", required=False), units)
    pose = r.pose("pose", cs)
    com = r.vector("com", 3) * cs if r.has("com") else None
    start_normal = r.vector("start_normal", 3, [0, 0, 1])
    return TrayConfig(
        name=r.string("name", base.stem if base else "tray"),
        mesh_path=mesh_path,
        units=units,
        scale=scale,
        mass=r.mass("mass", positive=True) if r.has("mass") else None,
        com=com,
        gravity=gravity,
        regions=_read_regions(r, cs) if r.has("regions") else {},
        start=_read_start(r, cs) if r.has("start") else {},
        start_normal=start_normal / np.linalg.norm(start_normal),
        limits=_read_limits(r) if r.has("limits") else None,
        gripper=gripper,
        dmg=dmg,
        mesh_transform=pose,
        source=source,
        robot=read_placement(r, cs),
        assumed=([] if r.has("gripper") else ["gripper"]) + [k for k in DEFAULTED_KEYS if not r.has(k)],
    )


def load_tray(ref: str | Path | None = None) -> TrayConfig:
    """Load a tray config by path or bundled name (default: the paper tray).

    Raises :class:`ConfigError` naming the first wrong key.
    """
    path = resolve_tray(ref)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"{path} is not a tray config (.yaml); to use a bare mesh, call dmgplan.model.mesh.load_mesh")
    data = load_yaml(path)
    cfg = tray_from_dict(data, str(path), path.parent)
    if "name" not in data:
        cfg.name = path.stem
    return cfg
