"""The parallel gripper model (boxes in the gripper frame) and the arms' payload limits.

A gripper is described by boxes (fingers, palm, body) in the gripper frame of
:mod:`dmgplan.geometry.frames`; ``trays/grippers/yumi.yaml`` is the bundled ABB YuMi model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import ConfigError
from dmgplan.model.reader import UNIT_SCALE, ConfigReader, bundled_dir, load_yaml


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
    """A parallel gripper made of boxes in the gripper frame (see :mod:`dmgplan.geometry.frames`).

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
        r = ConfigReader(d, source)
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
            br = ConfigReader(bd, source, f"boxes.{i}")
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
    return GripperModel.from_dict(load_yaml(path), source=str(path))


# ---------------------------------------------------------------------------- tray
@dataclass(frozen=True)
class Limits:
    """Per-arm limits: payload force (N) and torque (N m) each arm may carry."""

    force: float
    torque: float

    def to_dict(self) -> dict[str, float]:
        return {"force_N": self.force, "torque_Nm": self.torque}
