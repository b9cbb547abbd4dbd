"""``dmgplan build [TRAY]``: build the DMG of a tray (config, bundled name or mesh file) and save it as JSON."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from dmgplan.errors import InputError

from ..common import emit_json, err, handle_errors, progress_callback, setup_logging


def _default_out(name: str) -> Path:
    """``<tray name>.dmg.json`` in the current folder."""
    return Path(f"{name}.dmg.json")


def register(app: typer.Typer) -> None:
    """Add the ``build`` command to ``app``."""

    @app.command("build")
    @handle_errors
    def build(
        tray: str | None = typer.Argument(
            None, metavar="TRAY",
            help="Tray config (YAML), bundled tray name (paper_tray, paper_tray_tall, pybullet_tray, l_plate) or a mesh "
                 "file (STL, OBJ, PLY, OFF). Default: paper_tray."),
        units: str | None = typer.Option(
            None, "--units", "-u", help="Unit of the mesh file's coordinates: mm, m, cm or in (overrides the config's)."),
        scale: float | None = typer.Option(None, "--scale", help="Extra scale factor applied after the unit (e.g. a URDF's 0.5)."),
        gripper: str | None = typer.Option(
            None, "--gripper", "-g", help="Gripper YAML or bundled name (default: the config's, else yumi)."),
        step: float | None = typer.Option(
            None, "--step", help="Spacing of the contact points, mm (default: the tray config's, else 5)."),
        angle_step: float | None = typer.Option(
            None, "--angle-step", help="Orientation sampling, degrees; must divide 360 (default: the config's, else 5)."),
        slide_step: float = typer.Option(2.5, "--slide-step", help="Spacing of the collision checks along an edge's slide, mm."),
        rotation_weight: float = typer.Option(
            0.0, "--rotation-weight", help="Metres of edge length added per radian of change of the arcs' middles."),
        smooth_angle: float = typer.Option(
            10.0, "--smooth-angle", help="Largest angle (degrees) between adjacent faces of one smooth region."),
        out: Path | None = typer.Option(
            None, "--out", "-o", help="Output DMG JSON (default: <tray name>.dmg.json in the current folder; '-' = stdout)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary line, no progress bar; warnings only."),
        no_progress: bool = typer.Option(False, "--no-progress", help="No progress bar (it is drawn only on a terminal anyway)."),
    ) -> None:
        """Build the Dexterous Manipulation Graph of a tray and write it as DMG JSON (docs/dmg.md).

        Nodes are contact points with one arc of collision-free gripper orientations each, edges the
        collision-free slides between neighbouring nodes. Examples:

        dmgplan build                                   # bundled paper tray -> paper_tray.dmg.json

        dmgplan build tray.stl --units mm --step 5 --angle-step 5 --out tray.dmg.json

        dmgplan build pybullet_tray --step 10 --angle-step 10 --out - | jq .components
        """
        setup_logging(quiet)
        from dmgplan.dmg.build import build_dmg
        from dmgplan.model.tray import Tray

        for opt, v in (("--step", step), ("--slide-step", slide_step)):
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"{opt} must be a positive length in mm, got {v:g}")
        t = Tray.load(tray, units=units, scale=scale, gripper=gripper)
        step_m = step / 1000.0 if step is not None else t.config.dmg.get("step", 0.005)
        angle_rad = math.radians(angle_step) if angle_step is not None else t.config.dmg.get("angle_step", math.radians(5.0))
        dest = out if out is not None else _default_out(t.name)
        cb, close = progress_callback(not (quiet or no_progress), "building DMG")
        try:
            dmg = build_dmg(t, step=step_m, angle_step=angle_rad, smooth_angle=math.radians(smooth_angle),
                            slide_step=slide_step / 1000.0, rotation_weight=rotation_weight, progress=cb)
        finally:
            close()
        emit_json(dmg.to_dict(), dest)
        if not quiet:
            where = "stdout" if str(dest) == "-" else str(dest)
            b = dmg.meta.get("build", {})
            err(f"dmgplan: built {t.name} at {step_m * 1000:g} mm / {math.degrees(angle_rad):g} deg: {dmg.n_nodes} nodes, "
                f"{dmg.n_edges} edges, {dmg.n_components()} component(s) in {b.get('time_s', 0.0):.2f} s -> {where}")
