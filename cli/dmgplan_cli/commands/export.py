"""``dmgplan export FILE``: a plan's gripper poses in the robot base frame (CSV, YAML), a DMG as GLB."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dmgplan.errors import InputError

from .. import options as opt
from .. import params as P
from ..common import emit_text, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers

SUFFIX_FORMAT = {".csv": "csv", ".yaml": "yaml", ".yml": "yaml", ".glb": "glb"}


def _format(fmt: str | None, out: Path | None, kind: str) -> str:
    """The output format: --format, else from --out's suffix, else csv (plan) / glb (DMG)."""
    if fmt is None:
        fmt = SUFFIX_FORMAT.get(out.suffix.lower()) if out is not None else None
        fmt = fmt or ("glb" if kind == "dmg" else "csv")
    fmt = fmt.lower()
    if fmt not in ("csv", "yaml", "glb"):
        raise InputError(f"--format must be csv, yaml or glb, got {fmt!r}")
    if kind == "dmg" and fmt != "glb":
        raise InputError(f"a DMG exports as glb (mesh + nodes for a 3D viewer), not {fmt}; poses come from a plan")
    if kind != "dmg" and fmt == "glb":
        raise InputError("a plan exports as csv or yaml (gripper poses); glb export takes a DMG JSON")
    return fmt


def register(app: typer.Typer) -> None:
    """Add the ``export`` command to ``app``."""

    @app.command("export", cls=numbers_command({"--tray-pose": 7}))
    @handle_errors
    def export(
        file: Path = typer.Argument(..., metavar="FILE",
                                    help="A plan JSON (dmgplan balance) or a DMG JSON (dmgplan build); '-': stdin."),
        fmt: P.fmt("csv or yaml (a plan's poses), glb (a DMG); default from --out's suffix.") = None,
        tray_pose: str | None = typer.Option(
            None, "--tray-pose", metavar="X Y Z QX QY QZ QW",
            help="The tray's pose in the robot base frame: position (m) and unit quaternion, scalar last "
                 "(default identity: poses stay in the tray frame)."),
        out: P.out("the export", "stdout; glb needs --out") = None,
        tray: P.tray("Tray config, bundled name or mesh (glb: the mesh to include; default the one FILE records).") = None,
        units: P.Units = None,
        scale: P.Scale = None,
        no_tray: Annotated[bool, typer.Option("--no-tray", help="glb: leave the tray mesh out.",
                                              rich_help_panel=P.TRAY_PANEL)] = False,
        quiet: P.Quiet = False,
    ) -> None:
        """Export a plan's gripper poses in the robot base frame, or a DMG for a 3D viewer.

        A plan: one row per trajectory sample with both grippers' poses (position m, quaternion qx qy qz qw, qw >= 0):
        T_base_gripper = T_base_tray T_tray_gripper, the gripper frame of docs/dmg.md (origin at finger 1's contact,
        z the outward normal, x towards the palm). A DMG: binary glTF with the tray mesh, a sphere per node (coloured
        by component), each arc as a fan, the edges as lines.

        Example: dmgplan export plan.json --format csv --tray-pose 0.45 0 0.2 0 0 0 1 --out poses.csv

        Example: dmgplan export paper_tray.dmg.json --format glb --out dmg.glb
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.io.documents import file_kind
        from dmgplan.io.export import export_glb, export_plan

        doc = opt.read_document(file)
        kind = file_kind(doc, str(file))
        if kind == "place":
            raise InputError(f"{file}: a placement map has no poses to export; export a plan, a gait or a DMG")
        fmt = _format(fmt, out, kind)
        pose = parse_numbers(tray_pose, "--tray-pose", (7,), "X Y Z QX QY QZ QW (m, unit quaternion scalar last)")
        if kind == "dmg":
            if pose is not None:
                raise InputError("--tray-pose applies to a plan's poses; a DMG is exported in the tray frame")
            if out is None or str(out) == "-":
                raise InputError("glb is a binary file: give --out FILE.glb")
            t = None if no_tray else opt.tray_for_document(doc, tray, units, scale, quiet)
            info = export_glb(doc, out, t)
            if not quiet:
                err(f"dmgplan: wrote {info['out']} ({info['bytes'] / 1024:.0f} KiB): "
                    f"{'tray mesh, ' if t is not None else ''}{info['nodes']} nodes, {info['edges']} edges")
            return
        t = opt.tray_for_document(doc, tray, units, scale, quiet) if tray is not None or units is not None else None
        text = export_plan(doc, fmt, pose, None, t)
        emit_text(text, out)
        if not quiet:
            n = len(doc["trajectory"]["samples"])
            frame = "tray frame" if pose is None else "robot base frame"
            dest = f" -> {out}" if out is not None and str(out) != "-" else ""
            err(f"dmgplan: {n} samples x 2 grippers, poses in the {frame} ({fmt}){dest}")
