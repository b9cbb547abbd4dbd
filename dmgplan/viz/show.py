"""Figures of files: tell a document by its ``"schema"`` key (a batch by its lines) and write the right figure.

:func:`show_file` is what ``dmgplan show`` calls. The figures are in :mod:`dmgplan.viz.dmg`,
:mod:`dmgplan.viz.plan` and :mod:`dmgplan.viz.profile`; all are drawn with the fixed style of
:mod:`dmgplan.viz.theme` and written as 150 dpi PNGs (or SVG, PDF) with no time stamp, so that the
same input gives the same bytes. matplotlib is imported inside the functions only; without it
:func:`dmgplan.viz.theme.require_matplotlib` raises :class:`~dmgplan.errors.InputError` naming the
extra to install.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dmgplan.core.jsonio import atomic_write
from dmgplan.core.schemas import ESTIMATE as ESTIMATE_SCHEMA
from dmgplan.core.schemas import JOINTS as JOINTS_SCHEMA
from dmgplan.core.schemas import PATH as PATH_SCHEMA
from dmgplan.core.schemas import VERIFY as VERIFY_SCHEMA
from dmgplan.errors import InputError
from dmgplan.io.documents import file_kind, load_tray_for, plan_view
from dmgplan.viz.dmg import dmg_figure
from dmgplan.viz.plan import plan_figure
from dmgplan.viz.profile import profile_figure
from dmgplan.viz.theme import FIGURE_FORMATS, figure_bytes, png_size, require_matplotlib

# ---------------------------------------------------------------------------- files


def show_file(source: str | Path, out: str | Path, *, profile: bool = False, tray: str | Path | None = None) -> dict[str, Any]:
    """Draw any document dmgplan writes as a PNG, SVG or PDF: what ``dmgplan show`` does.

    Parameters
    ----------
    source : str or Path
        A DMG (``dmgplan.dmg/1``), plan (``dmgplan.plan/1``), gait, placement (``dmgplan.place/1``),
        COM estimate (``dmgplan.estimate/1``), path (``dmgplan.path/1``), joints (``dmgplan.joints/1``)
        or verify report (``dmgplan.verify/1``) JSON file, a JSON lines batch of plans, a force-torque
        log (``.csv``), or ``-`` (stdin, JSON).
    out : str or Path
        Figure to write (atomically): ``.png``, ``.svg`` or ``.pdf``.
    profile : bool
        For a plan: draw the wrench profile instead of the top view.
    tray : str or Path, optional
        Tray config, bundled name or mesh to draw (default: the one the file records).

    Returns
    -------
    dict
        ``kind`` (``dmg``, ``plan``, ``gait``, ``place``, ``estimate``, ``batch``, ``path``, ``joints``, ``verify``,
        ``log`` or ``profile``), ``out``, ``width_px``, ``height_px``, ``bytes``.
    """
    require_matplotlib()
    suffix = Path(out).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise InputError(f"{out}: figures are written as PNG, SVG or PDF; give a file name ending in "
                         f"{', '.join(FIGURE_FORMATS)} (or .gif, .mp4 for an animation)", param="out")
    if str(source) != "-" and Path(source).suffix.lower() == ".csv":
        return _show_log(source, out, profile)
    docs = read_documents(source)
    if len(docs) != 1 or str(source).endswith(".jsonl"):
        if profile:
            raise InputError("a wrench profile is drawn for one plan or gait; this file is a batch", param="profile")
        from dmgplan.viz.sheet import batch_figure

        kind = "batch"
        first = next((d for d in docs if isinstance(d, dict) and "tray" in d), {})
        fig = batch_figure(docs, load_tray_for(first.get("tray"), tray), Path(str(source)).name)
        return _write(fig, out, kind)
    doc = docs[0]
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if schema in OTHER_KINDS:
        return _show_other(doc, OTHER_KINDS[schema], out, profile, tray)
    try:
        kind = "estimate" if schema == ESTIMATE_SCHEMA else file_kind(doc, str(source))
    except InputError:
        raise InputError(f"{source}: cannot draw a document of schema {schema!r}; dmgplan show draws a DMG, plan, gait, "
                         "placement, COM estimate, path, joints or verify document, a JSON lines batch of plans or a "
                         "force-torque log (.csv)") from None
    if kind == "estimate":
        if profile:
            raise InputError("a wrench profile is drawn for a plan or gait; this file is a COM estimate", param="profile")
        from dmgplan.viz.sheet import estimate_figure

        name = doc.get("tray")
        fig = estimate_figure(doc, load_tray_for({"name": name} if isinstance(name, str) else name, tray))
    elif kind == "dmg":
        if profile:
            raise InputError("a wrench profile is drawn for a plan or gait; this file is a DMG", param="profile")
        from dmgplan.dmg.graph import DMG

        dmg = DMG.from_dict(doc, source=str(source))
        fig = dmg_figure(dmg, load_tray_for(doc.get("tray"), tray))
    elif kind == "place":
        if profile:
            raise InputError("a wrench profile is drawn for a plan or gait; this file is a placement map", param="profile")
        from dmgplan.viz.place import place_figure

        fig = place_figure(doc, load_tray_for(doc.get("tray"), tray))
    elif profile:
        kind = "profile"
        fig = profile_figure(plan_view(doc, str(source)))
    else:
        fig = plan_figure(plan_view(doc, str(source)), load_tray_for(doc.get("tray"), tray))
    return _write(fig, out, kind)


OTHER_KINDS = {PATH_SCHEMA: "path", JOINTS_SCHEMA: "joints", VERIFY_SCHEMA: "verify"}
"""Documents drawn by :mod:`dmgplan.viz.documents` (schema -> kind)."""


def _show_other(doc: dict[str, Any], kind: str, out, profile: bool, tray) -> dict[str, Any]:
    """A path, joints or verify document drawn by :mod:`dmgplan.viz.documents`."""
    from dmgplan.viz import documents

    if profile:
        raise InputError(f"a wrench profile is drawn for a plan or gait; this file is a {kind} document", param="profile")
    if kind == "path":
        fig = documents.path_figure(doc, load_tray_for(doc.get("tray"), tray))
    elif kind == "joints":
        fig = documents.joints_figure(doc)
    else:
        fig = documents.verify_figure(doc)
    return _write(fig, out, kind)


def _show_log(source, out, profile: bool) -> dict[str, Any]:
    """A force-torque log (CSV) drawn as each arm's force and torque against time."""
    from dmgplan.estimation.ftlog import read_log
    from dmgplan.viz.documents import log_figure

    if profile:
        raise InputError("a wrench profile is drawn for a plan or gait; this file is a force-torque log", param="profile")
    return _write(log_figure(read_log(source)), out, "log")


def _write(fig, out, kind: str) -> dict[str, Any]:
    """Write ``fig`` to ``out`` (its suffix says the format); the facts ``show`` reports."""
    suffix = Path(out).suffix.lower()
    data = figure_bytes(fig, suffix)
    atomic_write(out, data)
    if suffix == ".png":
        w, h = png_size(data)
    else:
        w, h = (int(round(v * fig.dpi)) for v in fig.get_size_inches())
    return {"kind": kind, "out": str(out), "width_px": w, "height_px": h, "bytes": len(data)}


def read_documents(source) -> list:
    """The documents of a JSON file, of a JSON lines file (one per line), or of stdin (``-``)."""
    import json
    import sys

    if str(source) == "-":
        text, name = sys.stdin.read(), "stdin"
    else:
        path = Path(source)
        if not path.is_file():
            raise InputError(f"file not found: {path}")
        text, name = path.read_text(encoding="utf-8-sig"), str(path)
    try:
        return [json.loads(text)]
    except json.JSONDecodeError:
        pass
    docs = []
    for i, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            docs.append(json.loads(line))
        except json.JSONDecodeError as exc:
            raise InputError(f"{name} is neither JSON nor JSON lines (line {i}: {exc.msg}); was it written by "
                             "dmgplan?") from None
    if not docs:
        raise InputError(f"{name} is empty; expected a dmgplan JSON document or a JSON lines batch")
    return docs
