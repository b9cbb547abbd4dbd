"""What a DMG's build assumed, and where the DMG records it.

A DMG records every default its build assumed in its ``tray.assumed`` list, one sentence each,
the same sentences the command line says once on stderr: the keys the tray config (or bare mesh)
left out (:attr:`TrayConfig.assumed <dmgplan.model.config.TrayConfig.assumed>`: the gripper, the
mass, the regions, the start grasps, the limits) and the sampling resolution when neither the
caller nor the config's ``dmg`` block gave it. A DMG made from a config that gives every key
records nothing (and has no ``assumed`` key). Plans and gaits made on a DMG carry its list in
their ``dmg`` block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from dmgplan.dmg.graph import DEFAULT_ANGLE_STEP

__all__ = ["DEFAULT_STEP", "BuildResolution", "build_resolution", "assumed_record", "recorded_assumed"]

DEFAULT_STEP = 0.005
"""Contact-point spacing (m) of a build when neither the caller nor the tray config gives one."""


@dataclass(frozen=True)
class BuildResolution:
    """The resolution a build uses and what of it was assumed.

    Attributes
    ----------
    step : float
        Contact-point spacing (m).
    angle_step : float
        Orientation sampling step (rad).
    assumed : tuple of str
        One sentence per value nobody gave (``"DMG step: 5 mm (none given)"``).
    """

    step: float
    angle_step: float
    assumed: tuple[str, ...] = ()


def build_resolution(config, step: float | None = None, angle_step: float | None = None) -> BuildResolution:
    """The step and angle step of a build: as given, else the tray config's ``dmg`` block, else the defaults.

    Parameters
    ----------
    config : dmgplan.model.config.TrayConfig
    step : float, optional
        Contact-point spacing (m); None: not given.
    angle_step : float, optional
        Orientation step (rad); None: not given.
    """
    said = []
    block = config.dmg or {}
    if step is None:
        step = block.get("step")
        if step is None:
            step = DEFAULT_STEP
            said.append(f"DMG step: {step * 1000:g} mm (none given)")
    if angle_step is None:
        angle_step = block.get("angle_step")
        if angle_step is None:
            angle_step = DEFAULT_ANGLE_STEP
            said.append(f"DMG angle step: {math.degrees(angle_step):g} deg (none given)")
    return BuildResolution(float(step), float(angle_step), tuple(said))


def assumed_record(config, resolution_assumed=()) -> dict[str, list[str]]:
    """``{"assumed": [...]}`` for a DMG's ``tray`` record (the config's and the resolution's), or ``{}``."""
    said = [*config.assumed, *resolution_assumed]
    return {"assumed": said} if said else {}


def recorded_assumed(meta: Any) -> list[str]:
    """The ``tray.assumed`` sentences a DMG's ``meta`` records (``[]`` when none or malformed)."""
    tray = meta.get("tray") if isinstance(meta, dict) else None
    said = tray.get("assumed") if isinstance(tray, dict) else None
    return [str(s) for s in said] if isinstance(said, list) else []
