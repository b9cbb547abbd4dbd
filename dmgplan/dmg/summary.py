"""A summary of a DMG: counts, components, arc statistics, resolution and provenance.

:func:`dmg_summary` is what ``dmgplan info`` prints (as text or JSON); it computes everything from
the :class:`~dmgplan.dmg.graph.DMG` and its ``meta`` and never fails on a DMG that lacks some metadata
(imported DMGs have no build time nor gripper): missing values are ``None``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dmgplan.dmg.assumed import recorded_assumed
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.serial import SCHEMA

__all__ = ["dmg_summary"]


def _stats(x: np.ndarray, scale: float = 1.0) -> dict[str, float] | None:
    if len(x) == 0:
        return None
    x = np.asarray(x, dtype=float) * scale
    return {"min": float(x.min()), "mean": float(x.mean()), "max": float(x.max())}


def dmg_summary(dmg: DMG, source: str | None = None) -> dict[str, Any]:
    """Summarise a DMG.

    Parameters
    ----------
    dmg : DMG
    source : str, optional
        Where the DMG was read from (recorded as ``file``).

    Returns
    -------
    dict
        ``schema``, ``file``, ``identity`` (content hash), ``nodes``, ``points`` (distinct contact
        points), ``edges``, ``components`` (list of ``{id, nodes, normal}``), ``n_components``,
        ``arcs`` (``length_deg`` min/mean/max, ``per_point``: histogram ``{"1": n, "2": m, ...}`` of
        the number of arcs (nodes) per contact point, ``points_with_several_arcs``),
        ``edge_length_m`` (min/mean/max or None), ``isolated_nodes``, ``labelled`` (imported
        DMGs carry ``sv:ac`` labels), ``resolution`` (``step_m``, ``angle_step_deg``, ...),
        ``build`` (``time_s``, ``dmgplan_version``, ...), ``tray`` (name, mesh, units, sha256,
        ``defects``: holes, open edges, self-intersections of the mesh it was built on, or None),
        ``gripper`` (name, max opening, finger length; None when unknown), ``assumed`` (the defaults the
        build assumed, one sentence each; empty when the tray config gave everything).
        Lengths in metres, angles in degrees (the keys say which).
    """
    meta = dmg.meta or {}
    _, per_point = np.unique(dmg.point, return_counts=True) if dmg.n_nodes else (None, np.zeros(0, int))
    hist = {str(int(k)): int(v) for k, v in zip(*np.unique(per_point, return_counts=True))}
    degree = np.bincount(dmg.edges.ravel(), minlength=dmg.n_nodes) if dmg.n_nodes else np.zeros(0, int)
    res = dict(meta.get("resolution") or {})
    resolution = {
        "step_m": res.get("step_m"),
        "angle_step_deg": math.degrees(res["angle_step_rad"]) if res.get("angle_step_rad") else None,
        "angle_samples": res.get("angle_samples"),
        "slide_step_m": res.get("slide_step_m"),
        "smooth_angle_deg": math.degrees(res["smooth_angle_rad"]) if res.get("smooth_angle_rad") else None,
        "rotation_weight_m_per_rad": res.get("rotation_weight_m_per_rad"),
    }
    build = dict(meta.get("build") or {})
    tray = dict(meta.get("tray") or {})
    grip = meta.get("gripper") or {}
    gripper = None
    if grip:
        gripper = {"name": grip.get("name"), "max_opening_m": grip.get("max_opening"),
                   "finger_length_m": grip.get("finger_length"), "boxes": len(grip.get("boxes", []))}
    return {
        "schema": SCHEMA,
        "file": source,
        "identity": dmg.identity(),
        "nodes": dmg.n_nodes,
        "points": int(len(per_point)),
        "edges": dmg.n_edges,
        "n_components": int(len(np.unique(dmg.component))) if dmg.n_nodes else 0,
        "components": dmg.components_summary(),
        "arcs": {
            "length_deg": _stats(dmg.arc_lengths, 180.0 / math.pi),
            "per_point": hist,
            "points_with_several_arcs": int(np.sum(per_point > 1)),
        },
        "edge_length_m": _stats(dmg.lengths),
        "isolated_nodes": int(np.sum(degree == 0)),
        "labelled": dmg.labels is not None,
        "resolution": resolution,
        "build": {"time_s": build.get("time_s"), "dmgplan_version": build.get("dmgplan_version"),
                  "points_sampled": build.get("points"), "fcl_checks": build.get("fcl_checks"),
                  "edges_rejected_slide": build.get("edges_rejected_slide")},
        "tray": {"name": tray.get("name"), "mesh": tray.get("source"), "config": tray.get("config"),
                 "units": tray.get("units"), "scale": tray.get("scale"), "sha256": tray.get("sha256"),
                 "format": tray.get("format"), "defects": tray.get("defects")},
        "assumed": recorded_assumed(meta),
        "gripper": gripper,
    }
