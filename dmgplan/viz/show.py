"""Figures of files: tell a DMG, a plan or a gait by its ``"schema"`` key and write the right PNG.

:func:`show_file` is what ``dmgplan show`` calls. The figures are in :mod:`dmgplan.viz.dmg`,
:mod:`dmgplan.viz.plan` and :mod:`dmgplan.viz.profile`; all are drawn with the fixed style of
:mod:`dmgplan.viz.theme` and written as 150 dpi PNGs with no time stamp, so that the same input
gives the same bytes. matplotlib is imported inside the functions only; without it
:func:`dmgplan.viz.theme.require_matplotlib` raises :class:`~dmgplan.errors.InputError` naming the
extra to install.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dmgplan.core.jsonio import atomic_write, read_json
from dmgplan.errors import InputError
from dmgplan.io.documents import file_kind, load_tray_for, plan_view
from dmgplan.viz.dmg import dmg_figure
from dmgplan.viz.plan import plan_figure
from dmgplan.viz.profile import profile_figure
from dmgplan.viz.theme import png_bytes, png_size, require_matplotlib

# ---------------------------------------------------------------------------- files


def show_file(source: str | Path, out: str | Path, *, profile: bool = False, tray: str | Path | None = None) -> dict[str, Any]:
    """Draw a DMG or plan JSON file as a PNG: what ``dmgplan show`` does.

    Parameters
    ----------
    source : str or Path
        A DMG (``dmgplan.dmg/1``), plan (``dmgplan.plan/1``), gait or placement (``dmgplan.place/1``) JSON file.
    out : str or Path
        PNG to write (atomically).
    profile : bool
        For a plan: draw the wrench profile instead of the top view.
    tray : str or Path, optional
        Tray config, bundled name or mesh to draw (default: the one the file records).

    Returns
    -------
    dict
        ``kind`` (``dmg``, ``plan``, ``gait``, ``place`` or ``profile``), ``out``, ``width_px``, ``height_px``, ``bytes``.
    """
    require_matplotlib()
    if Path(out).suffix.lower() != ".png":
        raise InputError(f"{out}: figures are written as PNG; give a file name ending in .png", param="out")
    doc = read_json(source)
    kind = file_kind(doc, str(source))
    if kind == "dmg":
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
    data = png_bytes(fig)
    atomic_write(out, data)
    w, h = png_size(data)
    return {"kind": kind, "out": str(out), "width_px": w, "height_px": h, "bytes": len(data)}
