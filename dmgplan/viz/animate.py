"""Animations of timed plans and gaits: ``dmgplan show PLAN --out plan.gif`` (or ``.mp4``).

Every frame is a figure in the style of :mod:`dmgplan.viz.theme`: on top the tray, its regions, the
objects, the COM, the start and target grasps, **both grippers' bodies at that instant** (their
footprints, :func:`dmgplan.viz.plan.gripper_footprint`) and the paths travelled so far; below, the
wrench profile (per-arm force with the force error and the payload limit, the torque each arm
carries, which is the torque error ``|tau_e|``, with the torque limit) with a time cursor.

The poses come from the plan's own trajectory (``trajectory.samples``: at each sample the pose
of the gripper that moves, WB Algorithm 1 timed with trapezoidal profiles); :func:`plan_track`
gives both grippers' poses at every sample (the other gripper stays where it was) and
:func:`poses_at` interpolates them linearly in time, angles unwrapped, so a gripper turning in
place turns smoothly. Nothing is re-planned.

Frames are ``fps`` per second of plan time (default 20), at most ``max_frames`` (default 400; then
spread evenly over the plan), 150 dpi. A GIF is played back in plan time. The same plan gives the
same bytes: fixed style, fixed palette per animation, no time stamps; MP4 needs ``ffmpeg`` on the
PATH and is encoded single-threaded with bit-exact flags.
"""

from __future__ import annotations

import io
import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.jsonio import atomic_write, read_json
from dmgplan.errors import InputError
from dmgplan.io.documents import both_grippers, file_kind, load_tray_for, plan_view
from dmgplan.viz.plan import draw_plan, gripper_footprint, plan_title
from dmgplan.viz.profile import draw_profile
from dmgplan.viz.theme import DPI, GRIPPER_COLORS, new_figure, require_matplotlib, style

DEFAULT_FPS = 20.0
DEFAULT_MAX_FRAMES = 400
FIGURE_SIZE = (5.6, 7.0)
"""Inches (at 150 dpi: 840 x 1050 px)."""
MIN_WIDTH_PX = 480
FORMATS = (".gif", ".mp4")


# ---------------------------------------------------------------------------- the plan's motion
@dataclass(frozen=True)
class Track:
    """Both grippers' poses at every trajectory sample.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times (s), non-decreasing.
    moving : ndarray of int, shape (T,)
        The gripper that moves into sample i (from sample i - 1).
    positions, normals : ndarray, shape (T, 2, 3)
        Contact point (m) and normal of gripper 1 and 2.
    angles : ndarray, shape (T, 2)
        Orientations (rad), unwrapped along time per gripper.
    widths : ndarray, shape (2,)
        Pinch widths (m) of the start grasps (for the second finger's footprint).
    """

    t: np.ndarray
    moving: np.ndarray
    positions: np.ndarray
    normals: np.ndarray
    angles: np.ndarray
    widths: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0


def _grasp(doc: dict, which: str, g: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    gr = doc[which][str(g)]
    p, n = np.asarray(gr["position"], float), np.asarray(gr["normal"], float)
    width = 2.0 * float(np.dot(p - np.asarray(gr.get("grasp_point", gr["position"]), float), n))
    return p, n, float(gr["angle"]), width


def plan_track(plan: Mapping[str, Any]) -> Track:
    """Both grippers' poses at each sample of a plan's (or gait's) ``trajectory.samples``.

    A sample holds the pose of the gripper that moved (``gripper``); the other keeps its last pose,
    or its start grasp before its first sample.

    Raises
    ------
    InputError
        No ``trajectory.samples``, or samples without ``t``, ``gripper``, ``position``, ``angle``.
    """
    plan = plan_view(plan)
    samples = (plan.get("trajectory") or {}).get("samples")
    if not samples:
        raise InputError("the plan has no 'trajectory.samples' to animate; re-run 'dmgplan balance'")
    t, moving, pos, nrm, ang = both_grippers(plan)
    if np.any(np.diff(t) < 0):
        raise InputError("trajectory samples are not in time order")
    widths = np.array([_grasp(plan, "start", g)[3] for g in (1, 2)])
    return Track(t, moving, pos, nrm, np.unwrap(ang, axis=0), widths)


def poses_at(track: Track, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (2, 3), unit normals (2, 3) and angles (2,) of both grippers at time ``t`` (s).

    Linear interpolation between the samples around ``t`` (clamped to the trajectory's span).
    """
    tt = track.t
    if len(tt) == 1 or t <= tt[0]:
        return track.positions[0].copy(), track.normals[0].copy(), track.angles[0].copy()
    if t >= tt[-1]:
        return track.positions[-1].copy(), track.normals[-1].copy(), track.angles[-1].copy()
    j = int(np.searchsorted(tt, t, side="right"))    # tt[j-1] <= t < tt[j]
    a = 0.0 if tt[j] == tt[j - 1] else (t - tt[j - 1]) / (tt[j] - tt[j - 1])
    lerp = lambda x: (1 - a) * x[j - 1] + a * x[j]  # noqa: E731
    n = lerp(track.normals)
    return lerp(track.positions), n / np.linalg.norm(n, axis=1, keepdims=True), lerp(track.angles)


def frame_times(duration: float, fps: float = DEFAULT_FPS, max_frames: int = DEFAULT_MAX_FRAMES) -> np.ndarray:
    """Times (s) of the frames: ``fps`` per second over ``[0, duration]``, both ends, at most ``max_frames``.

    ``n = min(max_frames, floor(duration * fps) + 1)`` frames, evenly spaced from 0 to ``duration``
    (one frame when nothing moves).
    """
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"frames per second must be > 0, got {fps:g}", param="fps")
    if int(max_frames) != max_frames or max_frames < 2:
        raise InputError(f"the largest number of frames must be an integer >= 2, got {max_frames}", param="max_frames")
    if duration <= 0:
        return np.zeros(1)
    n = int(min(int(max_frames), math.floor(duration * fps + 1e-9) + 1))
    n = max(n, 2)
    return np.linspace(0.0, duration, n)


# ---------------------------------------------------------------------------- the figure
@dataclass
class AnimationFigure:
    """The figure and the artists each frame updates.

    Attributes
    ----------
    fig : matplotlib Figure
    top : Axes
        Top view (mm).
    marker : dict {gripper: Line2D}
        One point: the gripper's contact point (mm).
    trail : dict {gripper: Line2D}
        The path travelled so far (mm).
    bodies : dict {gripper: list of Polygon}
        The gripper's boxes (mm).
    cursors : list of Line2D
        The time cursor on each profile axes.
    dots : list of Line2D
        The profile values at the cursor.
    title : Text
    """

    fig: Any
    top: Any
    marker: dict
    trail: dict
    bodies: dict
    cursors: list
    dots: list
    title: Any


def _view_limits(top, track: Track, tray) -> None:
    """Axes limits (mm) that hold what is drawn and every gripper body along the track."""
    boxes = [np.asarray(top.dataLim.get_points())]
    if tray is not None:
        for i in range(len(track.t)):
            for g in (1, 2):
                for poly in gripper_footprint(tray, track.positions[i, g - 1], track.normals[i, g - 1],
                                              float(track.angles[i, g - 1]), float(track.widths[g - 1])):
                    boxes.append(poly * 1e3)
    pts = np.vstack(boxes)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.04 * float(max(hi - lo))
    top.set_xlim(lo[0] - pad, hi[0] + pad)
    top.set_ylim(lo[1] - pad, hi[1] + pad)


def animation_figure(plan: Mapping[str, Any], tray=None, size: tuple[float, float] = FIGURE_SIZE,
                     track: Track | None = None) -> AnimationFigure:
    """The static part of the animation (tray, regions, objects, COM, grasps, profile) and its moving artists.

    The moving artists are ``animated`` (left out of a full draw): :func:`render_frames` draws the
    static part once and each frame's moving artists over it.
    """
    from matplotlib.patches import Polygon

    plan = plan_view(plan)
    fig, axes = new_figure(*size, nrows=3, height_ratios=[2.4, 1, 1])
    top, ax_f, ax_t = axes
    ax_t.sharex(ax_f)
    with style():
        static = plan.with_blocks(paths=[])               # the paths are drawn as they are travelled
        draw_plan(top, static, tray, footprints=False, legend=False)
        for path in plan.paths:                           # the whole route, faint
            P = np.asarray(path.get("positions", []), float).reshape(-1, 3) * 1e3
            if len(P) > 1:
                top.plot(P[:, 0], P[:, 1], ":", color=GRIPPER_COLORS[int(path["gripper"])], lw=0.9, alpha=0.6, zorder=6)
        _view_limits(top, track if track is not None else plan_track(plan), tray)
        top.set_aspect("equal", adjustable="box")
        top.set_xlabel("x (mm)")
        top.set_ylabel("y (mm)")
        top.set_title(plan_title(plan), fontsize=8.5)
        top.legend(loc="lower right", fontsize=5.5, ncol=2, framealpha=0.85)
        title = top.text(0.01, 0.98, "", transform=top.transAxes, ha="left", va="top", fontsize=8, zorder=20,
                         bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="#999999", alpha=0.9))
        draw_profile((ax_f, ax_t), plan)
        for ax in (ax_f, ax_t):
            leg = ax.get_legend()
            if leg is not None:
                leg.remove()
        ax_f.legend(loc="upper right", fontsize=6.5, ncol=2)
        ax_t.legend(loc="upper right", fontsize=6.5)
        marker, trail, bodies = {}, {}, {}
        for g in (1, 2):
            c = GRIPPER_COLORS[g]
            trail[g], = top.plot([], [], "-", color=c, lw=2.2, zorder=7)
            marker[g], = top.plot([], [], "o", color=c, mec="white", mew=0.8, ms=6, zorder=12)
            n_boxes = len(tray.config.gripper.boxes_at(0.0)) if tray is not None else 0
            bodies[g] = [top.add_patch(Polygon(np.zeros((3, 2)), closed=True, facecolor=c, alpha=0.35, edgecolor=c,
                                               lw=1.0, zorder=11)) for _ in range(n_boxes)]
        cursors = [ax.axvline(0.0, color="black", lw=1.0, zorder=10) for ax in (ax_f, ax_t)]
        dots = [ax_f.plot([], [], "o", color=GRIPPER_COLORS[g], ms=4, zorder=11)[0] for g in (1, 2)]
        dots.append(ax_t.plot([], [], "o", color="#444444", ms=4, zorder=11)[0])
    af = AnimationFigure(fig, top, marker, trail, bodies, cursors, dots, title)
    for a in moving_artists(af):
        a.set_animated(True)
    return af


def moving_artists(af: AnimationFigure) -> list:
    """The artists a frame changes, in drawing order."""
    return ([af.trail[g] for g in (1, 2)] + [p for g in (1, 2) for p in af.bodies[g]] + [af.marker[g] for g in (1, 2)]
            + af.cursors + af.dots + [af.title])


def _trail(track: Track, g: int, t: float, now: np.ndarray) -> np.ndarray:
    """Positions (k, 2) mm of gripper ``g`` from the start to time ``t`` (ending at ``now``)."""
    past = track.positions[track.t <= t, g - 1, :2]
    return np.vstack([past, now[None, :2]]) * 1e3


def draw_frame(af: AnimationFigure, plan: Mapping[str, Any], track: Track, t: float, tray=None) -> None:
    """Move the artists of ``af`` to time ``t`` (s)."""
    P, N, A = poses_at(track, t)
    for g in (1, 2):
        x, y = P[g - 1, :2] * 1e3
        af.marker[g].set_data([x], [y])
        tr = _trail(track, g, t, P[g - 1])
        af.trail[g].set_data(tr[:, 0], tr[:, 1])
        if af.bodies[g]:
            for patch, poly in zip(af.bodies[g], gripper_footprint(tray, P[g - 1], N[g - 1], float(A[g - 1]),
                                                                   float(track.widths[g - 1]))):
                patch.set_xy(poly * 1e3)
    for c in af.cursors:
        c.set_xdata([t, t])
    wp = plan.get("wrench_profile") or {}
    wt = np.asarray(wp.get("t", []), float)
    if len(wt):
        force = np.asarray(wp["force_N"], float).reshape(-1, 2)
        for g in (1, 2):
            af.dots[g - 1].set_data([t], [float(np.interp(t, wt, force[:, g - 1]))])
        af.dots[2].set_data([t], [float(np.interp(t, wt, np.asarray(wp["torque_Nm"], float)))])
    j = int(np.searchsorted(track.t, t, side="left"))
    g = int(track.moving[min(max(j, 1), len(track.t) - 1)]) if len(track.t) > 1 else 0
    doing = "" if t >= track.t[-1] else f", gripper {g} moving"
    af.title.set_text(f"t = {t:5.2f} s of {track.duration:.2f} s{doing}")


def iter_frames(plan: Mapping[str, Any], tray=None, *, fps: float = DEFAULT_FPS, max_frames: int = DEFAULT_MAX_FRAMES,
                size: tuple[float, float] = FIGURE_SIZE) -> Iterator[tuple[float, np.ndarray, AnimationFigure]]:
    """Draw the animation frame by frame.

    Yields
    ------
    t : float
        Plan time of the frame (s).
    rgb : ndarray, shape (H, W, 3), uint8
        The frame's pixels.
    figure : AnimationFigure
        The figure, its artists as drawn for this frame (until the next one is drawn).
    """
    plan = plan_view(plan)
    track = plan_track(plan)
    times = frame_times(track.duration, fps, max_frames)
    af = animation_figure(plan, tray, size, track)
    with style():
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = FigureCanvasAgg(af.fig)
        canvas.draw()                     # lays out once and draws the static part (not the animated artists)
        af.fig.set_layout_engine("none")
        background = canvas.copy_from_bbox(af.fig.bbox)
        for t in times:
            canvas.restore_region(background)
            draw_frame(af, plan, track, float(t), tray)
            for a in moving_artists(af):
                af.fig.draw_artist(a)
            yield float(t), np.asarray(canvas.buffer_rgba())[..., :3].copy(), af


def render_frames(plan: Mapping[str, Any], tray=None, progress=None, **options) -> tuple[list[np.ndarray], np.ndarray]:
    """All frames (list of (H, W, 3) uint8) and their plan times (F,) s; ``options`` of :func:`iter_frames`;
    ``progress(done, total)`` is called after each frame."""
    times, frames = [], []
    total = len(frame_times(plan_track(plan_view(plan)).duration,
                            **{k: v for k, v in options.items() if k in ("fps", "max_frames")}))
    for t, rgb, _ in iter_frames(plan, tray, **options):
        times.append(t)
        frames.append(rgb)
        if progress is not None:
            progress(len(frames), total)
    return frames, np.array(times)


def gif_frame_ms(frame_s: float) -> int:
    """The duration a GIF frame really gets (ms): GIF stores centiseconds, at least 2."""
    return max(int(round(frame_s * 100)), 2) * 10


# ---------------------------------------------------------------------------- files
def gif_bytes(frames: list[np.ndarray], frame_s: float) -> bytes:
    """An endlessly looping GIF of RGB frames, ``frame_s`` seconds each, one palette for all frames."""
    from PIL import Image

    # one palette for every frame (no flicker, deterministic), from pixels of up to 8 frames spread over the film
    picks = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), 8)).round().astype(int))
    sample = np.vstack([frames[i][::2, ::2] for i in picks])
    palette = Image.fromarray(sample).quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    buf = io.BytesIO()
    ms = gif_frame_ms(frame_s)
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=ms, loop=0, optimize=False)
    return buf.getvalue()


def mp4_bytes(frames: list[np.ndarray], fps: float) -> bytes:
    """H.264 MP4 of RGB frames at ``fps`` playback frames per second, via ``ffmpeg`` (bit-exact, 1 thread)."""
    exe = shutil.which("ffmpeg")
    if exe is None:
        raise InputError("writing an .mp4 needs ffmpeg on the PATH (e.g. apt-get install ffmpeg); write a .gif instead")
    h, w = frames[0].shape[:2]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "a.mp4")
        cmd = [exe, "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}",
               "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", "medium", "-crf", "20",
               "-pix_fmt", "yuv420p", "-threads", "1", "-fflags", "+bitexact", "-flags:v", "+bitexact",
               "-map_metadata", "-1", "-movflags", "+faststart", out]
        proc = subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), capture_output=True)
        if proc.returncode != 0:
            msg = proc.stderr.decode("utf-8", "replace").strip().splitlines()
            raise InputError(f"ffmpeg could not write the MP4: {msg[-1] if msg else 'exit ' + str(proc.returncode)}")
        return Path(out).read_bytes()


def animate_file(source: str | Path, out: str | Path, *, tray: str | Path | None = None, fps: float = DEFAULT_FPS,
                 max_frames: int = DEFAULT_MAX_FRAMES, progress=None, on_encode=None) -> dict[str, Any]:
    """Animate a plan or gait JSON file into a GIF or MP4: what ``dmgplan show PLAN --out x.gif`` does.

    Parameters
    ----------
    source : path
        A plan (``dmgplan.plan/1``) or gait (``dmgplan.gait/1``) JSON file.
    out : path
        ``.gif`` or ``.mp4`` to write (atomically).
    tray : str or Path, optional
        Tray to draw (default: the one the file records).
    fps, max_frames : see :func:`frame_times`.
    progress : callable, optional
        ``progress(done, total)`` after each frame drawn.
    on_encode : callable, optional
        ``on_encode(what)`` once all frames are drawn, before they are encoded (``what``: e.g.
        ``"encoding 40 frames as GIF"``), for a progress display's next phase.

    Returns
    -------
    dict
        ``kind``, ``out``, ``frames``, ``fps`` (playback), ``width_px``, ``height_px``, ``bytes``, ``duration_s``.
    """
    require_matplotlib()
    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise InputError(f"{out}: animations are written as {' or '.join(FORMATS)}", param="out")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise InputError("writing an .mp4 needs ffmpeg on the PATH (e.g. apt-get install ffmpeg); write a .gif instead")
    doc = read_json(source)
    kind = file_kind(doc, str(source))
    if kind == "dmg":
        raise InputError(f"{source}: a DMG has no motion to animate; give a plan ('dmgplan balance') or a gait")
    plan = plan_view(doc, str(source))
    frames, times = render_frames(plan, load_tray_for(doc.get("tray"), tray), progress, fps=fps, max_frames=max_frames)
    frame_s = float(times[1] - times[0]) if len(times) > 1 else 1.0 / fps
    if on_encode is not None:
        on_encode(f"encoding {len(frames)} frames as {suffix[1:].upper()}")
    data = gif_bytes(frames, frame_s) if suffix == ".gif" else mp4_bytes(frames, 1.0 / frame_s)
    atomic_write(out, data)
    h, w = frames[0].shape[:2]
    playback = 1000.0 / gif_frame_ms(frame_s) if suffix == ".gif" else 1.0 / frame_s  # what the file plays at
    return {"kind": kind, "out": str(out), "frames": len(frames), "fps": playback, "width_px": w,
            "height_px": h, "bytes": len(data), "duration_s": float(times[-1]), "dpi": DPI}
