"""Both arms of a joints document (``dmgplan.joints/1``) over time: ``dmgplan show joints.json --out robot.gif``.

Each frame is a 3-D view in the robot base frame: every arm as segments between its URDF joint
origins (root to tip, then the tool point), the tray's outline (its mesh's bounding box in the tray
frame, placed with the document's tray pose), the objects' boxes, and each gripper as its grasp
frame (a short segment along the approach from the contact towards the palm, and the pinch axis).
Frames are the document's samples at ``fps`` frames per second of trajectory time (at most
``max_frames``); one palette for all frames, so the same input gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.jsonio import atomic_write, read_json
from dmgplan.errors import InputError
from dmgplan.viz.theme import GRIPPER_COLORS, require_matplotlib, style

SIZE = (6.0, 5.0)
"""Figure size (inches)."""
ROBOT_DPI = 100
"""Pixels per inch of the frames (3-D frames are drawn whole: fewer pixels than the 2-D figures' DPI)."""


def _tray_pose(doc) -> np.ndarray:
    from dmgplan.robot.path import tray_pose_matrix

    tp = doc["tray_pose"]
    return tray_pose_matrix(list(tp["position"]) + list(tp["quaternion"]))


def _box_edges(lo, hi, T: np.ndarray) -> list[np.ndarray]:
    """The 12 edges (2, 3) of an axis-aligned box [lo, hi] (tray frame) in the base frame."""
    c = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    c = c @ T[:3, :3].T + T[:3, 3]
    pairs = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
    return [c[[a, b]] for a, b in pairs]


def scene_lines(doc: dict[str, Any], tray=None) -> list[np.ndarray]:
    """Static segments: the tray's bounding box and the objects' boxes, base frame."""
    T = _tray_pose(doc)
    lines = []
    if tray is not None:
        lo, hi = tray.mesh.bounds
        lines += _box_edges(lo, hi, T)
    for ob in (doc.get("plan") or {}).get("objects") or []:
        g = ob.get("geometry") or {}
        if g.get("type") == "box":
            c, s = np.asarray(g["center"], float), np.asarray(g["size"], float)
            lines += _box_edges(c - s / 2, c + s / 2, T)
    return lines


def arm_frames(doc: dict[str, Any], times: np.ndarray):
    """Per frame time: both arms' polylines and both tools' poses (4, 4), from the document's samples."""
    from dmgplan.robot.joints import chain_points, model_from_document

    model = model_from_document(doc)
    t = np.array([s["t"] for s in doc["samples"]], float)
    out = []
    for tf in times:
        i = int(min(np.searchsorted(t, tf, side="right") - 1, len(t) - 1))
        s = doc["samples"][max(i, 0)]
        q1, q2 = np.asarray(s["q1"], float), np.asarray(s["q2"], float)
        arms = chain_points(model, q1, q2)
        q = model.full_q(q1, q2)
        out.append((arms, [model.tool_pose(q, k) for k in (1, 2)]))
    return out


def _limits(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, float(np.max(hi - lo)) / 2 * 1.1 + 1e-3
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))


def render_robot_frames(doc: dict[str, Any], tray=None, fps: float = 10.0, max_frames: int = 200) -> tuple[list, np.ndarray]:
    """RGB frames (list of (H, W, 3) uint8) and their times (s)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = np.array([s["t"] for s in doc["samples"]], float)
    n = int(min(max_frames, max(2, np.floor((t[-1] - t[0]) * fps) + 1)))
    times = np.linspace(t[0], t[-1], n)
    frames_data = arm_frames(doc, times)
    static = scene_lines(doc, tray)
    allpts = np.vstack([p for arms, _ in frames_data for p in arms] + (static or [np.zeros((1, 3))]))
    frames = []
    with style():
        fig = Figure(figsize=SIZE, dpi=ROBOT_DPI)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot(projection="3d")
        for tf, (arms, tools) in zip(times, frames_data):
            ax.clear()
            _limits(ax, allpts)
            ax.view_init(elev=25, azim=-150)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.set_zlabel("z (m)")
            for seg in static:
                ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="0.45", lw=0.8)
            for g, (pl, T) in enumerate(zip(arms, tools), start=1):
                col = GRIPPER_COLORS[g]
                ax.plot(pl[:, 0], pl[:, 1], pl[:, 2], "-o", color=col, lw=2.0, ms=3)
                p, x, z = T[:3, 3], T[:3, 0], T[:3, 2]
                for d, w in ((x * 0.04, 2.5), (z * 0.015, 1.5)):
                    ax.plot(*np.stack([p, p + d]).T, color=col, lw=w)
            moving = doc["samples"][int(min(np.searchsorted([s["t"] for s in doc["samples"]], tf, side="right") - 1,
                                            len(doc["samples"]) - 1))]["moving"]
            ax.set_title(f"{doc['robot']['name']}: t = {tf:.2f} s, gripper {moving} moving", fontsize=9)
            canvas.draw()
            frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return frames, times


def animate_joints_file(source: str | Path, out: str | Path, tray=None, fps: float = 10.0,
                        max_frames: int = 200) -> dict[str, Any]:
    """What ``dmgplan show joints.json --out robot.gif`` does: the GIF, written atomically; a summary dict."""
    from dmgplan.io.documents import load_tray_for
    from dmgplan.viz.animate import gif_bytes

    if Path(out).suffix.lower() != ".gif":
        raise InputError(f"{out}: a joints document is animated as a .gif (or recorded as .rrd)", param="out")
    doc = read_json(source)
    if doc.get("schema") != "dmgplan.joints/1":
        raise InputError(f"{source}: not a joints document (dmgplan joints)")
    plan = doc.get("plan") or {}
    t = load_tray_for({"config": plan.get("tray_config"), "name": plan.get("tray"), "mesh_sha256": plan.get("mesh_sha256")},
                      tray)
    frames, times = render_robot_frames(doc, t, fps, max_frames)
    frame_s = float(times[1] - times[0]) if len(times) > 1 else 1.0 / fps
    data = gif_bytes(frames, frame_s)
    atomic_write(out, data)
    h, w = frames[0].shape[:2]
    return {"kind": "joints", "out": str(out), "frames": len(frames), "fps": 1.0 / frame_s, "width_px": w,
            "height_px": h, "bytes": len(data), "duration_s": float(times[-1])}


def show_robot(file, out, tray, joints, fps: float, max_frames: int, quiet: bool) -> None:
    """``dmgplan show``'s robot outputs: ``joints.json --out robot.gif`` and ``plan.json --out plan.rrd [--joints J]``.

    Summary lines go to the ``dmgplan`` logger (the CLI prints them on stderr).
    """
    import logging

    log = logging.getLogger("dmgplan")
    if Path(out).suffix.lower() == ".rrd":
        from dmgplan.viz.rerun import record_file

        info = record_file(file, out, tray, joints)
        if not quiet:
            log.info("recorded %s%s -> %s (%.0f KiB; open with: rerun %s)", file, " with its arms" if info["arms"] else "",
                     out, info["bytes"] / 1024, out)
        return
    info = animate_joints_file(file, out, tray, fps, max_frames)
    if not quiet:
        log.info("animated %s (joints) -> %s (%d frames, %.1f fps over %.2f s, %d x %d px, %.0f KiB)", file, out,
                 info["frames"], info["fps"], info["duration_s"], info["width_px"], info["height_px"], info["bytes"] / 1024)
