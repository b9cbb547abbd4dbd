"""The placement heat map of ``dmgplan place``: torque error over the tray, infeasible cells hatched.

Draws a ``dmgplan.place/1`` document in a top view (mm): the torque error ``|tau_e|`` (N m) the
tray would carry with the box's centre in each grid cell, hatched where the placement is
infeasible, the tray's outline, the objects already there, both grippers' footprints, the
zero-torque line and the best placement with its footprint.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dmgplan.viz.plan import _object_footprint, gripper_footprint
from dmgplan.viz.theme import GRIPPER_COLORS, new_figure
from dmgplan.viz.tray import draw_tray, top_view


def draw_place(ax, doc: dict[str, Any], tray=None) -> Any:
    """Draw a placement document on a top-view axes (mm); returns the heat map's mappable."""
    from matplotlib.patches import Polygon, Rectangle

    g = doc["grid"]
    x = np.asarray(g["x"], float) * 1e3
    y = np.asarray(g["y"], float) * 1e3
    te = np.asarray(g["torque_error_Nm"], float)
    st = np.asarray(g["status"], int)
    h = float(g["step_m"]) * 1e3
    on = st != 1  # off the face: grey, not on the colour scale
    shown = np.where(on, te, np.nan)
    if tray is not None:
        draw_tray(ax, tray)
    mesh = ax.pcolormesh(np.r_[x - h / 2, x[-1] + h / 2], np.r_[y - h / 2, y[-1] + h / 2], shown, cmap="viridis",
                         shading="flat", zorder=1)
    from matplotlib.colors import ListedColormap

    ax.pcolormesh(np.r_[x - h / 2, x[-1] + h / 2], np.r_[y - h / 2, y[-1] + h / 2], np.where(on, np.nan, 1.0),
                  cmap=ListedColormap(["#d9d9d9"]), shading="flat", zorder=0.5)  # centres off the face: grey
    ax.add_patch(Rectangle((0, 0), 0, 0, facecolor="#d9d9d9", edgecolor="none", label="off the tray's face"))
    iy, ix = np.nonzero(on & (st != 0))
    for a, b in zip(ix, iy):
        ax.add_patch(Rectangle((x[a] - h / 2, y[b] - h / 2), h, h, fill=False, hatch="xx", edgecolor="#333333",
                               linewidth=0.0, zorder=2))
    ax.add_patch(Rectangle((0, 0), 0, 0, fill=False, hatch="xx", edgecolor="#555555", label="infeasible"))
    for ob in doc.get("objects", []):
        fp = _object_footprint(ob.get("geometry", {}))
        if fp is not None:
            ax.add_patch(Polygon(fp * 1e3, closed=True, facecolor="#999999", alpha=0.6, edgecolor="#333333", zorder=3))
    for k, gr in sorted(doc["grippers"].items()):
        col = GRIPPER_COLORS[int(k)]
        if tray is not None:
            for poly in gripper_footprint(tray, gr["position"], gr["normal"], gr["angle"], gr.get("width", 0.0)):
                ax.add_patch(Polygon(poly * 1e3, closed=True, fill=False, edgecolor=col, linewidth=1.2, zorder=4))
        p = np.asarray(gr["grasp_point"], float) * 1e3
        ax.plot(p[0], p[1], "o", color=col, ms=7, zorder=5, label=f"gripper {k} (node {gr['node']})")
    line = doc.get("zero_torque_line")
    if line:
        s = np.asarray(line["segment"], float) * 1e3
        ax.plot(s[:, 0], s[:, 1], "--", color="#d62728", lw=1.2, zorder=5, label="zero torque error")
    b = doc.get("best")
    if b:
        c = np.asarray(b["center"], float) * 1e3
        sx, sy = np.asarray(doc["object"]["size"][:2], float) * 1e3
        ax.add_patch(Rectangle((c[0] - sx / 2, c[1] - sy / 2), sx, sy, fill=False, edgecolor="#ffffff", lw=1.6, zorder=6))
        ax.plot(c[0], c[1], "*", color="#ffffff", mec="#000000", ms=13, zorder=7,
                label=f"best: |tau_e| {b['torque_error_Nm']:.4f} N m")
    return mesh


def place_figure(doc: dict[str, Any], tray=None, size: tuple[float, float] = (7.0, 5.6)):
    """Figure of a placement document: the heat map with its colour bar and a legend."""
    fig, ax = new_figure(*size)
    mesh = draw_place(ax, doc, tray)
    fig.colorbar(mesh, ax=ax, label="torque error |tau_e| (N m)", shrink=0.85)
    o = doc["object"]
    top_view(ax, f"where to place a {o['size'][0] * 1e3:.0f} x {o['size'][1] * 1e3:.0f} x {o['size'][2] * 1e3:.0f} mm, "
                 f"{o['mass_kg']:g} kg box ({doc['counts']['ok']} feasible)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=7, frameon=False)
    return fig
