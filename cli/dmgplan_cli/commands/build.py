"""``dmgplan build [TRAY]``: build the DMG of a tray (config, bundled name or mesh file) and save it as JSON."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from .. import options as opt
from .. import params as P
from ..common import emit_text, err, handle_errors, later, progress_callback, quiet_level, setup_logging
from ..multivalue import numbers_command


def _default_out(name: str) -> Path:
    """``<tray name>.dmg.json`` in the current folder."""
    return Path(f"{name}.dmg.json")


def register(app: typer.Typer) -> None:
    """Add the ``build`` command to ``app``."""

    @app.command("build", cls=numbers_command())
    @handle_errors
    def build(
        tray: P.TrayArg = None,
        tray_opt: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        gripper: P.Gripper = None,
        step: P.Step = None,
        angle_step: P.AngleStep = None,
        slide_step: Annotated[str, typer.Option(
            "--slide-step", metavar="MM", help="Spacing of the collision checks along an edge's slide: mm, or with a unit.",
            rich_help_panel=P.DMG_PANEL)] = "2.5",
        rotation_weight: Annotated[float, typer.Option(
            "--rotation-weight", help="Metres of edge length added per radian of change of the arcs' middles.",
            rich_help_panel=P.DMG_PANEL)] = 0.0,
        smooth_angle: Annotated[float, typer.Option(
            "--smooth-angle", metavar="DEG", help="Largest angle (degrees) between adjacent faces of one smooth region.",
            rich_help_panel=P.DMG_PANEL)] = 10.0,
        out: P.out("the DMG JSON", "<tray name>.dmg.json in the current folder") = None,
        quiet: P.Quiet = False,
        no_progress: Annotated[bool, typer.Option(
            "--no-progress", help="No progress bar (it is drawn only on a terminal anyway).",
            rich_help_panel=P.OUTPUT_PANEL)] = False,
    ) -> None:
        """Build the Dexterous Manipulation Graph of a tray and write it as DMG JSON (docs/dmg.md).

        Nodes are contact points with one arc of collision-free gripper orientations each, edges the
        collision-free slides between neighbouring nodes. With no --out: <tray name>.dmg.json here.

        Example: dmgplan build

        Example: dmgplan build tray.stl --units mm --step 5 --angle-step 5 --out tray.dmg.json

        Example: dmgplan build --tray pybullet_tray --step 10mm --angle-step 10 --out pybullet.dmg.json
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.dmg.assumed import build_resolution
        from dmgplan.dmg.build import build_dmg
        from dmgplan.dmg.compact import dmg_compact_json

        step_given, angle_given = opt.resolution(step, angle_step)
        slide_mm = opt.length_mm(slide_step, "--slide-step")
        t = opt.load_tray(opt.tray_ref(tray, tray_opt), units, scale, True, gripper)
        res = build_resolution(t.config, step_given, angle_given)
        step_m, angle_rad = res.step, res.angle_step
        if (t.config.assumed or res.assumed) and not quiet:
            later(f"dmgplan: {t.name}: assumed " + "; ".join([*t.config.assumed, *res.assumed]))
        dest = out if out is not None else _default_out(t.name)
        cb, close = progress_callback(not (quiet or no_progress), f"building the DMG of {t.name}", "points")
        try:
            dmg = build_dmg(t, step=step_given, angle_step=angle_given, smooth_angle=math.radians(smooth_angle),
                            slide_step=slide_mm / 1000.0, rotation_weight=rotation_weight, progress=cb)
        finally:
            close()
        emit_text(dmg_compact_json(dmg) + "\n", dest)  # the bytes of emit_json(dmg.to_dict(), dest)
        if not quiet:
            where = "stdout" if str(dest) == "-" else str(dest)
            b = dmg.meta.get("build", {})
            err(f"dmgplan: built {t.name} at {step_m * 1000:g} mm / {math.degrees(angle_rad):g} deg: {dmg.n_nodes} nodes, "
                f"{dmg.n_edges} edges, {dmg.n_components()} component(s) in {b.get('time_s', 0.0):.2f} s -> {where}")
