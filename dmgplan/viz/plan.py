"""The plan figure: tray outline, the regions g1, g2, the objects (obstacles), the COM, the start and
target grasps (with the gripper's footprint), both paths numbered in execution order, penalised edges.
A gait (``dmgplan.gait/1``) is drawn the same way.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from dmgplan.core.schemas import GAIT as GAIT_SCHEMA
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.io.documents import plan_view
from dmgplan.planning.result import ResultDocument
from dmgplan.viz.badges import add_badge, keep_clear
from dmgplan.viz.theme import (
    GRIPPER_COLORS,
    PENALISED_COLOR,
    new_figure,
    style,
)
from dmgplan.viz.tray import draw_tray, top_view

# ---------------------------------------------------------------------------- plans


BADGE_FRACTIONS = (0.5, 0.25, 0.75, 0.375, 0.625)
"""Where along its path a run's number points, by how many runs of the same gripper came before."""


def gripper_footprint(tray, position, normal, angle: float, width: float = 0.0) -> list[np.ndarray]:
    """Outlines (m, x-y plane) of the gripper's boxes at a grasp, from the tray's gripper model.

    Parameters
    ----------
    tray : Tray
    position, normal : array_like, shape (3,)
        Contact point and outward normal (tray frame).
    angle : float
        Orientation (rad, docs/dmg.md).
    width : float
        Pinch width (m), for the finger-2 offset.

    Returns
    -------
    list of ndarray, shape (k, 2)
        The convex outline of each box projected on the x-y plane.
    """
    from scipy.spatial import ConvexHull

    R = gripper_rotation(np.asarray(normal, float), float(angle))
    p = np.asarray(position, float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    out = []
    for _, c, s in tray.config.gripper.boxes_at(width):
        corners = (c + signs * np.asarray(s) / 2) @ R.T + p
        xy = corners[:, :2]
        try:
            hull = ConvexHull(xy)
            out.append(xy[hull.vertices])
        except Exception:  # noqa: BLE001 - a box seen edge-on is a segment: draw its extent
            lo, hi = xy.min(axis=0), xy.max(axis=0)
            out.append(np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]]))
    return out


def _object_footprint(geom: dict[str, Any]) -> np.ndarray | None:
    if geom.get("type") != "box":
        return None
    from scipy.spatial import ConvexHull

    c, s = np.asarray(geom["center"], float), np.asarray(geom["size"], float)
    R = np.asarray(geom.get("rotation", np.eye(3)), float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    xy = ((signs * s / 2) @ R.T + c)[:, :2]
    try:
        return xy[ConvexHull(xy).vertices]
    except Exception:  # noqa: BLE001 - degenerate projection
        return None


def _ordinal(k: int) -> str:
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(k, f"{k}th")


def draw_plan(ax, plan: Mapping[str, Any], tray=None, *, footprints: bool = True, legend: bool = True,
              show_regions: bool = True, max_paths_legend: int = 6) -> None:
    """Draw a ``dmgplan.plan/1`` plan on a top-view axes (mm).

    Draws the tray (when given), the regions g1, g2, the objects, the COM, the start grasps (hollow
    circles, dashed gripper footprints) and targets (filled squares, solid footprints), both paths
    with their step number in execution order and the penalised edges.

    Parameters
    ----------
    ax : matplotlib Axes
    plan : dict
        The plan (as read from JSON).
    tray : Tray, optional
        For the outline and the gripper model.
    footprints : bool
        Draw the gripper's outline at the starts and targets (needs ``tray``).
    legend : bool
        Draw the legend below the axes.
    show_regions : bool
        Draw the regions.
    max_paths_legend : int
        Paths listed one by one in the legend at most.
    """
    plan = plan_view(plan)
    if tray is not None:
        draw_tray(ax, tray)
    if show_regions:
        _draw_regions(ax, plan)
    _draw_objects(ax, plan)
    _draw_paths(ax, plan, max_paths_legend)
    _draw_grasps(ax, plan, tray if footprints else None)
    _draw_com(ax, plan)
    if legend:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)


def _draw_regions(ax, plan: Mapping[str, Any]) -> None:
    """The grasp regions g1, g2 (dashed, tinted)."""
    from matplotlib.patches import Polygon

    for g in (1, 2):
        reg = plan.get("regions", {}).get(str(g))
        if reg:
            poly = np.asarray(reg["polygon"], float) * 1e3
            ax.add_patch(Polygon(poly, closed=True, facecolor=GRIPPER_COLORS[g], alpha=0.10,
                                 edgecolor=GRIPPER_COLORS[g], linestyle="--", linewidth=0.8, zorder=1,
                                 label=f"region g{g} (gripper {g})"))


def _draw_objects(ax, plan: Mapping[str, Any]) -> None:
    """The objects' footprints (hatched) or COMs, with their names."""
    from matplotlib.patches import Polygon

    for k, ob in enumerate(plan.get("objects", [])):
        geom = ob.get("geometry", {})
        fp = _object_footprint(geom)
        name = ob.get("name", f"object {k + 1}")
        lab = f"object {name}, {ob.get('mass_kg', 0):g} kg" if k < 4 else None
        if fp is not None:
            ax.add_patch(Polygon(fp * 1e3, closed=True, facecolor="#999999", alpha=0.45, edgecolor="#333333",
                                 hatch="//", linewidth=0.8, zorder=2, label=lab))
        com = np.asarray(ob.get("com", geom.get("center", [np.nan] * 3)), float)
        if np.all(np.isfinite(com[:2])):
            ax.plot(com[0] * 1e3, com[1] * 1e3, marker="s" if fp is None else "+", color="#333333", ms=6,
                    ls="none", zorder=6, label=lab if fp is None else None)
            ax.annotate(name, (com[0] * 1e3, com[1] * 1e3), xytext=(4, 4), textcoords="offset points", fontsize=7)


def _draw_paths(ax, plan: ResultDocument, max_paths_legend: int) -> None:
    """Both grippers' paths in execution order: line, arrow, step number, penalised edges."""
    pen_label = "penalised edge (crosses an obstacle)"
    seen: dict[int, int] = {}
    for k, path in enumerate(plan.paths, start=1):
        g = int(path["gripper"])
        P = np.asarray(path.get("positions", []), float).reshape(-1, 3) * 1e3
        if len(P) == 0:
            continue
        length = float(path.get("length_m", 0.0)) * 1e3
        lab = (f"{_ordinal(k)}: gripper {g} slides {length:.0f} mm ({len(P)} nodes)" if len(P) > 1
               else f"{_ordinal(k)}: gripper {g} stays (null path)")
        if k > max_paths_legend:
            lab = f"... {len(plan.paths) - max_paths_legend} more runs" if k == max_paths_legend + 1 else None
        ax.plot(P[:, 0], P[:, 1], "-", color=GRIPPER_COLORS[g], lw=2.0, zorder=7, label=lab)
        if len(P) > 1:
            ax.annotate("", xy=P[-1, :2], xytext=P[-2, :2], zorder=8,
                        arrowprops=dict(arrowstyle="-|>", color=GRIPPER_COLORS[g], lw=1.5, mutation_scale=12))
        seen[g] = seen.get(g, -1) + 1
        if len(P) > 2:  # a gripper's later runs anchor their badge further along (badges.py keeps them apart)
            frac = BADGE_FRACTIONS[seen[g] % len(BADGE_FRACTIONS)]
            mid = P[min(len(P) - 1, int(round(frac * (len(P) - 1)))), :2]
        elif len(P) > 1:
            mid = P[:2, :2].mean(axis=0)
        else:
            mid = P[0, :2]
        add_badge(ax, mid, str(k), GRIPPER_COLORS[g])
        nodes = list(path.get("nodes", []))
        pen = path.get("penalised_edges", [])
        for e in pen:
            try:
                a, b = nodes.index(int(e["u"])), nodes.index(int(e["v"]))
            except ValueError:
                continue
            ax.plot(P[[a, b], 0], P[[a, b], 1], "-", color=PENALISED_COLOR, lw=4.0, alpha=0.8, zorder=6.5,
                    solid_capstyle="round", label=pen_label)
            pen_label = None


def _draw_grasps(ax, plan: ResultDocument, tray=None) -> None:
    """Start grasps (hollow circles) and targets (filled squares), with the gripper's footprints
    (dashed at the start, solid at the targets) when ``tray`` is given."""
    from matplotlib.patches import Polygon

    for which, grasps, mk, fill, ls in (("start", plan.start, "o", "none", "--"), ("targets", plan.targets, "s", None, "-")):
        for g in (1, 2):
            gr = grasps.get(str(g))
            if gr is None:
                continue
            p = np.asarray(gr["position"], float)
            col = GRIPPER_COLORS[g]
            ax.plot(p[0] * 1e3, p[1] * 1e3, marker=mk, ms=7, mfc=fill or col, mec=col, mew=1.5, ls="none", zorder=10,
                    label=f"{'start' if which == 'start' else 'target'} of gripper {g} (node {gr['node']})")
            keep_clear(ax, (p[0] * 1e3, p[1] * 1e3), 5.0)
            if tray is not None:
                width = 2.0 * float(np.dot(np.asarray(gr["position"]) - np.asarray(gr.get("grasp_point", gr["position"])),
                                           np.asarray(gr["normal"])))
                for poly in gripper_footprint(tray, gr["position"], gr["normal"], gr["angle"], width):
                    ax.add_patch(Polygon(poly * 1e3, closed=True, fill=False, edgecolor=col, linestyle=ls,
                                         linewidth=0.7, alpha=0.7, zorder=5))
    t1, t2 = plan.targets.get("1"), plan.targets.get("2")
    if t1 is not None and t2 is not None:  # the balanced pair: the line the COM is balanced about
        p = np.asarray([t1["position"], t2["position"]], float) * 1e3
        ax.plot(p[:, 0], p[:, 1], "-", color="#555555", lw=0.8, alpha=0.7, zorder=9, label="targets joined")
    if tray is not None:  # legend entries of the outlines (lines, not patches)
        ax.plot([], [], "--", color="#555555", lw=0.7, label="gripper outline at the start (dashed)")
        ax.plot([], [], "-", color="#555555", lw=0.7, label="gripper outline at the target (solid)")


def _draw_com(ax, plan: Mapping[str, Any]) -> None:
    """The combined COM (a star) with its coordinates in the legend."""
    c = np.asarray(plan["com"], float)
    ax.plot(c[0] * 1e3, c[1] * 1e3, marker="*", ms=13, color="black", mec="white", mew=0.8, ls="none", zorder=11,
            label=f"COM ({c[0] * 1e3:.1f}, {c[1] * 1e3:.1f}) mm")
    keep_clear(ax, (c[0] * 1e3, c[1] * 1e3), 7.0)


def plan_title(plan: Mapping[str, Any]) -> str:
    """A two-line title: weights and the balance before/after."""
    w = plan.get("weights", {})
    b, a = plan.get("balance", {}).get("before", {}), plan.get("balance", {}).get("after", {})
    mode = w.get("mode", "?")
    what = f"gait of {len(plan_view(plan).paths)} runs, " if plan.get("schema") == GAIT_SCHEMA else ""
    weights = (f"alpha={w.get('alpha', 0):g}, beta={w.get('beta', 0):g}, gamma={w.get('gamma', 0):g}, "
               f"d_min={w.get('d_min', 0) * 1e3:g} mm")
    line1 = f"{plan.get('tray', {}).get('name', 'tray')}: {what}{mode} balancing ({weights})"
    if len(line1) > 80:
        line1 = f"{plan.get('tray', {}).get('name', 'tray')}: {what}{mode} balancing\n{weights}"
    line2 = ""
    if b and a:
        line2 = (f"|tau_e| {b['torque_error_Nm']:.3f} -> {a['torque_error_Nm']:.3f} N m, "
                 f"|f_e| {b['force_error_N']:.2f} -> {a['force_error_N']:.2f} N, "
                 f"plan duration {plan.get('trajectory', {}).get('duration_s', 0):.1f} s")
    return line1 + ("\n" + line2 if line2 else "")


def plan_figure(plan: Mapping[str, Any], tray=None, title: str | None = None, size: tuple[float, float] = (7.0, 6.0)):
    """Figure of a plan over its tray (top view, mm); see :func:`draw_plan`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plan = plan_view(plan)
    fig, ax = new_figure(*size)
    with style():
        draw_plan(ax, plan, tray)
        top_view(ax, title or plan_title(plan))
        ax.set_aspect("equal", adjustable="box")  # the axes span what is drawn, not the figure's shape
    return fig
