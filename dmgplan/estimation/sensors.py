"""Where the wrist force-torque sensors sit: from sensor readings to the tray frame at the grasp point.

A sensor reports the wrench the tray exerts on its gripper in the **sensor's own axes**, its torque
taken about the **sensor origin** ``o``. The estimator (:mod:`dmgplan.estimation.com`) wants both in the
tray frame and the torque about the grasp point ``p``. With ``R`` the orientation of the sensor
frame in the tray frame and ``d = o - p`` the sensor offset (tray frame, m)::

    f      = R f_s
    tau(o) = R tau_s
    tau(p) = tau(o) + (o - p) x f = tau(o) + d x f

(the torque of a force ``f`` acting along a line through ``o``, moved to ``p``). :func:`to_grasp`
applies this to a whole :class:`dmgplan.estimation.ftlog.FtLog`; :func:`to_sensor` is its inverse (what a
sensor at that pose would read), used to write simulated bags. See docs/estimation.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from dmgplan.errors import InputError
from dmgplan.estimation.ftlog import FtLog, check_rotation


def check_offset(d, arm: int) -> np.ndarray:
    """A sensor offset ``o - p`` as a finite array (3,) (m); raises :class:`InputError` otherwise."""
    a = np.asarray(d, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"sensor offset of arm {arm}: expected 3 finite numbers (m), got {np.asarray(d).tolist()}")
    return a


def _mounts(rotations: Mapping[int, np.ndarray] | None, offsets: Mapping[int, np.ndarray] | None):
    """{arm: (R (3, 3), d (3,))} for arms 1 and 2, identity / zero where not given."""
    rotations, offsets = dict(rotations or {}), dict(offsets or {})
    for arm in list(rotations) + list(offsets):
        if arm not in (1, 2):
            raise InputError(f"sensor of arm {arm!r}: arms are 1 and 2")
    return {
        arm: (check_rotation(rotations.get(arm, np.eye(3)), f"sensor frame of arm {arm}"),
              check_offset(offsets.get(arm, np.zeros(3)), arm))
        for arm in (1, 2)
    }


def to_grasp(log: FtLog, rotations: Mapping[int, np.ndarray] | None = None,
             offsets: Mapping[int, np.ndarray] | None = None) -> FtLog:
    """Sensor readings -> tray frame, torque about the grasp point (module docstring).

    Parameters
    ----------
    log : FtLog
        ``f_i, tau_i`` as the sensors read them (sensor axes, torque about the sensor origin).
    rotations : mapping {arm: ndarray (3, 3)}, optional
        ``R_i``: sensor i's axes in tray coordinates (columns). Missing arm: identity.
    offsets : mapping {arm: ndarray (3,)}, optional
        ``d_i = o_i - p_i``: sensor origin minus grasp point, tray frame (m). Missing arm: zero.

    Returns
    -------
    FtLog
        ``f_i = R_i f_s``, ``tau_i = R_i tau_s + d_i x f_i`` (N, N m).
    """
    out = {}
    for arm, (R, d) in _mounts(rotations, offsets).items():
        f = getattr(log, f"f{arm}") @ R.T
        out[f"f{arm}"] = f
        out[f"tau{arm}"] = getattr(log, f"tau{arm}") @ R.T + np.cross(d, f)
    return replace(log, **out)


def to_sensor(log: FtLog, rotations: Mapping[int, np.ndarray] | None = None,
              offsets: Mapping[int, np.ndarray] | None = None) -> FtLog:
    """Inverse of :func:`to_grasp`: what sensors mounted at ``R_i``, ``d_i`` read.

    ``tau_s = R_i^T (tau_i - d_i x f_i)``, ``f_s = R_i^T f_i``; parameters as in :func:`to_grasp`.
    """
    out = {}
    for arm, (R, d) in _mounts(rotations, offsets).items():
        f = getattr(log, f"f{arm}")
        out[f"f{arm}"] = f @ R
        out[f"tau{arm}"] = (getattr(log, f"tau{arm}") - np.cross(d, f)) @ R
    return replace(log, **out)
