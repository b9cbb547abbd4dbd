"""Figures of DMGs, plans and wrench profiles (matplotlib: the ``viz`` extra).

Three figures, all top views of the tray's x-y plane (tray frame, millimetres) or plots against
time, drawn with a fixed style and written as 150 dpi PNGs with no time stamp in their metadata,
so that the same input gives the same bytes:

- :func:`dmg_figure`: the DMG's nodes coloured by component, each node's arc of feasible gripper
  orientations drawn as a small fan (wedge) of the directions of the gripper's ``x`` axis (from the
  contact towards the palm, docs/dmg.md), the edges as thin lines;
- :func:`plan_figure`: a ``dmgplan.plan/1`` plan: tray outline, the regions g1, g2, the objects
  (obstacles), the COM, the start and target grasps (with the gripper's footprint), both paths
  numbered in execution order, penalised edges;
- :func:`profile_figure`: per-arm force and torque along the plan against time, the arm limits,
  the poses that exceed them, and the balance errors ``|f_e|``, ``|tau_e|``.

:func:`show_file` reads a JSON file, tells a DMG from a plan by its ``"schema"`` key and writes the
right figure. The ``draw_*`` functions draw on a given matplotlib ``Axes`` so that figures can be
composed (docs/make_figures.py puts several side by side).

matplotlib is imported inside the functions only; without it :func:`require_matplotlib` raises
:class:`~dmgplan.errors.InputError` saying which extra to install.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .arcs import arc_length
from .errors import InputError
from .frames import approach_direction, gripper_rotation
from .jsonio import atomic_write, read_json

LOG = logging.getLogger("dmgplan")

VIZ_HINT = "pip install 'dmgplan[viz]'"
"""How to get matplotlib (named in the error when it is missing)."""

DPI = 150
"""Resolution of every PNG written by this module."""

DMG_SCHEMA = "dmgplan.dmg/1"
PLAN_SCHEMA = "dmgplan.plan/1"
GAIT_SCHEMA = "dmgplan.gait/1"

GRIPPER_COLORS = {1: "#1f77b4", 2: "#ff7f0e"}
COMPONENT_COLORS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#d62728",
                    "#1f77b4", "#ff7f0e"]
VIOLATION_COLOR = "#d62728"
LABEL_OFFSETS = [(-14, 8), (14, -10), (-14, -10), (14, 8)]
PENALISED_COLOR = "#d62728"

STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 7.5,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "savefig.bbox": "standard",
    "path.simplify": False,
    "svg.hashsalt": "dmgplan",
}
"""The fixed style (on top of matplotlib's defaults, whatever the user's matplotlibrc says)."""


# ---------------------------------------------------------------------------- matplotlib plumbing
def require_matplotlib():
    """Import matplotlib (without pyplot) or say how to install it.

    Returns
    -------
    module
        The ``matplotlib`` package.

    Raises
    ------
    InputError
        When matplotlib is not installed (the CLI prints one line and exits with code 2).
    """
    try:
        import matplotlib
        import matplotlib.figure  # noqa: F401
        import matplotlib.style  # noqa: F401
    except ImportError:
        raise InputError(f"figures need matplotlib, which is not installed: {VIZ_HINT}") from None
    return matplotlib


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Context in which figures are created and saved: matplotlib's defaults plus :data:`STYLE`."""
    mpl = require_matplotlib()
    with mpl.style.context(["default", STYLE]):
        yield


def new_figure(width: float, height: float, nrows: int = 1, ncols: int = 1, **subplot_kw):
    """A figure (not managed by pyplot) and its axes, in the fixed style.

    Parameters
    ----------
    width, height : float
        Size in inches (at :data:`DPI`, 150 pixels per inch).
    nrows, ncols : int
        Grid of axes; ``subplot_kw`` goes to :meth:`matplotlib.figure.Figure.subplots`.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : Axes or ndarray of Axes
    """
    require_matplotlib()
    from matplotlib.figure import Figure

    with style():
        fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=True, **subplot_kw)
    return fig, axes


def png_bytes(fig) -> bytes:
    """Render a figure as PNG bytes at :data:`DPI`, without a ``Software`` or time stamp entry."""
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height (pixels) of PNG bytes, from the IHDR chunk."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise InputError("not a PNG file")
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def save_png(fig, path: str | Path) -> Path:
    """Write a figure as PNG (atomically) and return the path."""
    return atomic_write(path, png_bytes(fig))


# ---------------------------------------------------------------------------- trays
def load_tray_for(meta: dict[str, Any] | None, override: str | Path | None = None):
    """The :class:`~dmgplan.tray.Tray` a DMG or plan was made for, or None.

    Parameters
    ----------
    meta : dict or None
        The document's ``tray`` block: ``config`` (path of the tray config or mesh) and ``name``
        (a bundled tray), ``units``, ``scale``; ``sha256`` / ``mesh_sha256`` to check the mesh.
    override : str or Path, optional
        A tray config, bundled name or mesh given by the user (``--tray``): used instead, and
        errors loading it are raised.

    Returns
    -------
    Tray or None
        None (with a warning on the ``dmgplan`` logger) when the document's tray cannot be found.
    """
    from .tray import Tray

    if override is not None:
        return Tray.load(override)
    meta = meta or {}
    refs = [r for r in (meta.get("config"), meta.get("name")) if r]
    for ref in refs:
        try:
            units = meta.get("units") if str(ref).lower().endswith((".stl", ".obj", ".ply", ".off")) else None
            tray = Tray.load(ref, units=units)
        except InputError:
            continue
        sha = meta.get("sha256") or meta.get("mesh_sha256")
        if sha and tray.mesh.sha256 != sha:
            LOG.warning("the tray %s found for this file has another mesh than the one it was made with "
                        "(sha256 %s, expected %s); pass --tray", ref, tray.mesh.sha256[:12], str(sha)[:12])
        return tray
    LOG.warning("cannot find the tray of this file (%s); drawing without the tray outline (pass --tray)",
                ", ".join(map(str, refs)) or "no tray recorded")
    return None


def tray_outline(tray, up=None) -> tuple[np.ndarray, np.ndarray]:
    """The tray's footprint seen from above: up-facing triangles and their boundary segments.

    Parameters
    ----------
    tray : Tray
    up : array_like, shape (3,), optional
        Which faces count as seen from above (default the tray's up, against gravity).

    Returns
    -------
    triangles : ndarray, shape (F, 3, 2)
        The x, y of the up-facing triangles (m).
    segments : ndarray, shape (S, 2, 2)
        Edges that belong to one up-facing triangle only: the outline of the top surfaces (m).
    """
    m = tray.mesh.mesh
    up = tray.up if up is None else np.asarray(up, float)
    faces = np.asarray(m.faces)[np.asarray(m.face_normals) @ up > 0.3]
    v = np.asarray(m.vertices)
    tris = v[faces][:, :, :2]
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    seg = v[uniq[counts == 1]][:, :, :2]
    return tris, seg


def draw_tray(ax, tray, label: str | None = "tray") -> None:
    """Draw the tray's footprint (grey) and outline on a top-view axes (mm)."""
    from matplotlib.collections import LineCollection, PolyCollection

    tris, seg = tray_outline(tray)
    ax.add_collection(PolyCollection(tris * 1e3, facecolors="#e6e6e6", edgecolors="#e6e6e6", linewidths=0.5, zorder=0))
    ax.add_collection(LineCollection(seg * 1e3, colors="#404040", linewidths=1.0, zorder=1, label=label))


def _top_view(ax, title: str | None = None) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm, tray frame)")
    ax.set_ylabel("y (mm, tray frame)")
    if title:
        ax.set_title(title)
    ax.autoscale_view()


# ---------------------------------------------------------------------------- DMG
def _angle_step(dmg) -> float | None:
    a = dmg.meta.get("resolution", {}).get("angle_step_rad")
    return float(a) if a else None


def _node_spacing(dmg) -> float:
    s = dmg.meta.get("resolution", {}).get("step_m")
    if s:
        return float(s)
    if dmg.n_edges:
        return float(np.median(dmg.lengths))
    return 0.01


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
    half = 0.5 * (_angle_step(dmg) or 0.0)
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
        spacing = _node_spacing(dmg)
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
    res = dmg.meta.get("resolution", {})
    step, ang = res.get("step_m"), res.get("angle_step_rad")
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
        _top_view(ax, title or dmg_title(dmg))
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    return fig


# ---------------------------------------------------------------------------- plans
def plan_view(doc: Any, source: str = "plan") -> dict[str, Any]:
    """A plan or a gait, with the keys the figures and the pose export read.

    A ``dmgplan.plan/1`` plan is returned as is. A ``dmgplan.gait/1`` gait (:mod:`dmgplan.gait`)
    gets ``targets`` (its ``reached`` grasps) and ``paths`` (its runs of slides, in execution
    order) added; everything else (``start``, ``com``, ``trajectory``, ``wrench_profile``,
    ``limit_violations``, ...) has the same form in both.

    Raises
    ------
    InputError
        Another document, or one missing ``start``, ``targets``, ``paths`` or ``com``.
    """
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if schema == GAIT_SCHEMA:
        runs = (doc.get("gait") or {}).get("runs")
        if "paths" not in doc and runs is not None:
            doc = dict(doc)
            doc["targets"] = doc.get("targets") or doc.get("reached")
            doc["paths"] = [{"gripper": r["gripper"], "nodes": r.get("nodes", []), "positions": r.get("positions", []),
                             "length_m": r.get("length_m", 0.0), "penalised_edges": r.get("penalised_edges", [])}
                            for r in runs]
            doc["order"] = doc.get("order") or (doc.get("gait") or {}).get("order")
    elif schema != PLAN_SCHEMA:
        raise InputError(f"{source}: not a plan (schema {schema!r}); expected {PLAN_SCHEMA} ('dmgplan balance') "
                         f"or {GAIT_SCHEMA} ('dmgplan gait')")
    missing = [k for k in ("start", "targets", "paths", "com") if doc.get(k) is None]
    if missing:
        raise InputError(f"{source}: malformed {schema} document, key {missing[0]!r} missing; re-run dmgplan")
    return doc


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


def draw_plan(ax, plan: dict[str, Any], tray=None, *, footprints: bool = True, legend: bool = True,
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
    from matplotlib.patches import Polygon

    plan = plan_view(plan)
    if tray is not None:
        draw_tray(ax, tray)
    if show_regions:
        for g in (1, 2):
            reg = plan.get("regions", {}).get(str(g))
            if reg:
                poly = np.asarray(reg["polygon"], float) * 1e3
                ax.add_patch(Polygon(poly, closed=True, facecolor=GRIPPER_COLORS[g], alpha=0.10,
                                     edgecolor=GRIPPER_COLORS[g], linestyle="--", linewidth=0.8, zorder=1,
                                     label=f"region g{g} (gripper {g})"))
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
    # paths, in execution order
    pen_label = "penalised edge (crosses an obstacle)"
    seen: dict[int, int] = {}
    for k, path in enumerate(plan["paths"], start=1):
        g = int(path["gripper"])
        P = np.asarray(path.get("positions", []), float).reshape(-1, 3) * 1e3
        if len(P) == 0:
            continue
        length = float(path.get("length_m", 0.0)) * 1e3
        lab = (f"{_ordinal(k)}: gripper {g} slides {length:.0f} mm ({len(P)} nodes)" if len(P) > 1
               else f"{_ordinal(k)}: gripper {g} stays (null path)")
        if k > max_paths_legend:
            lab = f"... {len(plan['paths']) - max_paths_legend} more slides" if k == max_paths_legend + 1 else None
        ax.plot(P[:, 0], P[:, 1], "-", color=GRIPPER_COLORS[g], lw=2.0, zorder=7, label=lab)
        if len(P) > 1:
            ax.annotate("", xy=P[-1, :2], xytext=P[-2, :2], zorder=8,
                        arrowprops=dict(arrowstyle="-|>", color=GRIPPER_COLORS[g], lw=1.5, mutation_scale=12))
            mid = P[len(P) // 2, :2] if len(P) > 2 else P[:2, :2].mean(axis=0)
        else:
            mid = P[0, :2]
        seen[g] = seen.get(g, -1) + 1
        ax.annotate(str(k), mid, xytext=LABEL_OFFSETS[seen[g] % len(LABEL_OFFSETS)], textcoords="offset points", fontsize=8, fontweight="bold",
                    color="white", ha="center", va="center", zorder=9,
                    bbox=dict(boxstyle="circle,pad=0.25", fc=GRIPPER_COLORS[g], ec="none"))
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
    # grasps
    for which, mk, fill, ls in (("start", "o", "none", "--"), ("targets", "s", None, "-")):
        for g in (1, 2):
            gr = plan[which].get(str(g))
            if gr is None:
                continue
            p = np.asarray(gr["position"], float)
            col = GRIPPER_COLORS[g]
            ax.plot(p[0] * 1e3, p[1] * 1e3, marker=mk, ms=7, mfc=fill or col, mec=col, mew=1.5, ls="none", zorder=10,
                    label=f"{'start' if which == 'start' else 'target'} of gripper {g} (node {gr['node']})")
            if footprints and tray is not None:
                width = 2.0 * float(np.dot(np.asarray(gr["position"]) - np.asarray(gr.get("grasp_point", gr["position"])),
                                           np.asarray(gr["normal"])))
                for poly in gripper_footprint(tray, gr["position"], gr["normal"], gr["angle"], width):
                    ax.add_patch(Polygon(poly * 1e3, closed=True, fill=False, edgecolor=col, linestyle=ls,
                                         linewidth=0.7, alpha=0.7, zorder=5))
    c = np.asarray(plan["com"], float)
    ax.plot(c[0] * 1e3, c[1] * 1e3, marker="*", ms=13, color="black", mec="white", mew=0.8, ls="none", zorder=11,
            label=f"COM ({c[0] * 1e3:.1f}, {c[1] * 1e3:.1f}) mm")
    if legend:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)


def plan_title(plan: dict[str, Any]) -> str:
    """A two-line title: weights and the balance before/after."""
    w = plan.get("weights", {})
    b, a = plan.get("balance", {}).get("before", {}), plan.get("balance", {}).get("after", {})
    mode = w.get("mode", "?")
    what = (f"gait of {len(plan['paths'])} runs, " if plan.get("schema") == GAIT_SCHEMA and "paths" in plan else "")
    weights = (f"alpha={w.get('alpha', 0):g}, beta={w.get('beta', 0):g}, gamma={w.get('gamma', 0):g}, "
               f"d_min={w.get('d_min', 0) * 1e3:g} mm")
    line1 = f"{plan.get('tray', {}).get('name', 'tray')}: {what}{mode} balancing ({weights})"
    if len(line1) > 80:
        line1 = f"{plan.get('tray', {}).get('name', 'tray')}: {what}{mode} balancing\n{weights}"
    line2 = ""
    if b and a:
        line2 = (f"|tau_e| {b['torque_error_Nm']:.3f} -> {a['torque_error_Nm']:.3f} N m, "
                 f"|f_e| {b['force_error_N']:.2f} -> {a['force_error_N']:.2f} N, "
                 f"{plan.get('trajectory', {}).get('duration_s', 0):.1f} s")
    return line1 + ("\n" + line2 if line2 else "")


def plan_figure(plan: dict[str, Any], tray=None, title: str | None = None, size: tuple[float, float] = (7.0, 6.0)):
    """Figure of a plan over its tray (top view, mm); see :func:`draw_plan`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plan = plan_view(plan)
    fig, ax = new_figure(*size)
    with style():
        draw_plan(ax, plan, tray)
        _top_view(ax, title or plan_title(plan))
    return fig


# ---------------------------------------------------------------------------- wrench profile
def _moving_spans(t: np.ndarray, moving: np.ndarray) -> list[tuple[int, float, float]]:
    """(gripper, t0, t1) intervals during which each gripper moves (sample i moves from t[i-1] to t[i])."""
    spans: list[tuple[int, float, float]] = []
    for i in range(1, len(t)):
        g = int(moving[i])
        if spans and spans[-1][0] == g and spans[-1][2] == t[i - 1]:
            spans[-1] = (g, spans[-1][1], float(t[i]))
        else:
            spans.append((g, float(t[i - 1]), float(t[i])))
    return spans


def draw_profile(axes: Sequence, plan: dict[str, Any]) -> None:
    """Draw a plan's wrench profile on two axes against time: forces, torques.

    The top axes show each arm's force ``|f1|``, ``|f2|`` (N), the force error ``|f_e|`` and the
    payload limit; the bottom one the torque each arm carries (N m; under rigid grasps both carry
    ``tau = r_a x f_com``, WB eq. 6, which is also the torque error ``|tau_e|``) and its limit.
    Poses over a limit are marked with red crosses; the background says which gripper slides.

    Parameters
    ----------
    axes : sequence of 2 matplotlib Axes
    plan : dict
        A ``dmgplan.plan/1`` plan with ``wrench_profile``.
    """
    plan = plan_view(plan)
    wp = plan.get("wrench_profile")
    if not wp:
        raise InputError("the plan has no 'wrench_profile'; re-run 'dmgplan balance'")
    t = np.asarray(wp["t"], float)
    force = np.asarray(wp["force_N"], float).reshape(-1, 2)
    torque = np.asarray(wp["torque_Nm"], float).reshape(-1)
    fe = np.asarray(wp.get("force_error_N", np.full(len(t), np.nan)), float)
    lim = wp.get("limits", {})
    samples = plan.get("trajectory", {}).get("samples", [])
    moving = np.array([s["gripper"] for s in samples], int) if len(samples) == len(t) else np.zeros(len(t), int)
    ax_f, ax_t = axes
    for ax in axes:
        for g, t0, t1 in _moving_spans(t, moving):
            if g in GRIPPER_COLORS:
                ax.axvspan(t0, t1, color=GRIPPER_COLORS[g], alpha=0.08, lw=0, zorder=0)
    for a in (0, 1):
        ax_f.plot(t, force[:, a], "-", color=GRIPPER_COLORS[a + 1], lw=1.6, label=f"arm {a + 1}: |f{a + 1}|")
    ax_f.plot(t, fe, ":", color="#2ca02c", lw=1.4, label="force error |f_e| = |f2 - f1|")
    if "force_N" in lim:
        ax_f.axhline(lim["force_N"], color=VIOLATION_COLOR, ls="--", lw=1.0, label=f"payload limit {lim['force_N']:.2f} N")
    ax_t.plot(t, torque, "-", color="#444444", lw=1.6, label="arms 1 and 2: |tau1| = |tau2| = |tau_e| (WB eq. 6)")
    if "torque_Nm" in lim:
        ax_t.axhline(lim["torque_Nm"], color=VIOLATION_COLOR, ls="--", lw=1.0,
                     label=f"torque limit {lim['torque_Nm']:.2f} N m")
    viol = plan.get("limit_violations", [])
    if viol:
        idx = np.array([int(v["index"]) for v in viol if 0 <= int(v["index"]) < len(t)], int)
        fidx = [(i, a) for i in idx for a in (0, 1) if "force_N" in lim and force[i, a] > lim["force_N"]]
        if fidx:
            ii, aa = np.array(fidx).T
            ax_f.plot(t[ii], force[ii, aa], "x", color=VIOLATION_COLOR, ms=5, mew=1.2, zorder=5,
                      label=f"over the limit ({len(set(ii.tolist()))} poses)")
        tidx = [i for i in idx if "torque_Nm" in lim and torque[i] > lim["torque_Nm"]]
        if tidx:
            ax_t.plot(t[tidx], torque[tidx], "x", color=VIOLATION_COLOR, ms=5, mew=1.2, zorder=5,
                      label=f"over the limit ({len(tidx)} poses)")
    ax_f.set_ylabel("force per arm (N)")
    ax_t.set_ylabel("torque per arm (N m)")
    ax_t.set_xlabel("t (s)")
    for ax, top in ((ax_f, max(float(np.nanmax(force)) if force.size else 0, lim.get("force_N", 0))),
                    (ax_t, max(float(np.nanmax(torque)) if torque.size else 0, lim.get("torque_Nm", 0)))):
        ax.set_ylim(0, 1.15 * top if top > 0 else 1.0)
        if len(t) > 1 and t[-1] > t[0]:
            ax.set_xlim(float(t[0]), float(t[-1]))
    for g in (1, 2):
        if np.any(moving[1:] == g):
            ax_f.fill([], [], color=GRIPPER_COLORS[g], alpha=0.2, lw=0, label=f"gripper {g} sliding")
    ax_f.legend(loc="lower left", ncol=2)
    ax_t.legend(loc="best")


def profile_figure(plan: dict[str, Any], title: str | None = None, size: tuple[float, float] = (7.0, 5.6)):
    """Figure of a plan's wrench profile (see :func:`draw_profile`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plan = plan_view(plan)
    fig, axes = new_figure(*size, nrows=2, sharex=True)
    with style():
        draw_profile(axes, plan)
        axes[0].set_title(title or profile_title(plan))
    return fig


def profile_title(plan: dict[str, Any]) -> str:
    """One line: peaks and the number of poses over a limit."""
    pk = plan.get("wrench_profile", {}).get("peak", {})
    n_v = len(plan.get("limit_violations", []))
    return (f"wrench profile: peak force {max(pk.get('force_N', [0])):.2f} N, peak torque "
            f"{pk.get('torque_Nm', 0):.3f} N m, " + (f"{n_v} poses over a limit" if n_v else "within the limits"))


# ---------------------------------------------------------------------------- files
def file_kind(doc: Any, source: str = "file") -> str:
    """``"dmg"``, ``"plan"`` or ``"gait"`` from a JSON document's ``"schema"`` key.

    Raises :class:`InputError` for any other document.
    """
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if schema == DMG_SCHEMA:
        return "dmg"
    if schema == PLAN_SCHEMA:
        return "plan"
    if schema == GAIT_SCHEMA:
        return "gait"
    raise InputError(f"{source}: cannot use a document of schema {schema!r}; expected a DMG ({DMG_SCHEMA}, "
                     f"'dmgplan build'), a plan ({PLAN_SCHEMA}, 'dmgplan balance') or a gait ({GAIT_SCHEMA})")


def show_file(source: str | Path, out: str | Path, *, profile: bool = False, tray: str | Path | None = None) -> dict[str, Any]:
    """Draw a DMG or plan JSON file as a PNG: what ``dmgplan show`` does.

    Parameters
    ----------
    source : str or Path
        A DMG (``dmgplan.dmg/1``) or plan (``dmgplan.plan/1``) JSON file.
    out : str or Path
        PNG to write (atomically).
    profile : bool
        For a plan: draw the wrench profile instead of the top view.
    tray : str or Path, optional
        Tray config, bundled name or mesh to draw (default: the one the file records).

    Returns
    -------
    dict
        ``kind`` (``dmg``, ``plan`` or ``profile``), ``out``, ``width_px``, ``height_px``, ``bytes``.
    """
    require_matplotlib()
    if Path(out).suffix.lower() != ".png":
        raise InputError(f"--out {out}: figures are written as PNG; give a file name ending in .png")
    doc = read_json(source)
    kind = file_kind(doc, str(source))
    if kind == "dmg":
        if profile:
            raise InputError("--profile draws a plan's wrench profile; this file is a DMG")
        from .dmg import DMG

        dmg = DMG.from_dict(doc, source=str(source))
        fig = dmg_figure(dmg, load_tray_for(doc.get("tray"), tray))
    elif profile:
        kind = "profile"
        fig = profile_figure(plan_view(doc, str(source)))
    else:
        fig = plan_figure(plan_view(doc, str(source)), load_tray_for(doc.get("tray"), tray))
    data = png_bytes(fig)
    atomic_write(out, data)
    w, h = png_size(data)
    return {"kind": kind, "out": str(out), "width_px": w, "height_px": h, "bytes": len(data)}
