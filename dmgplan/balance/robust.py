"""Targets robust to COM uncertainty: the expected cost of Problem 1 and the torque error's spread.

With the COM uncertain, ``p_com ~ N(mu, Sigma)`` (for example the Kalman filter's estimate and its
covariance), both error terms of WB eq. 9 are affine in ``p_com`` for fixed grasp points, so their
moments have closed forms (docs/theory.md#expected-cost-com-uncertainty):

- force term: ``E(r1' - r2')^2 = (r1'(mu) - r2'(mu))^2 + 4 p_r^T Sigma p_r / |p_r|^4``;
- torque term: ``tau_e = r_a x f_com = tau_e(mu) + A (p_com - mu)`` with ``A = -S(f_com) P_perp``,
  so ``E|tau_e|^2 = |tau_e(mu)|^2 + trace(A Sigma A^T)``; per unit load this is
  ``|r_a(mu) x f_hat|^2 + trace(P_perp Sigma P_perp) - f_hat^T P_perp Sigma P_perp f_hat``, which in the
  paper's setting (gravity along the normal, Sigma in the tray plane) is
  ``|r_a(mu)|^2 + trace(P_perp Sigma P_perp)``.

:func:`robust_pair_cost_matrix` adds the two variance terms to :func:`dmgplan.balance.cost.pair_cost_matrix`
(the cost at the mean), so the grid solver stays exact over node pairs. :func:`pair_moments` gives,
per pair, the rms torque error and a 95 % bound of ``|tau_e|``: exact (a folded normal) when the
random part of ``tau_e`` has one direction -- always so when gravity is along the tray normal and
the grasp points lie in a plane normal to it -- and otherwise a conservative upper bound.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from dmgplan.balance.cost import pair_chunks, pair_cost_matrix
from dmgplan.balance.weights import BalanceWeights
from dmgplan.errors import InputError
from dmgplan.mechanics.wrench import pair_geometry

DEFAULT_LEVEL = 0.95
"""Probability of the reported error bounds."""

_RANK_TOL = 1e-9
"""Relative size of the second eigenvalue below which the torque's random part counts as one-dimensional."""


def as_covariance(cov) -> np.ndarray:
    """A COM covariance as a symmetric positive semi-definite (3, 3) matrix (m^2, tray frame).

    Parameters
    ----------
    cov : array_like
        ``(sxx, sxy, syy)`` or a (2, 2) matrix in the tray's x-y plane (the z rows are then 0), or a
        (3, 3) matrix.

    Raises
    ------
    InputError
        Wrong shape, non-finite, asymmetric or not positive semi-definite.
    """
    c = np.asarray(cov, dtype=float)
    if c.shape == (3,):
        c = np.array([[c[0], c[1]], [c[1], c[2]]])
    if c.shape == (2, 2):
        c3 = np.zeros((3, 3))
        c3[:2, :2] = c
        c = c3
    if c.shape != (3, 3):
        raise InputError(f"a COM covariance is (sxx, sxy, syy), a 2x2 or a 3x3 matrix (m^2), got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise InputError("the COM covariance must be finite")
    scale = max(float(np.abs(c).max()), 1e-300)
    if np.abs(c - c.T).max() > 1e-9 * scale:
        raise InputError("the COM covariance must be symmetric")
    c = 0.5 * (c + c.T)
    if np.linalg.eigvalsh(c).min() < -1e-9 * scale:
        raise InputError(f"the COM covariance must be positive semi-definite (sxx syy >= sxy^2), got {np.round(c, 9).tolist()}")
    return c


def folded_normal_quantile(m, s, level: float = DEFAULT_LEVEL) -> np.ndarray:
    """Quantile of ``|X|``, ``X ~ N(m, s^2)``: the ``t >= 0`` with ``P(|X| <= t) = level``.

    Vectorised bisection on ``Phi((t - m)/s) - Phi((-t - m)/s)`` (increasing in ``t``), to about
    1e-12 relative. ``s = 0`` gives ``|m|``.

    Parameters
    ----------
    m, s : array_like, shape (...)
        Mean and standard deviation (s >= 0), any unit.
    level : float
        In (0, 1).

    Returns
    -------
    ndarray, shape (...)
    """
    m = np.abs(np.asarray(m, dtype=float))
    s = np.asarray(s, dtype=float)
    m, s = np.broadcast_arrays(m, s)
    pos = s > 0
    if not pos.any():  # no spread (a COM known exactly): the quantile is |m|, as below
        return m.copy()
    from scipy.special import ndtr

    lo = np.zeros(m.shape)
    hi = m + 10.0 * s + 1e-300
    ss = np.where(pos, s, 1.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p = ndtr((mid - m) / ss) - ndtr((-mid - m) / ss)
        below = p < level
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return np.where(pos, 0.5 * (lo + hi), m)


class PairMoments(NamedTuple):
    """Spread of the balance errors of grasp pairs under ``p_com ~ N(mu, Sigma)``; each shape (n1, n2).

    Attributes
    ----------
    torque_rms : ndarray
        ``sqrt(E|tau_e|^2)`` (N m), WB eq. 9.
    torque_bound : ndarray
        ``q`` with ``P(|tau_e| <= q) >= level`` (N m); equal to the quantile where ``exact``.
    exact : ndarray of bool
        The bound is the exact quantile (the torque's random part is one-dimensional).
    torque_var : ndarray
        ``trace(A Sigma A^T) = E|tau_e|^2 - |tau_e(mu)|^2`` (N^2 m^2).
    force_rms : ndarray
        ``sqrt(E|f_e|^2)`` (N).
    force_bound : ndarray
        Exact ``level`` quantile of ``|f_e|`` (N), a folded normal.
    force_var : ndarray
        ``Var(r1' - r2') = 4 p_r^T Sigma p_r / |p_r|^4`` (dimensionless).
    """

    torque_rms: np.ndarray
    torque_bound: np.ndarray
    exact: np.ndarray
    torque_var: np.ndarray
    force_rms: np.ndarray
    force_bound: np.ndarray
    force_var: np.ndarray


def _plane_basis(f_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``u, v`` with ``(u, v, f_hat)`` orthonormal."""
    a = np.eye(3)[int(np.argmin(np.abs(f_hat)))]
    u = np.cross(f_hat, a)
    u /= np.linalg.norm(u)
    return u, np.cross(f_hat, u)


def _outer(P1, P2, x) -> np.ndarray:
    """``(p2 - p1) . x`` for all pairs, shape (n1, n2)."""
    return (P2 @ x)[None, :] - (P1 @ x)[:, None]


def pair_moments(P1, P2, mean, cov, f_com, level: float = DEFAULT_LEVEL, bounds: bool = True) -> PairMoments:
    """Moments and ``level`` bounds of ``|tau_e|`` and ``|f_e|`` of all pairs (P1[i], P2[j]) (WB eq. 9).

    ``tau_e`` lies in the plane normal to ``f_com``; in a basis ``(u, v)`` of it,
    ``tau_u = r_a . (f_com x u)`` and its random part is ``-delta . P_perp (u x f_com)`` with
    ``delta = p_com - mu`` (from ``u . (f x x) = x . (u x f)``), so its 2 x 2 covariance is built
    from ``g_a = P_perp a``, ``g_a^T Sigma g_b`` expanded in ``p_r`` (outer differences, no (n1, n2, 3)
    temporaries).

    Parameters
    ----------
    P1 : array_like, shape (n1, 3)
    P2 : array_like, shape (n2, 3)
        Grasp points (m).
    mean : array_like, shape (3,)
        COM mean (m).
    cov : array_like
        COM covariance, any form :func:`as_covariance` takes (m^2).
    f_com : array_like, shape (3,)
        Force at the COM (N).
    level : float
        Probability of the bounds.
    bounds : bool
        Compute the bounds (False: NaN, for the cost, which needs the variances only).
    """
    P1, P2 = np.asarray(P1, float), np.asarray(P2, float)
    mu = np.asarray(mean, float).reshape(3)
    S = as_covariance(cov)
    f = np.asarray(f_com, float).reshape(3)
    W = float(np.linalg.norm(f))
    if not W > 0:
        raise InputError("f_com must be non-zero")
    g = pair_geometry(P1, P2, mu)
    n = g.pr2
    # coinciding grasp points (overlapping regions) give |p_r| = 0: their moments are inf, set below
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        prSpr = np.einsum("ij,jk,ik->i", P2, S, P2)[None, :] + np.einsum("ij,jk,ik->i", P1, S, P1)[:, None] \
            - 2.0 * (P1 @ S @ P2.T)
        force_var = 4.0 * prSpr / (n * n)
        u, v = _plane_basis(f / W)
        mean_t, G = [], []
        for e in (u, v):
            c = np.cross(f, e)
            # r_a . c = (mu - p1) . c - r1' (p_r . c)
            mean_t.append(((mu @ c) - (P1 @ c))[:, None] - g.r1p * _outer(P1, P2, c))
            a = np.cross(e, f)
            G.append((a, _outer(P1, P2, a), _outer(P1, P2, S @ a)))
        C = {}
        for (i, (a, pa, pSa)), (j, (b, pb, pSb)) in (((0, G[0]), (0, G[0])), ((0, G[0]), (1, G[1])), ((1, G[1]), (1, G[1]))):
            C[i, j] = float(a @ S @ b) - (pb * pSa + pa * pSb) / n + pa * pb * prSpr / (n * n)
        cuu, cuv, cvv = C[0, 0], C[0, 1], C[1, 1]
        tr = np.maximum(cuu + cvv, 0.0)
        mu2 = mean_t[0] ** 2 + mean_t[1] ** 2
        torque_rms = np.sqrt(mu2 + tr)
        fm = 2.0 * g.r1p - 1.0
        force_rms = W * np.sqrt(fm * fm + force_var)
        if bounds:
            torque_bound, exact = _torque_bound(mean_t, cuu, cuv, cvv, level)
            force_bound = W * folded_normal_quantile(np.nan_to_num(fm), np.sqrt(np.maximum(np.nan_to_num(force_var), 0.0)),
                                                     level)
        else:
            torque_bound = force_bound = np.full(n.shape, np.nan)
            exact = np.zeros(n.shape, bool)
    bad = ~(n > 0)
    for a in (torque_rms, torque_bound, force_rms, force_bound):
        a[bad] = np.inf
    return PairMoments(torque_rms, torque_bound, exact, tr, force_rms, force_bound, force_var)


def _torque_bound(mean_t, cuu, cuv, cvv, level: float) -> tuple[np.ndarray, np.ndarray]:
    """``level`` bound of ``|tau_e|`` from its mean (u, v) and 2 x 2 covariance, and whether it is exact.

    One-dimensional spread (second eigenvalue below :data:`_RANK_TOL` of the first): the exact
    quantile, ``sqrt(t^2 + m_perp^2)`` with ``t`` the folded-normal quantile along the spread.
    Otherwise ``|m| + sqrt(lambda_1 chi2_2(level))`` with ``chi2_2(level) = -2 ln(1 - level)``, an
    upper bound (``|w|^2 <= lambda_1 chi2_2`` with probability ``level``, triangle inequality).
    """
    tr = np.maximum(cuu + cvv, 0.0)
    mu2 = mean_t[0] ** 2 + mean_t[1] ** 2
    half = 0.5 * (cuu - cvv)
    rad = np.sqrt(half * half + cuv * cuv)
    lam1 = np.maximum(0.5 * tr + rad, 0.0)
    lam2 = np.maximum(0.5 * tr - rad, 0.0)
    exact = lam2 <= _RANK_TOL * lam1 + 1e-300
    ang = 0.5 * np.arctan2(2.0 * cuv, cuu - cvv)  # principal direction (cos, sin) of the covariance
    m1 = mean_t[0] * np.cos(ang) + mean_t[1] * np.sin(ang)
    mperp2 = np.maximum(mu2 - m1 * m1, 0.0)
    q1 = folded_normal_quantile(np.nan_to_num(m1), np.sqrt(np.nan_to_num(lam1)), level)
    conservative = np.sqrt(mu2) + np.sqrt(lam1 * -2.0 * math.log1p(-level))
    return np.where(exact, np.sqrt(q1 * q1 + mperp2), conservative), exact


def robust_pair_cost_matrix(P1, P2, mean, cov, f_com, weights: BalanceWeights) -> np.ndarray:
    """Expected cost ``J_E`` of all pairs under ``p_com ~ N(mean, cov)``, shape (n1, n2).

    ``J_E = J(mean) + alpha 4 p_r^T Sigma p_r / |p_r|^4 + beta trace(A Sigma A^T) / |f_com|^2``
    (docs/theory.md#expected-cost-com-uncertainty): :func:`pair_cost_matrix` at the mean plus the
    variances of ``r1' - r2'`` and of the torque error per unit load, ``r_a x f_hat``. The penalty
    does not depend on the COM. A pair with ``p1 == p2`` costs ``inf``.
    """
    P1, P2 = np.asarray(P1, float), np.asarray(P2, float)
    J = pair_cost_matrix(P1, P2, np.asarray(mean, float), weights, f_com)
    if not (weights.alpha or weights.beta):
        return J
    m = pair_moments(P1, P2, mean, cov, f_com, bounds=False)
    W2 = float(np.dot(f_com, f_com))
    with np.errstate(invalid="ignore"):
        J = J + weights.alpha * np.nan_to_num(m.force_var, nan=np.inf) + weights.beta * m.torque_var / W2
    J[np.isnan(J)] = np.inf
    return J


def solve_robust(problem, cov, level: float = DEFAULT_LEVEL):
    """Discrete global minimum of the expected cost ``J_E`` over the candidate node pairs.

    The grid solver of Problem 1 with :func:`robust_pair_cost_matrix` in place of the cost at the
    mean, chunked like :func:`dmgplan.balance.cost.pair_grid`; ties go to the first pair.

    Parameters
    ----------
    problem : BalanceProblem
        Its ``p_com`` is the COM mean.
    cov : array_like
        COM covariance (m^2), as :func:`as_covariance`.

    Returns
    -------
    SolverResult
        ``name="grid"``, ``J`` = ``J_E``; errors are those at the mean.
    """
    from dmgplan.balance.solvers import SolverResult
    from dmgplan.mechanics.wrench import grasp_wrenches

    t0 = time.perf_counter()
    S = as_covariance(cov)
    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    P1, P2 = gp[c1], gp[c2]
    best = (0, 0, math.inf)
    full = None
    chunks = 0
    for sl in pair_chunks(len(c1), len(c2)):
        J = robust_pair_cost_matrix(P1[sl], P2, problem.p_com, S, problem.f_com, problem.weights)
        chunks += 1
        if sl.start == 0 and sl.stop >= len(c1):
            full = J
        i, j = divmod(int(np.argmin(J)), len(c2))
        if J[i, j] < best[2]:
            best = (sl.start + i, j, float(J[i, j]))
    n1, n2 = int(c1[best[0]]), int(c2[best[1]])
    w = grasp_wrenches(gp[n1], gp[n2], problem.p_com, problem.f_com)
    return SolverResult(
        "grid", gp[n1].copy(), gp[n2].copy(), n1, n2, best[2], float(w.force_error), float(w.torque_error), chunks,
        time.perf_counter() - t0, bool(math.isfinite(best[2])),
        f"discrete global minimum of the expected cost over {len(c1)} x {len(c2)} node pairs",
        J_continuous=best[2], pairs_evaluated=len(c1) * len(c2), pair_costs=full,
    )


def pair_spread(problem, node1: int, node2: int, cov, level: float = DEFAULT_LEVEL) -> dict:
    """Spread of the balance errors at one node pair under the COM uncertainty (JSON-ready).

    Returns
    -------
    dict
        ``torque_error_rms_Nm``, ``torque_error_bound_Nm`` (``level`` bound), ``bound`` (``exact
        quantile`` or ``upper bound``), ``force_error_rms_N``, ``force_error_bound_N`` (exact
        quantile), ``level``.
    """
    gp = problem.dmg.grasp_points
    m = pair_moments(gp[[int(node1)]], gp[[int(node2)]], problem.p_com, cov, problem.f_com, level)
    return {
        "torque_error_rms_Nm": float(m.torque_rms[0, 0]),
        "torque_error_bound_Nm": float(m.torque_bound[0, 0]),
        "bound": "exact quantile" if bool(m.exact[0, 0]) else "upper bound",
        "force_error_rms_N": float(m.force_rms[0, 0]),
        "force_error_bound_N": float(m.force_bound[0, 0]),
        "level": float(level),
    }
