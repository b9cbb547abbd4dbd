"""Numbered badges that never overlap: each sits near its point, joined to it by a leader line.

A plan or gait figure numbers its runs with round badges on the paths. Runs of a gait are often a
few millimetres long and cross the same nodes, so badges placed at fixed offsets cover each other.
:func:`add_badge` records a badge; when the figure is drawn (after its layout, so with the final
transforms) a :class:`BadgeLayout` places the badges in order, each at the first free spot of rings
of candidate offsets around its point (nearest ring first), and draws a thin leader line from the
badge to its point. Two badges are apart when their bounding boxes are (the squares around the
circles: in x or in y, the centres at least the sum of the radii plus :data:`GAP_PT` apart).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["GAP_PT", "RINGS_PT", "add_badge", "badges_of", "keep_clear"]

RINGS_PT = (14.0, 24.0, 34.0, 46.0, 58.0, 72.0, 88.0, 106.0)
"""Radii (points) of the rings of candidate offsets, nearest first."""

ANGLES = 16
"""Candidate directions per ring (the first points up-left, as the figures' badges used to)."""

GAP_PT = 1.5
"""Clearance (points) between two badges' circles."""


def _layout_class():
    from matplotlib.artist import Artist

    class BadgeLayout(Artist):
        """Places the badges of one axes at draw time (an invisible artist drawn before them)."""

        def __init__(self):
            super().__init__()
            self.badges = []
            self.keep_clear = []  # (data point, radius in points): markers no badge may cover
            self.set_zorder(0)

        def draw(self, renderer):  # noqa: D102 - matplotlib's
            place(self.badges, renderer, self.keep_clear)

    return BadgeLayout


def badges_of(ax) -> list:
    """The badge annotations of ``ax`` (in the order they were added)."""
    layout = getattr(ax, "_dmgplan_badges", None)
    return [] if layout is None else list(layout.badges)


def _layout(ax):
    layout = getattr(ax, "_dmgplan_badges", None)
    if layout is None:
        layout = _layout_class()()
        ax.add_artist(layout)
        ax._dmgplan_badges = layout
    return layout


def keep_clear(ax, xy, radius_pt: float = 5.0) -> None:
    """Keep the badges of ``ax`` off a marker at ``xy`` (data coordinates) of ``radius_pt`` points."""
    _layout(ax).keep_clear.append((xy, float(radius_pt)))


def add_badge(ax, xy, text: str, color: str, zorder: float = 9.0):
    """Add a round badge with ``text`` for the point ``xy`` (data coordinates) of ``ax``.

    Returns
    -------
    matplotlib.text.Annotation
        Its offset (points) is set when the figure is drawn.
    """
    layout = _layout(ax)
    ann = ax.annotate(text, xy, xytext=(-RINGS_PT[0], RINGS_PT[0] * 0.6), textcoords="offset points", fontsize=8,
                      fontweight="bold", color="white", ha="center", va="center", zorder=zorder,
                      bbox=dict(boxstyle="circle,pad=0.25", fc=color, ec="none"),
                      arrowprops=dict(arrowstyle="-", color=color, lw=0.7, shrinkA=0.0, shrinkB=1.0,
                                      alpha=0.9))
    layout.badges.append(ann)
    return ann


def _candidates() -> np.ndarray:
    """Offsets (points), ring by ring; within a ring from up-left round the circle."""
    out = []
    for r in RINGS_PT:
        for k in range(ANGLES):
            a = math.radians(150.0) - 2.0 * math.pi * k / ANGLES
            out.append((r * math.cos(a), r * math.sin(a)))
    return np.asarray(out)


def place(badges, renderer, clear=()) -> None:
    """Set each badge's offset to the first candidate whose box clears the boxes of the badges placed
    before it and the markers of ``clear`` (``(data point, radius in points)`` pairs)."""
    if not badges:
        return
    px = renderer.points_to_pixels(1.0)
    cand = _candidates()
    to_pt = badges[0].axes.transData
    placed_c = [np.asarray(to_pt.transform(xy), float) / px for xy, _ in clear]
    placed_r = [r for _, r in clear]
    for ann in badges:
        ann.update_positions(renderer)
        ann.update_bbox_position_size(renderer)  # the circle's size (before the first draw it has none)
        box = ann.get_bbox_patch().get_window_extent(renderer)
        radius = max(box.width, box.height) / 2.0 / px            # points
        anchor = np.asarray(ann.axes.transData.transform(ann.xy), float) / px  # the point, in points
        best = cand[-1]
        if placed_c:
            centres = np.asarray(placed_c)
            need = np.asarray(placed_r) + radius + GAP_PT
            for off in cand:
                if np.all(np.abs(centres - (anchor + off)).max(axis=1) >= need):  # the boxes do not meet
                    best = off
                    break
        else:
            best = cand[0]
        ann.xyann = (float(best[0]), float(best[1]))
        placed_c.append(anchor + best)
        placed_r.append(radius)
