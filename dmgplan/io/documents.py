"""Reading dmgplan documents back: what kind a file is, a plan or gait as its typed result, the tray it names.

:func:`plan_view` is the one reader of plans and gaits: it checks a document once and returns the
typed, read-only :class:`~dmgplan.planning.result.Plan` or :class:`~dmgplan.gait.result.GaitPlan`
(a typed result is returned as it is). The figures (:mod:`dmgplan.viz`) and the pose export
(:mod:`dmgplan.io.export`) read plans and gaits through it, so that both formats are handled in
one place.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.schemas import DMG as DMG_SCHEMA
from dmgplan.core.schemas import GAIT as GAIT_SCHEMA
from dmgplan.core.schemas import PLACE as PLACE_SCHEMA
from dmgplan.core.schemas import PLAN as PLAN_SCHEMA
from dmgplan.errors import InputError
from dmgplan.gait.result import GaitPlan
from dmgplan.planning.result import Plan, ResultDocument

LOG = logging.getLogger("dmgplan")


def file_kind(doc: Any, source: str = "file") -> str:
    """``"dmg"``, ``"plan"``, ``"gait"`` or ``"place"`` from a JSON document's ``"schema"`` key.

    Raises :class:`InputError` for any other document.
    """
    schema = doc.get("schema") if isinstance(doc, Mapping) else None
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


def plan_view(doc: Any, source: str = "plan") -> Plan | GaitPlan:
    """A plan or a gait as its typed result, checked once (the one reader of both formats).

    A ``dmgplan.plan/1`` document becomes a :class:`Plan`, a ``dmgplan.gait/1`` one a :class:`GaitPlan`
    (whose ``targets`` are the grasps it reaches and ``paths`` its runs of slides, in execution
    order); ``start``, ``com``, ``trajectory``, ``wrench_profile``, ``limit_violations``, ... have the
    same form in both. The document is held, not copied; a typed result is returned as it is.

    Raises
    ------
    InputError
        Another document, or one missing ``start``, ``targets``, ``paths`` or ``com``.
    """
    if isinstance(doc, ResultDocument):
        return doc
    schema = doc.get("schema") if isinstance(doc, Mapping) else None
    if schema == GAIT_SCHEMA:
        view: Plan | GaitPlan = GaitPlan(doc)
        runs = (doc.get("gait") or {}).get("runs")
        derived = "paths" not in doc and runs is not None
        got = {"targets": view.targets if derived else doc.get("targets"), "paths": view.paths if derived else doc.get("paths")}
    elif schema == PLAN_SCHEMA:
        view = Plan(doc)
        got = {"targets": doc.get("targets"), "paths": doc.get("paths")}
    else:
        raise InputError(f"{source}: not a plan (schema {schema!r}); expected {PLAN_SCHEMA} ('dmgplan balance') "
                         f"or {GAIT_SCHEMA} ('dmgplan gait')")
    got.update(start=doc.get("start"), com=doc.get("com"))
    missing = [k for k in ("start", "targets", "paths", "com") if got[k] is None]
    if missing:
        raise InputError(f"{source}: malformed {schema} document, key {missing[0]!r} missing; re-run dmgplan")
    return view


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
    found = find_tray(meta)
    if found is None:
        refs = [r for r in (meta.get("config"), meta.get("name")) if r]
        LOG.warning("cannot find the tray of this file (%s); drawing without the tray outline (give the tray "
                    "explicitly)", ", ".join(map(str, refs)) or "no tray recorded")
        return None
    tray, ref = found
    sha = meta.get("sha256") or meta.get("mesh_sha256")
    if sha and tray.mesh.sha256 != sha:
        LOG.warning("the tray %s found for this file has another mesh than the one it was made with "
                    "(sha256 %s, expected %s); give the tray explicitly", ref, tray.mesh.sha256[:12], str(sha)[:12])
    return tray


def find_tray(meta: Mapping[str, Any] | None):
    """``(tray, ref)``: the tray a document's ``tray`` block names (its ``config`` path, else its bundled
    ``name``; a mesh read in the recorded ``units``), or None when neither loads. Says nothing."""
    from dmgplan.model.tray import Tray

    meta = meta or {}
    for ref in (meta.get("config"), meta.get("name")):
        if not ref or not isinstance(ref, (str, Path)):
            continue
        units = meta.get("units") if str(ref).lower().endswith((".stl", ".obj", ".ply", ".off")) else None
        try:
            return Tray.load(ref, units=units), ref
        except InputError:
            continue
    return None


def both_grippers(plan: Mapping[str, Any], normals=None, source: str = "plan"):
    """Both grippers' poses at every sample of a plan's (or gait's) ``trajectory.samples``.

    A sample holds the pose of the gripper that moved (``gripper``); the other keeps its last pose,
    or its start grasp (``start``) before its first sample.

    Parameters
    ----------
    plan : Plan, GaitPlan or dict
        A plan or gait (a document is read with :func:`plan_view`).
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
    plan = plan_view(plan, source)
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
