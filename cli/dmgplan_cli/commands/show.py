"""``dmgplan show FILE``: draw a DMG, a plan or a plan's wrench profile as a PNG, or animate a plan as a
GIF or MP4 (the viz extra)."""

from __future__ import annotations

from pathlib import Path

import typer

from dmgplan.errors import InputError

from ..common import err, handle_errors, setup_logging


def _default_out(src: Path, profile: bool) -> Path:
    """``<file>.png`` (``<file>.profile.png`` for --profile) next to the current folder's view of it."""
    name = src.name[: -len(".json")] if src.name.endswith(".json") else src.stem
    return Path(f"{name}.profile.png" if profile else f"{name}.png")


def _is_joints(file: Path) -> bool:
    """Whether FILE is a joints document (``dmgplan.joints/1``)."""
    from dmgplan.io.jsonio import read_json

    doc = read_json(file)
    return isinstance(doc, dict) and doc.get("schema") == "dmgplan.joints/1"


def register(app: typer.Typer) -> None:
    """Add the ``show`` command to ``app``."""

    @app.command("show")
    @handle_errors
    def show(
        file: Path = typer.Argument(..., metavar="FILE",
                                    help="A DMG JSON (dmgplan build / import-dmg) or a plan JSON (dmgplan balance)."),
        out: Path | None = typer.Option(None, "--out", "-o",
                                        help="PNG to write (default: FILE's name with .png, .profile.png with --profile); "
                                             ".gif or .mp4 (needs ffmpeg): an animation of a plan or gait."),
        profile: bool = typer.Option(False, "--profile", help="For a plan: per-arm force and torque against time."),
        tray: str | None = typer.Option(None, "--tray",
                                        help="Tray config, bundled name or mesh to draw (default: the one FILE records)."),
        fps: float = typer.Option(20.0, "--fps", help="Animation: frames per second of plan time."),
        max_frames: int = typer.Option(400, "--max-frames", help="Animation: at most this many frames (spread over the plan)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary line; warnings only."),
        joints: Path | None = typer.Option(None, "--joints", help="With --out plan.rrd: a joints document (dmgplan joints) "
                                                                  "whose arms to record too."),
    ) -> None:
        """Draw a DMG or a plan as a 150 dpi PNG (needs matplotlib: pip install 'dmgplan\\[viz]').

        The kind of FILE is read from its "schema" key. A DMG: nodes coloured by component, each node's arc as a fan
        of the gripper's x directions (towards the palm), edges. A plan: tray, regions, objects, COM, start and target
        grasps, both paths numbered in execution order, penalised edges. --profile: the forces and torques each arm
        carries along the plan, the limits and the poses over them. The same input gives the same bytes.

        --out plan.gif (or .mp4): the plan's or gait's motion, frame by frame from its own trajectory: both grippers'
        bodies moving and turning, the paths so far, a time cursor on the wrench profile; --fps frames per second of
        plan time (default 20), at most --max-frames (400); 150 dpi.

        Examples: dmgplan show paper_tray.dmg.json --out dmg.png; dmgplan show plan.json --profile --out wrench.png;
        dmgplan show plan.json --out plan.gif
        """
        setup_logging(quiet)
        if joints is not None and (out is None or out.suffix.lower() != ".rrd"):
            raise InputError("--joints goes with --out plan.rrd; a joints document is drawn by itself")
        if out is not None and (out.suffix.lower() == ".rrd" or _is_joints(file)):
            from dmgplan.viz.robot import show_robot

            return show_robot(file, out, tray, joints, fps, max_frames, quiet)
        from dmgplan.viz.show import show_file
        from dmgplan.viz.theme import require_matplotlib

        require_matplotlib()
        dest = out if out is not None else _default_out(file, profile)
        if dest.suffix.lower() in (".gif", ".mp4"):
            if profile:
                raise InputError("--profile draws a PNG; an animation (.gif, .mp4) always shows the profile below")
            from dmgplan.viz.animate import animate_file

            info = animate_file(file, dest, tray=tray, fps=fps, max_frames=max_frames)
            if not quiet:
                err(f"dmgplan: animated {file} ({info['kind']}) -> {info['out']} ({info['frames']} frames, "
                    f"{info['fps']:.1f} fps over {info['duration_s']:.2f} s, {info['width_px']} x {info['height_px']} px, "
                    f"{info['bytes'] / 1024:.0f} KiB)")
            return
        info = show_file(file, dest, profile=profile, tray=tray)
        if not quiet:
            err(f"dmgplan: drew {file} ({info['kind']}) -> {info['out']} ({info['width_px']} x {info['height_px']} px, "
                f"{info['bytes'] / 1024:.0f} KiB)")
