"""The DMG figure: nodes coloured by component, each node's arc of feasible gripper orientations
drawn as a small fan (wedge) of the directions of the gripper's ``x`` axis (from the contact towards
the palm, docs/dmg.md), the edges as thin lines.
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.geometry.arcs import arc_length
from dmgplan.geometry.frames import approach_direction
from dmgplan.viz.theme import COMPONENT_COLORS, new_figure, style
from dmgplan.viz.tray import draw_tray, top_view


# ---------------------------------------------------------------------------- DMG
def fan_polygons(dmg, radius: float, nodes=None, samples_per_rad: float = 6.0) -> list[np.ndarray]:
    """Nodes' arcs as wedges in the x-y plane (m): the gripper x directions each allows.

    The wedge spans the arc widened by half an angle step on each side (the sampled orientations
    stand for that much of the circle), so that an arc of a single sample is still visible.

    Parameters
    ----------
    dmg : DMG
    radius : float
        Wedge radius (m).
    nodes : array_like of int, optional
        Which nodes (default all).
    samples_per_rad : float
        Polygon vertices per radian of arc.

    Returns
    -------
    list of ndarray, shape (k, 2)
        One closed polygon (contact point first) per node.
    """
    half = 0.5 * (dmg.resolution.angle_step_rad or 0.0)
    idx = np.arange(dmg.n_nodes) if nodes is None else np.asarray(nodes, int)
    lengths = np.minimum(arc_length(dmg.arc_start[idx], dmg.arc_end[idx]) + 2 * half, 2 * math.pi)
    polys = []
    for i, length in zip(idx, lengths):
        n = max(int(math.ceil(length * samples_per_rad)), 2)
        th = dmg.arc_start[i] - half + np.linspace(0.0, length, n + 1)
        d = approach_direction(np.broadcast_to(dmg.normals[i], (len(th), 3)), th)[:, :2]
        p = dmg.positions[i, :2]
        polys.append(np.vstack([p, p + radius * d]))
    return polys


def fan_nodes(dmg, radius: float) -> np.ndarray:
    """Nodes whose fans are drawn: all nodes of one contact point per square cell of ``2 radius``.

    On a fine DMG the fans of neighbouring points would overlap; keeping the first point of each
    cell (in id order, deterministic) leaves them apart. Returns sorted node ids.
    """
    if dmg.n_nodes == 0:
        return np.zeros(0, int)
    cells = np.floor(dmg.positions[:, :2] / (2.0 * radius)).astype(np.int64)
    first_point = {}
    for i in range(dmg.n_nodes):
        first_point.setdefault(tuple(cells[i]), int(dmg.point[i]))
    keep = {v for v in first_point.values()}
    return np.array([i for i in range(dmg.n_nodes) if int(dmg.point[i]) in keep], int)


def draw_dmg(ax, dmg, *, fans: bool = True, edges: bool = True, nodes: bool = True, fan_radius: float | None = None,
             label_prefix: str = "", max_legend: int = 8) -> None:
    """Draw a DMG on a top-view axes (mm): edges, arcs as fans, nodes coloured by component.

    Parameters
    ----------
    ax : matplotlib Axes
    dmg : DMG
    fans, edges, nodes : bool
        What to draw.
    fan_radius : float, optional
        Fan radius (m); default the larger of 0.45 times the node spacing and 1/60 of the DMG's
        extent. When fans of neighbouring points would overlap, only one point's fans per cell of
        twice the radius are drawn (:func:`fan_nodes`; the legend says how many).
    label_prefix : str
        Prefix of the legend labels.
    max_legend : int
        Components listed in the legend at most (the rest as "... more").
    """
    from matplotlib.collections import LineCollection, PolyCollection

    if dmg.n_nodes == 0:
        ax.text(0.5, 0.5, "empty DMG (no node)", transform=ax.transAxes, ha="center", va="center")
        return
    comps = np.unique(dmg.component)
    color = {int(c): COMPONENT_COLORS[k % len(COMPONENT_COLORS)] for k, c in enumerate(comps)}
    node_colors = np.array([color[int(c)] for c in dmg.component])
    if edges and dmg.n_edges:
        seg = dmg.positions[dmg.edges][:, :, :2] * 1e3
        ax.add_collection(LineCollection(seg, colors="#666666", linewidths=0.3, alpha=0.5, zorder=2,
                                         label=f"{label_prefix}edges ({dmg.n_edges})"))
    if fans:
        spacing = dmg.node_spacing
        extent = float(np.ptp(dmg.positions[:, :2], axis=0).max()) if dmg.n_nodes > 1 else spacing
        r = fan_radius if fan_radius is not None else max(0.45 * spacing, extent / 60.0)
        idx = fan_nodes(dmg, r) if r > 0.5 * spacing else np.arange(dmg.n_nodes)
        polys = [p * 1e3 for p in fan_polygons(dmg, r, idx)]
        ax.add_collection(PolyCollection(polys, facecolors=node_colors[idx], edgecolors=node_colors[idx],
                                         linewidths=0.3, alpha=0.55, zorder=3))
        where = "every node" if len(idx) == dmg.n_nodes else f"{len(idx)} of {dmg.n_nodes} nodes"
        ax.fill([], [], color="#888888", alpha=0.6,
                label=f"{label_prefix}arcs as fans of gripper x (to the palm), {where}")
    if nodes:
        size = 3.0 if dmg.n_nodes > 400 else 9.0
        ax.scatter(dmg.positions[:, 0] * 1e3, dmg.positions[:, 1] * 1e3, s=size, c=node_colors, zorder=4,
                   linewidths=0)
        for k, c in enumerate(comps):
            if k == max_legend:
                ax.plot([], [], ls="none", label=f"{label_prefix}... {len(comps) - max_legend} more components")
                break
            m = dmg.component == c
            nrm = dmg.normals[m].mean(axis=0)
            nrm = nrm / max(np.linalg.norm(nrm), 1e-12)
            ax.scatter([], [], s=16, color=color[int(c)],
                       label=f"{label_prefix}component {int(c)}: {int(m.sum())} nodes, normal "
                             f"({nrm[0]:+.2f}, {nrm[1]:+.2f}, {nrm[2]:+.2f})")


def dmg_title(dmg, name: str | None = None) -> str:
    """A one-line title: tray, resolution, counts."""
    res = dmg.resolution
    step, ang = res.step_m, res.angle_step_rad
    parts = [name or dmg.meta.get("tray", {}).get("name") or "DMG"]
    if step:
        parts.append(f"{step * 1e3:g} mm" + (f" / {math.degrees(ang):g} deg" if ang else ""))
    parts.append(f"{dmg.n_nodes} nodes, {dmg.n_edges} edges, {dmg.n_components()} component(s)")
    return ": ".join(parts[:1]) + (", " if len(parts) > 1 else "") + ", ".join(parts[1:])


def dmg_figure(dmg, tray=None, title: str | None = None, size: tuple[float, float] = (7.0, 5.4)):
    """Figure of a DMG over its tray (top view, mm).

    Parameters
    ----------
    dmg : DMG
    tray : Tray, optional
        Draws the tray's footprint when given.
    title : str, optional
        Default: :func:`dmg_title`.
    size : (float, float)
        Figure size (inches).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_figure(*size)
    with style():
        if tray is not None:
            draw_tray(ax, tray)
        draw_dmg(ax, dmg)
        top_view(ax, title or dmg_title(dmg))
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    return fig
