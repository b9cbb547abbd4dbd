"""The tray in a top view (tray frame x-y, millimetres): its outline and the tray a document names.
"""

from __future__ import annotations

import numpy as np

# ---------------------------------------------------------------------------- trays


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


def top_view(ax, title: str | None = None) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm, tray frame)")
    ax.set_ylabel("y (mm, tray frame)")
    if title:
        ax.set_title(title)
    ax.autoscale_view()
