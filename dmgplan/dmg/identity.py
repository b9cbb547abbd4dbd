"""A DMG's identity, and whether a DMG was made for a given tray.

The identity is a short hash of everything a plan made on the DMG depends on: the nodes
(positions, normals, pinch widths, arcs), the edges (ends, lengths, slide angles, base costs),
the sampling resolution, the gripper model and the mesh it was built from (sha256 of the file,
units, scale, bounds). A DMG whose gripper boxes were moved or whose widths were changed is
another DMG. Numbers are rounded to 9 decimals first, so that a DMG and its JSON round trip
(12 significant digits) share one identity.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from dmgplan.errors import InputError


def _canonical(obj: Any) -> Any:
    """JSON-ready copy with floats rounded to 9 decimals and NaN / inf as strings."""
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return round(v, 9) + 0.0 if math.isfinite(v) else str(v)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return _canonical(obj.tolist())
    return obj


TRAY_KEYS = ("sha256", "units", "scale", "bounds_m")
"""The parts of a DMG's ``tray`` record its identity covers (not paths or names)."""


def dmg_identity(dmg) -> str:
    """16 hex digits of sha256 over the graph, its resolution, gripper and mesh (see the module docstring).

    Parameters
    ----------
    dmg : dmgplan.dmg.graph.DMG
    """
    h = hashlib.sha256()
    for a in (dmg.positions, dmg.normals, dmg.widths, dmg.arc_start, dmg.arc_end, dmg.edges, dmg.lengths,
              np.nan_to_num(dmg.edge_angles, nan=-1.0), dmg.base_costs):
        h.update(np.ascontiguousarray(np.round(np.asarray(a, float), 9) + 0.0).tobytes())
    meta = dmg.meta if isinstance(dmg.meta, dict) else {}
    tray = meta.get("tray") if isinstance(meta.get("tray"), dict) else {}
    record = {"resolution": meta.get("resolution") or {}, "gripper": meta.get("gripper") or {},
              "tray": {k: tray.get(k) for k in TRAY_KEYS if k in tray}}
    h.update(json.dumps(_canonical(record), sort_keys=True).encode())
    return h.hexdigest()[:16]


def _gripper_differs(recorded: dict, model) -> str | None:
    """What differs between a DMG's gripper record and a gripper model, or None."""
    mine = _canonical(model.to_dict())
    theirs = _canonical(recorded)
    for key in ("max_opening", "finger_length", "clearance", "symmetric"):
        if key in theirs and theirs[key] != mine[key]:
            return f"{key} {theirs[key]} vs {mine[key]}"
    if "boxes" in theirs:
        strip = [{k: b.get(k) for k in ("attach", "center", "size")} for b in theirs["boxes"]]
        if strip != [{k: b[k] for k in ("attach", "center", "size")} for b in mine["boxes"]]:
            return "its boxes"
    return None


def check_dmg_matches(tray, dmg, source: str = "the DMG") -> None:
    """Refuse a DMG built from another mesh or with another gripper than ``tray``'s.

    Parts the DMG does not record (an imported DMG has no gripper) are not compared.

    Raises
    ------
    InputError
        One line naming the DMG's tray and mesh and the tray given.
    """
    meta = dmg.meta if isinstance(dmg.meta, dict) else {}
    rec = meta.get("tray") if isinstance(meta.get("tray"), dict) else {}
    name = rec.get("name", "?")
    sha = rec.get("sha256")
    if sha and sha != tray.mesh.sha256:
        raise InputError(f"{source} was built for tray {name} (mesh sha256 {str(sha)[:12]}), not for the tray given, "
                         f"{tray.name} (mesh sha256 {tray.mesh.sha256[:12]}); give the DMG built for this tray, or "
                         "the tray the DMG names")
    bounds = rec.get("bounds_m")
    if bounds is not None and np.abs(np.asarray(bounds, float) - np.asarray(tray.mesh.bounds, float)).max() > 1e-6:
        raise InputError(f"{source} was built for tray {name} with bounds {np.round(bounds, 4).tolist()} m, the tray "
                         f"given, {tray.name}, has {np.round(tray.mesh.bounds, 4).tolist()} m (another unit, scale or pose)")
    grip = meta.get("gripper")
    if isinstance(grip, dict) and grip:
        why = _gripper_differs(grip, tray.config.gripper)
        if why is not None:
            raise InputError(f"{source} was built with gripper {grip.get('name', '?')}, the tray {tray.name} has gripper "
                             f"{tray.config.gripper.name} ({why} differ); rebuild the DMG for this tray")
