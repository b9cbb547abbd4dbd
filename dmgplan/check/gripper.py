"""The gripper's boxes at a pose, re-derived for the checker from the gripper model's numbers.

The frame convention is the DMG format's (docs/dmg.md): at a contact ``p`` with outward normal
``n``, the gripper's ``z`` is ``n``, its ``x`` (from the contact towards the palm) is
``cos(theta) t1 + sin(theta) (n x t1)`` with ``t1`` the tray's +x projected on the tangent plane
(+y when ``n`` is within 1e-6 of the x axis), and ``y = z x x``. A box of the model attached to
``finger1`` keeps its centre, one on ``finger2`` is shifted by ``-opening`` along z, one on the
``palm`` by ``-opening / 2``, where ``opening = width + 2 clearance``; every box is then lifted by
the clearance, so that finger 1's pads float ``clearance`` above the contact.
"""

from __future__ import annotations

import numpy as np

_SHIFT = {"finger1": 0.0, "finger2": -1.0, "palm": -0.5}
"""Shift of a box's centre along the gripper's z, in units of the finger opening."""


def frames(normals, thetas) -> np.ndarray:
    """Gripper rotations (columns x, y, z in the tray frame), shape (N, 3, 3).

    Parameters
    ----------
    normals : array_like, shape (N, 3)
        Outward normals (normalised here).
    thetas : array_like, shape (N,)
        Orientation angles (rad).
    """
    n = np.asarray(normals, float).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    ref = np.where((np.abs(n[:, 0]) > 1.0 - 1e-6)[:, None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    t1 = ref - np.sum(ref * n, axis=1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    th = np.asarray(thetas, float).reshape(-1, 1)
    x = np.cos(th) * t1 + np.sin(th) * t2
    return np.stack([x, np.cross(n, x), n], axis=2)


class GripperBoxes:
    """A gripper model's boxes, ready to be placed at poses.

    Parameters
    ----------
    model : dmgplan.model.gripper.GripperModel
        Read for its numbers only: each box's ``attach``, ``center``, ``size`` and the clearance.
    """

    def __init__(self, model):
        self.names = [b.name for b in model.boxes]
        self.center = np.array([np.asarray(b.center, float) for b in model.boxes])  # (B, 3)
        self.half = np.array([np.asarray(b.size, float) / 2 for b in model.boxes])  # (B, 3)
        self.shift = np.array([_SHIFT[b.attach] for b in model.boxes])  # (B,)
        self.clearance = float(model.clearance)
        self.radius = float(np.max(np.linalg.norm(np.abs(self.center) + self.half, axis=1))) + 0.1

    def place(self, points, normals, widths, thetas):
        """The boxes at N poses: centres (N, B, 3), axes (N, 3, 3) shared by a pose's boxes, half
        extents (B, 3).

        Parameters
        ----------
        points, normals : array_like, shape (N, 3)
            Contacts (m) and outward normals.
        widths : array_like, shape (N,)
            Pinch widths (m).
        thetas : array_like, shape (N,)
            Orientation angles (rad).
        """
        R = frames(normals, thetas)
        opening = np.asarray(widths, float).reshape(-1, 1) + 2 * self.clearance  # (N, 1)
        local = np.broadcast_to(self.center, (len(opening),) + self.center.shape).copy()
        local[..., 2] += opening * self.shift[None, :] + self.clearance
        centres = np.einsum("nij,nbj->nbi", R, local) + np.asarray(points, float).reshape(-1, 1, 3)
        return centres, R, self.half
