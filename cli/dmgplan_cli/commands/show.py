"""``dmgplan show FILE``: draw a DMG, a plan or a plan's wrench profile as a PNG, or animate a plan as a
GIF or MP4 (the viz extra)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dmgplan.errors import InputError

from .. import options as opt
from .. import params as P
from ..common import err, handle_errors, progress_callback, quiet_level, setup_logging
from ..multivalue import numbers_command


def _default_out(src: Path, profile: bool) -> Path:
    """``<file>.png`` (``<file>.profile.png`` for --profile) next to the current folder's view of it."""
    name = src.name[: -len(".json")] if src.name.endswith(".json") else src.stem
    return Path(f"{name}.profile.png" if profile else f"{name}.png")


def _is_joints(file: Path) -> bool:
    """Whether FILE is a joints document (``dmgplan.joints/1``)."""
    from dmgplan.core.jsonio import read_json
    from dmgplan.core.schemas import JOINTS
    from dmgplan.errors import InputError

    if str(file) == "-" or file.suffix.lower() != ".json" or not file.is_file():
        return False  # stdin, a JSON lines batch or a missing file: the figures' reader says what it is
    try:
        doc = read_json(file)
    except InputError:
        return False
    return isinstance(doc, dict) and doc.get("schema") == JOINTS


def register(app: typer.Typer) -> None:
    """Add the ``show`` command to ``app``."""

    @app.command("show", cls=numbers_command())
    @handle_errors
    def show(
        file: Path = typer.Argument(..., metavar="FILE",
                                    help="Any document dmgplan writes: a DMG, plan, gait, placement map, COM estimate, "
                                         "path, joints, verify report, a JSON lines batch of plans or a force-torque "
                                         "log (CSV); '-': a JSON document on stdin (give --out)."),
        out: Annotated[Path | None, typer.Option(
            "--out", "-o", metavar="FILE",
            help="Figure to write: .png, .svg or .pdf (default: FILE's name with .png, .profile.png with --profile); "
                 ".gif or .mp4 (needs ffmpeg): an animation of a plan or gait.", rich_help_panel=P.OUTPUT_PANEL)] = None,
        profile: bool = typer.Option(False, "--profile", help="For a plan: per-arm force and torque against time."),
        tray: P.tray("Tray config, bundled name or mesh to draw (default: the one FILE records).") = None,
        units: P.Units = None,
        scale: P.Scale = None,
        fps: float = typer.Option(20.0, "--fps", help="Animation: frames per second of plan time."),
        max_frames: int = typer.Option(400, "--max-frames", help="Animation: at most this many frames (spread over the plan)."),
        quiet: P.Quiet = False,
        joints: Annotated[Path | None, typer.Option(
            "--joints", help="With --out plan.rrd: a joints document (dmgplan joints) whose arms to record too.",
            rich_help_panel=P.OUTPUT_PANEL)] = None,
    ) -> None:
        """Draw any document dmgplan writes as a 150 dpi PNG, an SVG or a PDF (needs matplotlib: pip install 'dmgplan\\[viz]').

        The kind of FILE is read from its "schema" key. A DMG: nodes coloured by component, each node's arc as a fan
        of the gripper's x directions (towards the palm), edges. A plan or gait: tray, regions, objects, COM, start
        (dashed) and target (solid) grasps, the paths numbered in execution order, penalised edges. A placement map:
        the heat map of feasible centres. A COM estimate: the COM and its 2-sigma ellipse (and its series when the
        document holds them). A JSON lines batch: a sheet of small top views, one per plan. A path: its contact
        points over the tray. Joints: each arm's joint angles against time. A verify report: every check, passed or
        failed. A force-torque log (CSV): each arm's force and torque against time. --profile: the forces
        and torques each arm carries along the plan, the limits and the poses over them. The same input gives the
        same bytes.

        --out plan.gif (or .mp4): the plan's or gait's motion, frame by frame from its own trajectory: both grippers'
        bodies moving and turning, the paths so far, a time cursor on the wrench profile; --fps frames per second of
        plan time (default 20), at most --max-frames (400); 150 dpi.

        Example: dmgplan show paper_tray.dmg.json --out dmg.png

        Example: dmgplan show plan.json --profile --out wrench.svg

        Example: dmgplan show plan.json --out plan.gif --max-frames 20
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        if joints is not None and (out is None or out.suffix.lower() != ".rrd"):
            raise InputError("--joints goes with --out plan.rrd; a joints document is drawn by itself")
        if out is not None and (out.suffix.lower() == ".rrd" or (out.suffix.lower() in (".gif", ".mp4") and _is_joints(file))):
            from dmgplan.viz.robot import show_robot

            return show_robot(file, out, tray, joints, fps, max_frames, quiet)
        from dmgplan.viz.show import show_file
        from dmgplan.viz.theme import require_matplotlib

        require_matplotlib()
        if out is None and str(file) == "-":
            raise InputError("a document read from stdin has no name to derive the figure's from: give --out FILE.png")
        dest = out if out is not None else _default_out(file, profile)
        if units is not None or scale is not None:
            tray = opt.tray_for_document(opt.read_document(file), tray, units, scale, quiet)
        if dest.suffix.lower() in (".gif", ".mp4"):
            if profile:
                raise InputError("--profile draws a PNG; an animation (.gif, .mp4) always shows the profile below")
            from dmgplan.viz.animate import animate_file

            cb, close = progress_callback(not quiet, f"drawing {dest.name}", "frames")
            try:
                info = animate_file(file, dest, tray=tray, fps=fps, max_frames=max_frames, progress=cb,
                                    on_encode=cb and (lambda what: cb.relabel(f"{what} ({dest.name})")))
            finally:
                close()
            if not quiet:
                err(f"dmgplan: animated {file} ({info['kind']}) -> {info['out']} ({info['frames']} frames, "
                    f"{info['fps']:.1f} fps over {info['duration_s']:.2f} s, {info['width_px']} x {info['height_px']} px, "
                    f"{info['bytes'] / 1024:.0f} KiB)")
            return
        info = show_file(file, dest, profile=profile, tray=tray)
        if not quiet:
            err(f"dmgplan: drew {file} ({info['kind']}) -> {info['out']} ({info['width_px']} x {info['height_px']} px, "
                f"{info['bytes'] / 1024:.0f} KiB)")
