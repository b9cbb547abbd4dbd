"""The Kalman filter of the COM estimate (WB eq. 12): constant state, white process noise, Joseph-form update, gating.

The state is ``p_com`` (3,) in the tray frame with the constant model ``d p_com / dt = 0`` plus
white process noise of rate ``Q`` (m^2/s; the paper's ``Q = 0.01 I`` is read as a rate, times the
sample interval ``dt``), observed through :mod:`dmgplan.estimation.observation` (WB eq. 13-14).
See docs/theory.md#kalman-filter.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from dmgplan.errors import InputError
from dmgplan.estimation.observation import R_FLOOR

LOG = logging.getLogger("dmgplan")


# ---------------------------------------------------------------------------- Kalman filter
def noise_matrix(value, name: str, dim: int = 3, allow_zero: bool = False) -> np.ndarray:
    """A covariance matrix from a scalar (times I), a diagonal (dim,) or a matrix (dim, dim).

    Raises :class:`InputError` unless it is finite, symmetric and positive definite
    (semi-definite when ``allow_zero``).
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = a * np.eye(dim)
    elif a.shape == (dim,):
        a = np.diag(a)
    if a.shape != (dim, dim) or not np.all(np.isfinite(a)):
        raise InputError(f"{name}: expected a number, {dim} numbers or a {dim}x{dim} matrix of finite numbers")
    if not np.allclose(a, a.T):
        raise InputError(f"{name}: a covariance matrix must be symmetric")
    lam = np.linalg.eigvalsh(a)
    if lam[0] < 0 or (not allow_zero and lam[0] <= 0):
        need = "positive semi-definite (>= 0)" if allow_zero else "positive definite (> 0)"
        raise InputError(f"{name}: must be {need}, smallest eigenvalue {lam[0]:g}")
    return a


@dataclass(frozen=True)
class FilterRun:
    """Per-sample output of :func:`kalman_filter` (d = state dimension).

    Attributes
    ----------
    means : ndarray, shape (N, d)
        State estimate after each sample.
    covs : ndarray, shape (N, d, d)
        Its covariance.
    innovation : ndarray, shape (N, 3)
        ``z_k - H_k x_{k|k-1}`` (N m).
    mahalanobis : ndarray, shape (N,)
        ``sqrt(nu^T S^-1 nu)``, S the innovation covariance.
    accepted : ndarray of bool, shape (N,)
        False where the gate rejected the sample (no update).
    """

    means: np.ndarray
    covs: np.ndarray
    innovation: np.ndarray
    mahalanobis: np.ndarray
    accepted: np.ndarray


def _inv3(M: np.ndarray) -> np.ndarray:
    """Inverse of a 3x3 matrix (adjugate over determinant)."""
    (a, b, c), (d, e, f), (g, h, i) = M.tolist()
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    return np.array((
        (A / det, (c * h - b * i) / det, (b * f - c * e) / det),
        (B / det, (a * i - c * g) / det, (c * d - a * f) / det),
        (C / det, (b * g - a * h) / det, (a * e - b * d) / det),
    ))


def kalman_filter(z, H, dt, mean0, cov0, Q, R, gate: float | None = None) -> FilterRun:
    """Kalman filter for a constant state with process noise ``Q dt`` (Joseph-form update).

    Every step predicts ``P^- = P + Q dt_k`` and updates with the gain
    ``K = P^- H^T S^-1``, ``S = H P^- H^T + R``, and the Joseph form
    ``P = (I - K H) P^- (I - K H)^T + K R K^T``, which stays symmetric positive semi-definite
    under round-off and is exact for any gain. ``H`` may be rank deficient (the COM's rank-2
    ``C`` of WB eq. 13): the component of the state that ``H`` does not see then keeps its prior
    correlations and grows with ``Q dt`` (docs/theory.md#kalman-filter).

    Parameters
    ----------
    z : ndarray, shape (N, 3)
        Observations.
    H : ndarray, shape (N, 3, d)
        Observation matrices, ``z_k = H_k x + v_k``, ``v_k ~ N(0, R)``.
    dt : ndarray, shape (N,)
        Time since the previous sample (s); ``x_k = x_{k-1} + w_k``, ``w_k ~ N(0, Q dt_k)``.
    mean0 : ndarray, shape (d,)
        Prior mean.
    cov0 : ndarray, shape (d, d)
        Prior covariance (positive definite).
    Q : ndarray, shape (d, d)
        Process noise rate (state units^2 / s).
    R : ndarray, shape (3, 3)
        Observation noise covariance (positive definite).
    gate : float, optional
        Reject a sample (skip its update) when its innovation's Mahalanobis distance exceeds
        ``gate``; None = accept all.

    Returns
    -------
    FilterRun
    """
    N, d = len(z), len(mean0)
    H = np.asarray(H, dtype=float)
    R = np.asarray(R, dtype=float)
    Qdt = np.asarray(Q, dtype=float)[None] * np.asarray(dt, dtype=float)[:, None, None]
    means, covs = np.empty((N, d)), np.empty((N, d, d))
    d2s, acc = np.empty(N), np.ones(N, dtype=bool)
    m, P = np.array(mean0, dtype=float), np.array(cov0, dtype=float)
    P = 0.5 * (P + P.T)
    eye = np.eye(d)
    gate2 = math.inf if gate is None else gate * gate
    for k in range(N):
        Pp = P + Qdt[k]
        Hk = H[k]
        S = Hk @ Pp @ Hk.T + R
        Si = _inv3(S)
        nu = z[k] - Hk @ m
        d2 = float(nu @ Si @ nu)
        if d2 > gate2:
            acc[k] = False
            P = Pp
        else:
            K = Pp @ Hk.T @ Si
            A = eye - K @ Hk
            P = A @ Pp @ A.T + K @ R @ K.T
            P = 0.5 * (P + P.T)
            m = m + K @ nu
        means[k], covs[k], d2s[k] = m, P, d2
    before = np.vstack([np.asarray(mean0, dtype=float)[None], means[:-1]])
    innov = z - np.einsum("kij,kj->ki", H, before)
    return FilterRun(means, covs, innov, np.sqrt(np.maximum(d2s, 0.0)), acc)


def auto_observation_noise(z: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Observation noise (3, 3) from the batch least-squares residuals: their covariance, robustly.

    Solves ``min sum_k |z_k - H_k x|^2`` once (vectorised), drops the samples whose residual lies
    beyond 5 robust standard deviations (``1.4826 MAD`` per component: knocks on a sensor), and
    takes the full covariance of the rest with the degrees of freedom of the fit removed
    (``n - rank``), floored at 1e-12 (N m)^2 on the diagonal.
    """
    A = np.einsum("kij,kil->jl", H, H)
    b = np.einsum("kij,ki->j", H, z)
    x = np.linalg.solve(A, b)
    r = z - H @ x
    med = np.median(r, axis=0)
    s = np.maximum(1.4826 * np.median(np.abs(r - med), axis=0), math.sqrt(R_FLOOR))
    keep = np.all(np.abs(r - med) <= 5.0 * s, axis=1)
    rk = r[keep]
    n, d = len(rk), H.shape[2]
    if n <= d + 1:
        return np.diag(np.maximum(s * s, R_FLOOR))
    R = rk.T @ rk / (n - d)
    return 0.5 * (R + R.T) + R_FLOOR * np.eye(3)
