"""Planar regions of the tray's x-y plane: rectangles and simple polygons, with signed distances.

A gripper's allowed region ``g_i`` of WB Problem 1 (eq. 10, the constraints ``g_i(p_i) <= 0``) is a
:class:`Region`: :meth:`Region.signed_distance` is negative inside, which is the constraint
function SLSQP gets, and :meth:`Region.contains` is the test the grid solver uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.errors import ConfigError


@dataclass(frozen=True)
class Region:
    """A grasp region ``g_i``: a polygon in the tray's x-y plane (m), used as ``g_i(p) <= 0``.

    Attributes
    ----------
    polygon : ndarray, shape (M, 3)... (M, 2)
        Vertices counter-clockwise (made so on load), metres, tray frame.
    """

    polygon: np.ndarray

    @classmethod
    def rectangle(cls, xmin: float, ymin: float, xmax: float, ymax: float) -> Region:
        """Axis-aligned rectangle ``[xmin, xmax] x [ymin, ymax]`` (m)."""
        if not (xmax > xmin and ymax > ymin):
            raise ConfigError(f"rectangle region needs xmin < xmax and ymin < ymax, got {[xmin, ymin, xmax, ymax]}")
        return cls(np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=float))

    @classmethod
    def from_polygon(cls, pts) -> Region:
        """Polygon region from vertices (m); orientation is made counter-clockwise."""
        p = np.asarray(pts, dtype=float).reshape(-1, 2)
        area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        if abs(area) < 1e-12:
            raise ConfigError("polygon region has zero area")
        return cls(p if area > 0 else p[::-1].copy())

    @property
    def is_rectangle(self) -> bool:
        """True when the polygon is an axis-aligned rectangle (4 corners on 2 distinct x and 2 y)."""
        p = np.round(self.polygon, 12)
        return len(p) == 4 and len(np.unique(p[:, 0])) == 2 and len(np.unique(p[:, 1])) == 2

    @property
    def bounds(self) -> np.ndarray:
        """``[xmin, ymin, xmax, ymax]`` (m)."""
        return np.concatenate([self.polygon.min(axis=0), self.polygon.max(axis=0)])

    def signed_distance(self, xy) -> np.ndarray:
        """``g(p)``: signed distance (m) from points to the polygon, negative inside; vectorised.

        Parameters
        ----------
        xy : array_like, shape (..., 2) or (..., 3)
            Points; only x, y are used.
        """
        q = np.asarray(xy, dtype=float)[..., :2]
        a = self.polygon
        b = np.roll(a, -1, axis=0)
        ab = b - a
        t = np.clip(np.einsum("...kj,kj->...k", q[..., None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
        proj = a + t[..., None] * ab
        d = np.linalg.norm(q[..., None, :] - proj, axis=-1).min(axis=-1)
        return np.where(self.contains(q), -d, d)

    def contains(self, xy) -> np.ndarray:
        """Whether points (x, y) lie inside or on the polygon, vectorised (even-odd rule)."""
        q = np.asarray(xy, dtype=float)[..., :2]
        x, y = q[..., 0:1], q[..., 1:2]
        a = self.polygon
        b = np.roll(a, -1, axis=0)
        cond = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        inside = np.sum(cond & (x < xc), axis=-1) % 2 == 1
        # points on the boundary count as inside
        ab = b - a
        t = np.clip(np.einsum("...kj,kj->...k", q[..., None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
        on = (np.linalg.norm(q[..., None, :] - (a + t[..., None] * ab), axis=-1) < 1e-9).any(axis=-1)
        return inside | on

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``{"polygon": [[x, y], ...]}`` (m)."""
        return {"polygon": self.polygon.tolist()}
