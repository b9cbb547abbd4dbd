"""The world a plan is checked against, and where each part of it came from.

Everything a tray config holds (mesh, gripper, regions, per-arm limits, the tray's mass and COM,
gravity) comes from the tray, never from the plan. Objects, the COM and the objects' mass come
from the user; where the user gives none, the plan's own copies are used and the report says
``from the plan, unverified``. The motion limits are the user's, else :data:`DEFAULT_MOTION` (the
planner's documented defaults: ``dmgplan balance --vmax/--amax/--wmax`` and 1 rad/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmgplan.errors import InputError

DEFAULT_MOTION = {"vmax_m_s": 0.02, "amax_m_s2": 0.05, "wmax_rad_s": 0.5, "alpha_max_rad_s2": 1.0}
"""Motion limits (m/s, m/s^2, rad/s, rad/s^2) when the user gives none."""

UNVERIFIED = "from the plan, unverified"


@dataclass(frozen=True)
class Box:
    """A box obstacle: centre (3,) m, full extents (3,) m, rotation (3, 3) (columns = box axes)."""

    name: str
    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray

    @classmethod
    def from_spec(cls, spec: Any, name: str, where: str) -> Box:
        """A box from a plan's or an objects file's ``geometry`` mapping (``type: box``)."""
        if not isinstance(spec, dict) or spec.get("type") != "box":
            kind = spec.get("type") if isinstance(spec, dict) else type(spec).__name__
            raise InputError(f"{where}: object {name!r}: only box objects can be rebuilt from a plan, got {kind!r}; "
                             "give the objects as boxes")
        try:
            c = np.asarray(spec["center"], float).reshape(3)
            s = np.asarray(spec["size"], float).reshape(3)
            r = np.asarray(spec.get("rotation") if spec.get("rotation") is not None else np.eye(3), float).reshape(3, 3)
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{where}: object {name!r}: a box needs center (3), size (3) and an optional "
                             "rotation (3 x 3), in metres") from None
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(s > 0)):
            raise InputError(f"{where}: object {name!r}: centre, size (> 0) and rotation must be finite numbers")
        if np.abs(r.T @ r - np.eye(3)).max() > 1e-6:
            raise InputError(f"{where}: object {name!r}: its rotation is not a rotation matrix")
        return cls(name, c, s, r)

    def same_as(self, other: Box, tol: float = 1e-6) -> bool:
        return (np.abs(self.center - other.center).max() <= tol and np.abs(self.size - other.size).max() <= tol
                and np.abs(self.rotation - other.rotation).max() <= 1e-6)


@dataclass
class World:
    """What the plan is checked against.

    Attributes
    ----------
    tray : dmgplan.model.tray.Tray
    dmg : dmgplan.dmg.graph.DMG
    objects : list of Box or None
        None: the plan's objects are used (unverified).
    com : ndarray, shape (3,) or None
        COM of tray plus objects (m); None: the plan's (unverified).
    mass : float or None
        Objects' mass (kg) added to the tray's own, as for ``balance --mass``; None: the plan's.
    motion : dict or None
        ``vmax_m_s``, ``amax_m_s2``, ``wmax_rad_s``, ``alpha_max_rad_s2``; None: :data:`DEFAULT_MOTION`.
    regions : dict or None
        {1: polygon (K, 2), 2: ...} (m); None: the tray config's.
    limits : tuple or None
        Per-arm (force N, torque N m); None: the tray config's.
    sources : dict
        Where the tray and the DMG came from (filled in by the caller).
    """

    tray: Any
    dmg: Any
    objects: list[Box] | None = None
    com: np.ndarray | None = None
    mass: float | None = None
    motion: dict[str, float] | None = None
    regions: dict[int, np.ndarray] | None = None
    sources: dict[str, str] = field(default_factory=dict)
    limits: tuple[float, float] | None = None

    def resolved(self, doc: dict) -> Resolved:
        """The world with the plan's copies filled in where the user gave none."""
        src = {"tray": self.sources.get("tray", f"given ({self.tray.name})"),
               "dmg": self.sources.get("dmg", "given"),
               "gripper, tray mass, gravity": "the tray config",
               "limits": "the tray config" if self.limits is None else "given",
               "regions": self.sources.get("regions", "the tray config" if self.regions is None else "given")}
        if self.objects is None:
            objs = [Box.from_spec(ob.get("geometry"), str(ob.get("name", f"object {i}")), "the plan")
                    for i, ob in enumerate(doc["objects"])]
            src["objects"] = UNVERIFIED
        else:
            objs = list(self.objects)
            src["objects"] = f"given ({len(objs)})"
        if self.com is None:
            com = np.asarray(doc["com"], float)
            src["com"] = UNVERIFIED
        else:
            com = np.asarray(self.com, float).reshape(-1)
            if com.size == 2:
                com = np.array([com[0], com[1], float(self.tray.com[2])])
            src["com"] = "given"
        if self.mass is None:
            mass = float(doc["mass"]["objects_kg"])
            src["mass"] = UNVERIFIED
        else:
            mass = float(self.mass)
            src["mass"] = "given"
        motion = dict(DEFAULT_MOTION if self.motion is None else self.motion)
        src["motion limits"] = "the defaults (balance's)" if self.motion is None else "given"
        regions = self.regions or {g: np.asarray(self.tray.config.regions[g].polygon, float) for g in (1, 2)}
        total = float(self.tray.config.mass) + mass
        lim = self.tray.config.limits
        limits = (float(lim.force), float(lim.torque)) if self.limits is None else tuple(map(float, self.limits))
        return Resolved(self.tray, self.dmg, objs, com, mass, total, total * np.asarray(self.tray.config.gravity, float),
                        motion, regions, src, limits)


@dataclass(frozen=True)
class Resolved:
    """A world with every part fixed: what the checks read (see :class:`World`)."""

    tray: Any
    dmg: Any
    objects: list[Box]
    com: np.ndarray
    mass_objects: float
    mass_total: float
    f_com: np.ndarray
    motion: dict[str, float]
    regions: dict[int, np.ndarray]
    sources: dict[str, str]
    limits: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        return dict(self.sources)
