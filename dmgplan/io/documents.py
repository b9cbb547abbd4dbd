"""Reading dmgplan documents back: what kind a file is, a plan or gait in one view, the tray it names.

The figures (:mod:`dmgplan.viz`), the pose export (:mod:`dmgplan.io.export`) and ``dmgplan verify``
read plans and gaits through :func:`plan_view`, so that both formats are handled in one place.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import InputError
from dmgplan.io.schemas import DMG as DMG_SCHEMA
from dmgplan.io.schemas import GAIT as GAIT_SCHEMA
from dmgplan.io.schemas import PLACE as PLACE_SCHEMA
from dmgplan.io.schemas import PLAN as PLAN_SCHEMA

LOG = logging.getLogger("dmgplan")


def file_kind(doc: Any, source: str = "file") -> str:
    """``"dmg"``, ``"plan"``, ``"gait"`` or ``"place"`` from a JSON document's ``"schema"`` key.

    Raises :class:`InputError` for any other document.
    """
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if schema == DMG_SCHEMA:
        return "dmg"
    if schema == PLAN_SCHEMA:
        return "plan"
    if schema == GAIT_SCHEMA:
        return "gait"
    if schema == PLACE_SCHEMA:
        return "place"
    raise InputError(f"{source}: cannot use a document of schema {schema!r}; expected a DMG ({DMG_SCHEMA}, "
                     f"'dmgplan build'), a plan ({PLAN_SCHEMA}, 'dmgplan balance'), a gait ({GAIT_SCHEMA}) or a placement "
                     f"({PLACE_SCHEMA}, 'dmgplan place')")


def plan_view(doc: Any, source: str = "plan") -> dict[str, Any]:
    """A plan or a gait, with the keys the figures and the pose export read.

    A ``dmgplan.plan/1`` plan is returned as is. A ``dmgplan.gait/1`` gait (:mod:`dmgplan.gait.planner`)
    gets ``targets`` (its ``reached`` grasps) and ``paths`` (its runs of slides, in execution
    order) added; everything else (``start``, ``com``, ``trajectory``, ``wrench_profile``,
    ``limit_violations``, ...) has the same form in both.

    Raises
    ------
    InputError
        Another document, or one missing ``start``, ``targets``, ``paths`` or ``com``.
    """
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if schema == GAIT_SCHEMA:
        runs = (doc.get("gait") or {}).get("runs")
        if "paths" not in doc and runs is not None:
            doc = dict(doc)
            doc["targets"] = doc.get("targets") or doc.get("reached")
            doc["paths"] = [{"gripper": r["gripper"], "nodes": r.get("nodes", []), "positions": r.get("positions", []),
                             "length_m": r.get("length_m", 0.0), "penalised_edges": r.get("penalised_edges", [])}
                            for r in runs]
            doc["order"] = doc.get("order") or (doc.get("gait") or {}).get("order")
    elif schema != PLAN_SCHEMA:
        raise InputError(f"{source}: not a plan (schema {schema!r}); expected {PLAN_SCHEMA} ('dmgplan balance') "
                         f"or {GAIT_SCHEMA} ('dmgplan gait')")
    missing = [k for k in ("start", "targets", "paths", "com") if doc.get(k) is None]
    if missing:
        raise InputError(f"{source}: malformed {schema} document, key {missing[0]!r} missing; re-run dmgplan")
    return doc


def load_tray_for(meta: dict[str, Any] | None, override: str | Path | None = None):
    """The :class:`~dmgplan.model.tray.Tray` a DMG or plan was made for, or None.

    Parameters
    ----------
    meta : dict or None
        The document's ``tray`` block: ``config`` (path of the tray config or mesh) and ``name``
        (a bundled tray), ``units``, ``scale``; ``sha256`` / ``mesh_sha256`` to check the mesh.
    override : str, Path or Tray, optional
        A tray config, bundled name or mesh given by the user (or the tray loaded from it): used
        instead, and errors loading it are raised.

    Returns
    -------
    Tray or None
        None (with a warning on the ``dmgplan`` logger) when the document's tray cannot be found.
    """
    from dmgplan.model.tray import Tray

    if isinstance(override, Tray):
        return override
    if override is not None:
        return Tray.load(override)
    meta = meta or {}
    refs = [r for r in (meta.get("config"), meta.get("name")) if r]
    for ref in refs:
        try:
            units = meta.get("units") if str(ref).lower().endswith((".stl", ".obj", ".ply", ".off")) else None
            tray = Tray.load(ref, units=units)
        except InputError:
            continue
        sha = meta.get("sha256") or meta.get("mesh_sha256")
        if sha and tray.mesh.sha256 != sha:
            LOG.warning("the tray %s found for this file has another mesh than the one it was made with "
                        "(sha256 %s, expected %s); give the tray explicitly", ref, tray.mesh.sha256[:12], str(sha)[:12])
        return tray
    LOG.warning("cannot find the tray of this file (%s); drawing without the tray outline (give the tray explicitly)",
                ", ".join(map(str, refs)) or "no tray recorded")
    return None


def both_grippers(plan: dict[str, Any], normals=None, source: str = "plan"):
    """Both grippers' poses at every sample of a plan's (or gait's) ``trajectory.samples``.

    A sample holds the pose of the gripper that moved (``gripper``); the other keeps its last pose,
    or its start grasp (``start``) before its first sample.

    Parameters
    ----------
    plan : dict
        A ``dmgplan.plan/1`` or ``dmgplan.gait/1`` document (through :func:`plan_view`).
    normals : sequence of ndarray (3,), optional
        The moving gripper's contact normal per sample; default the sample's ``normal`` (else the
        gripper's previous one).
    source : str
        Named in errors.

    Returns
    -------
    t : ndarray, shape (T,)
        Sample times (s).
    moving : ndarray of int, shape (T,)
        The gripper that moved at each sample (1 or 2).
    positions, normals : ndarray, shape (T, 2, 3)
        Contact points (m, tray frame) and unit normals of grippers 1 and 2.
    angles : ndarray, shape (T, 2)
        Orientation angles (rad).

    Raises
    ------
    InputError
        A sample without ``t``, ``gripper``, ``position`` or ``angle``, or naming another gripper.
    """
    samples = plan["trajectory"]["samples"]
    try:
        cur = {g: [np.asarray(plan["start"][str(g)][k], float) for k in ("position", "normal")]
               + [float(plan["start"][str(g)]["angle"])] for g in (1, 2)}
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{source}: the start grasps need position, normal and angle; re-run dmgplan") from None
    T = len(samples)
    t, moving = np.empty(T), np.empty(T, int)
    pos, nrm, ang = np.empty((T, 2, 3)), np.empty((T, 2, 3)), np.empty((T, 2))
    for i, s in enumerate(samples):
        try:
            g = int(s["gripper"])
            if g not in (1, 2):
                raise InputError(f"{source}: trajectory sample {i} names gripper {g}; expected 1 or 2")
            cur[g][0] = np.asarray(s["position"], float)
            if normals is not None:
                cur[g][1] = normals[i]
            elif "normal" in s:
                cur[g][1] = np.asarray(s["normal"], float)
            cur[g][2] = float(s["angle"])
            t[i], moving[i] = float(s["t"]), g
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{source}: trajectory sample {i}: expected t, gripper, position, angle; "
                             "re-run dmgplan") from None
        for k in (1, 2):
            pos[i, k - 1], nrm[i, k - 1], ang[i, k - 1] = cur[k]
    return t, moving, pos, nrm, ang
