"""Figures of DMGs, plans, gaits and wrench profiles (matplotlib: the ``viz`` extra).

All are top views of the tray's x-y plane (tray frame, millimetres) or plots against time, drawn
with a fixed style (:mod:`~dmgplan.viz.theme`) and written as 150 dpi PNGs with no time stamp in
their metadata, so that the same input gives the same bytes:

- :func:`dmg_figure` (:mod:`~dmgplan.viz.dmg`): nodes by component, arcs as fans, edges;
- :func:`plan_figure` (:mod:`~dmgplan.viz.plan`): regions, objects, COM, grasps, ordered paths;
- :func:`profile_figure` (:mod:`~dmgplan.viz.profile`): per-arm force and torque against time;
- :func:`show_file` (:mod:`~dmgplan.viz.show`): any of these from a JSON file (``dmgplan show``);
- :func:`~dmgplan.viz.animate.animate_file` (:mod:`~dmgplan.viz.animate`): a plan or gait as a GIF
  or MP4, frame by frame from its own trajectory (``dmgplan show PLAN --out plan.gif``).

The ``draw_*`` functions draw on a given matplotlib ``Axes`` so that figures can be composed
(docs/make_figures.py puts several side by side). Importing this package does not import
matplotlib; drawing does.
"""

from dmgplan.io.documents import file_kind, load_tray_for, plan_view
from dmgplan.viz.dmg import dmg_figure, dmg_title, draw_dmg, fan_nodes, fan_polygons
from dmgplan.viz.plan import draw_plan, gripper_footprint, plan_figure, plan_title
from dmgplan.viz.profile import draw_profile, profile_figure, profile_title
from dmgplan.viz.show import show_file
from dmgplan.viz.theme import (
    COMPONENT_COLORS,
    DPI,
    GRIPPER_COLORS,
    STYLE,
    VIZ_HINT,
    new_figure,
    png_bytes,
    png_size,
    require_matplotlib,
    save_png,
    style,
)
from dmgplan.viz.tray import draw_tray, top_view, tray_outline

__all__ = [
    "COMPONENT_COLORS", "DPI", "GRIPPER_COLORS", "STYLE", "VIZ_HINT", "dmg_figure", "dmg_title", "draw_dmg",
    "draw_plan", "draw_profile", "draw_tray", "fan_nodes", "fan_polygons", "file_kind", "gripper_footprint",
    "load_tray_for", "new_figure", "plan_figure", "plan_title", "plan_view", "png_bytes", "png_size",
    "profile_figure", "profile_title", "require_matplotlib", "save_png", "show_file", "style", "top_view",
    "tray_outline",
]
