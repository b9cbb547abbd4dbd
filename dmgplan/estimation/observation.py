"""The COM observation model of two wrist force-torque sensors (WB eq. 13-14).

Each sample of a :class:`dmgplan.estimation.ftlog.FtLog` gives an observation ``z = C p_com``::

    f_com = f1 + f2
    r1' = f2.n / f_com.n,   r2' = f1.n / f_com.n                         (WB eq. 14)
    z = (tau1 + tau2) / 2 - S(f_com) (r1' p2 + r2' p1),   C = -S(f_com)   (WB eq. 13)

with ``S(a) b = a x b``. ``C`` has rank 2: the component of ``p_com`` along ``f_com`` is not
observable (:class:`Observability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dmgplan.errors import InputError
from dmgplan.estimation.ftlog import FtLog

PAPER_PROCESS_NOISE = 0.01
"""Process noise of the paper (times I), here a rate in m^2/s (WB IV)."""

PAPER_OBSERVATION_NOISE = 0.1
"""Observation noise of the paper (times I), (N m)^2 per sample (WB IV)."""

DEFAULT_PRIOR_STD = 0.1
"""Prior standard deviation of each coordinate of p_com (m)."""

DEFAULT_MAX_TILT = math.radians(60.0)
"""Largest angle (rad) between f_com and the tray normal (or its opposite) that is accepted."""

DEFAULT_RANK_TOL = 1e-2
"""C is taken as rank 2 when the smallest eigenvalue of sum C^T C is below this fraction of the largest."""

AUTO = "auto"
R_FLOOR = 1e-12  # (N m)^2: lower bound of an automatic observation noise (noise-free logs)


# ---------------------------------------------------------------------------- observation model
def skew(a) -> np.ndarray:
    """Cross-product matrix ``S(a)`` with ``S(a) b = a x b``, shape (..., 3, 3) for a (..., 3)."""
    a = np.asarray(a, dtype=float)
    S = np.zeros(a.shape + (3,))
    S[..., 0, 1], S[..., 0, 2] = -a[..., 2], a[..., 1]
    S[..., 1, 0], S[..., 1, 2] = a[..., 2], -a[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -a[..., 1], a[..., 0]
    return S


def _check_load(log: FtLog, fc: np.ndarray, fn: np.ndarray, max_tilt: float) -> None:
    """Refuse samples with no load, or where f_com is too far from the tray normal (f_com.n ~ 0)."""
    mag = np.linalg.norm(fc, axis=1)
    if np.any(mag <= 1e-9):
        k = int(np.argmax(mag <= 1e-9))
        raise InputError(
            f"{log.source}: sample {k} (t = {log.t[k]:g} s): f1 + f2 = 0, no load measured; "
            "is the tray held by both grippers, and are the force columns in N?"
        )
    cos = np.abs(fn) / mag
    bad = cos < math.cos(max_tilt)
    if np.any(bad):
        k = int(np.argmax(bad))
        angle = math.degrees(math.acos(min(1.0, float(cos[k]))))
        raise InputError(
            f"{log.source}: sample {k} (t = {log.t[k]:g} s): the tray is not horizontal enough: f1 + f2 is "
            f"{angle:.1f} deg from the tray normal (limit {math.degrees(max_tilt):.1f} deg), so f_com.n is near zero "
            "and r1', r2' (WB eq. 14) cannot be computed; check the normal columns nx, ny, nz or the sensor frames, "
            "or raise the tilt limit"
        )


def observations(log: FtLog, max_tilt: float = DEFAULT_MAX_TILT) -> tuple[np.ndarray, np.ndarray]:
    """Observation vectors and matrices of every sample (WB eq. 13-14), vectorised.

    Parameters
    ----------
    log : FtLog
        Wrenches (tray on gripper, N and N m), grasp points (m), tray normals; tray frame.
    max_tilt : float
        Largest accepted angle (rad) between ``f_com`` and ``+-n``.

    Returns
    -------
    z : ndarray, shape (N, 3)
        ``(tau1 + tau2)/2 - S(f_com)(r1' p2 + r2' p1)`` (N m).
    C : ndarray, shape (N, 3, 3)
        ``-S(f_com)`` (N), so that ``z = C p_com`` for a noise-free log.

    Raises
    ------
    InputError
        A sample with no load, or whose ``f_com`` is more than ``max_tilt`` from the normal.
    """
    fc = log.f_com
    fn = np.sum(fc * log.n, axis=1)
    _check_load(log, fc, fn, max_tilt)
    r1p = np.sum(log.f2 * log.n, axis=1) / fn
    r2p = np.sum(log.f1 * log.n, axis=1) / fn
    c = r1p[:, None] * log.p2 + r2p[:, None] * log.p1
    z = 0.5 * (log.tau1 + log.tau2) - np.cross(fc, c)
    return z, -skew(fc)


@dataclass(frozen=True)
class Observability:
    """Which directions of p_com the log observes.

    Attributes
    ----------
    rank : int
        2 or 3.
    basis : ndarray, shape (3, rank)
        Orthonormal basis of the observed subspace.
    unobservable : ndarray, shape (3,) or None
        Unit direction not observed (along f_com, oriented with the tray normal), when rank 2.
    eigenvalues : ndarray, shape (3,)
        Eigenvalues of ``sum_k C_k^T C_k`` (N^2), ascending.
    """

    rank: int
    basis: np.ndarray
    unobservable: np.ndarray | None
    eigenvalues: np.ndarray


def observability(C: np.ndarray, normal: np.ndarray, rank_tol: float = DEFAULT_RANK_TOL) -> Observability:
    """Rank of the stacked observation matrices and the unobservable direction.

    Parameters
    ----------
    C : ndarray, shape (N, 3, 3)
        Observation matrices ``-S(f_com)``.
    normal : ndarray, shape (3,)
        Mean tray normal, used to orient the unobservable direction.
    rank_tol : float
        Relative eigenvalue threshold below which a direction counts as unobservable.
    """
    M = np.einsum("kji,kjl->il", C, C)
    lam, V = np.linalg.eigh(M)
    if lam[0] >= rank_tol * lam[2]:
        return Observability(3, np.eye(3), None, lam)
    u = V[:, 0] if V[:, 0] @ normal >= 0 else -V[:, 0]
    return Observability(2, V[:, 1:], u, lam)
