"""Frames: the gripper frame at a contact, and the orientation angle convention.

Gripper frame (fixed, see docs/dmg.md): origin at the contact point, ``z`` = outward surface
normal n at the contact, ``x`` = direction from the contact towards the palm (the gripper points
along ``-x`` into the object), ``y = z x x``. The orientation angle theta of a grasp is the angle
of ``x`` in the tangent plane, counter-clockwise about n from a reference tangent ``t1``:
``x = cos(theta) t1 + sin(theta) (n x t1)``. For normals along +-z, ``t1`` is the tray's +x; in
general ``t1`` is the tray's +x projected on the tangent plane (tray +y when n is along x).
"""

from __future__ import annotations

import numpy as np

from dmgplan.geometry.vectors import cross3, row_norms


def _normalize(v, axis=-1):
    n = row_norms(v, keepdims=True) if axis == -1 else np.linalg.norm(v, axis=axis, keepdims=True)
    return v / np.where(n == 0, 1.0, n)


def reference_tangent(normal):
    """Reference tangent ``t1`` for unit normals, vectorised.

    Parameters
    ----------
    normal : array_like, shape (..., 3)
        Unit surface normals (tray frame).

    Returns
    -------
    ndarray, shape (..., 3)
        Unit tangents: tray +x projected on the tangent plane, or tray +y when the normal is
        within 1e-6 of the x axis.
    """
    n = np.asarray(normal, dtype=float)
    ex = np.broadcast_to(np.array([1.0, 0.0, 0.0]), n.shape)
    ey = np.broadcast_to(np.array([0.0, 1.0, 0.0]), n.shape)
    use_y = (np.abs(n[..., 0]) > 1.0 - 1e-6)[..., None]
    a = np.where(use_y, ey, ex)
    t = a - np.sum(a * n, axis=-1, keepdims=True) * n
    return _normalize(t)


def tangent_basis(normal):
    """Tangent basis ``(t1, t2)`` with ``t2 = n x t1``; shapes (..., 3) each."""
    n = np.asarray(normal, dtype=float)
    t1 = reference_tangent(n)
    return t1, cross3(n, t1)


def approach_direction(normal, theta):
    """Gripper x axis (contact towards palm) for normals and angles, vectorised.

    Parameters
    ----------
    normal : array_like, shape (..., 3)
    theta : array_like, shape (...)
        Orientation angles in radians.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    t1, t2 = tangent_basis(normal)
    th = np.asarray(theta, dtype=float)[..., None]
    return np.cos(th) * t1 + np.sin(th) * t2


def angle_of_direction(normal, direction):
    """Orientation angle (radians, ``[0, 2 pi)``) of a direction's tangent part about ``normal``."""
    t1, t2 = tangent_basis(normal)
    d = np.asarray(direction, dtype=float)
    return np.mod(np.arctan2(np.sum(d * t2, axis=-1), np.sum(d * t1, axis=-1)), 2 * np.pi)


def gripper_rotation(normal, theta):
    """Rotation matrices of the gripper frame in the tray frame, vectorised.

    Parameters
    ----------
    normal : array_like, shape (..., 3)
        Outward unit normals at the contacts.
    theta : array_like, shape (...)
        Orientation angles (radians).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Columns are the gripper's x, y, z axes in the tray frame.
    """
    n = np.asarray(normal, dtype=float)
    x = approach_direction(n, theta)
    n = np.broadcast_to(n, x.shape)
    y = cross3(n, x)
    return np.stack([x, y, n], axis=-1)


def quaternion_from_matrix(R):
    """Unit quaternions ``(qx, qy, qz, qw)`` of rotation matrices, shape (..., 3, 3) -> (..., 4).

    The sign is fixed so that ``qw >= 0``.
    """
    from scipy.spatial.transform import Rotation

    R = np.asarray(R, dtype=float)
    q = Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat()
    q = np.where(q[:, 3:4] < 0, -q, q)
    return q.reshape(R.shape[:-2] + (4,))


def rotation_from_rpy(rpy) -> np.ndarray:
    """The rotation matrix (3, 3) of extrinsic x-y-z angles ``rpy = (r, p, y)`` (rad): ``Rz(y) Ry(p) Rx(r)``.

    The URDF convention (and scipy's ``Rotation.from_euler("xyz", ...)``), written out so that reading
    a config with a pose does not import scipy's spatial package (about 0.25 s of a command).
    """
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])
