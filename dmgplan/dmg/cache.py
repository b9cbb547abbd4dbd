"""On-disk cache of built DMGs, keyed by mesh hash, units, gripper and resolution.

The cache folder is :func:`dmgplan.core.cachedir.cache_dir` (``$DMGPLAN_CACHE`` or ``~/.cache/dmgplan``). Entries are DMG JSON files
written atomically (temp file + rename), so concurrent processes never see half a file: two
processes building the same key at once both build, and the last rename wins with identical
content.
"""

from __future__ import annotations

import hashlib
import json
import logging

from dmgplan.core.cachedir import cache_dir
from dmgplan.core.jsonio import dumps
from dmgplan.dmg.assumed import assumed_record, build_resolution
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InputError
from dmgplan.model.tray import Tray

LOG = logging.getLogger("dmgplan")


def cache_key(tray: Tray, step: float, angle_step: float, assumed=(), **build_kwargs) -> str:
    """Hex key of a DMG build: mesh sha256, units, scale, pose, gripper model, resolution, and what the
    DMG records as assumed (``assumed``: its sentences; a build that assumed nothing keeps its key)."""
    payload = {
        "mesh": tray.mesh.sha256,
        "units": tray.mesh.units,
        "scale": tray.mesh.scale,
        "pose": [round(x, 12) for x in tray.config.mesh_transform.ravel().tolist()],
        "gravity": [round(x, 12) for x in tray.config.gravity.tolist()],
        "gripper": tray.config.gripper.to_dict(),
        "step": round(step, 12),
        "angle_step": round(angle_step, 12),
        "build": {k: round(v, 12) if isinstance(v, float) else v for k, v in sorted(build_kwargs.items())},
        "format": 1,
        **({"assumed": list(assumed)} if assumed else {}),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:24]


def load_or_build(tray: Tray, step: float | None = None, angle_step: float | None = None, use_cache: bool = True,
                  progress=None, **build_kwargs) -> tuple[DMG, bool]:
    """The DMG of ``tray`` from the cache, or built (and cached).

    ``step`` / ``angle_step`` default to the tray config's ``dmg`` values, else 5 mm / 5 deg (then
    recorded as assumed, :mod:`dmgplan.dmg.assumed`).

    Returns
    -------
    dmg : DMG
    cached : bool
        True when it came from the cache.
    """
    res = build_resolution(tray.config, step, angle_step)
    key = cache_key(tray, res.step, res.angle_step, assumed_record(tray.config, res.assumed).get("assumed"),
                    **build_kwargs)
    path = cache_dir() / f"{tray.name}-{key}.dmg.json"
    if use_cache and path.is_file():
        try:
            return DMG.load(path), True
        except InputError as exc:  # DmgFormatError, or not JSON at all (a truncated file)
            LOG.warning("ignoring unreadable cache entry %s (%s); rebuilding", path, exc)
    from dmgplan.dmg.build import build_dmg

    dmg = build_dmg(tray, step, angle_step, progress=progress, **build_kwargs)
    # return the graph as the cache holds it: the JSON round trip rounds floats (jsonio.FLOAT_DIGITS),
    # and near-ties (angles, contacts) decided by that round-off would make the first (building)
    # run plan differently from the later (cached) runs
    dmg = DMG.from_dict(json.loads(dumps(dmg.to_dict())), source=str(path))
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            dmg.save(path)
        except (OSError, InputError) as exc:  # atomic_write reports OSError as InputError
            LOG.warning("could not write the DMG cache %s: %s", path, exc)
    return dmg, False
