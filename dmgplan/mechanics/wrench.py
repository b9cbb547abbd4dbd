"""The wrench model of two rigid grasps on a tray (WB II-A, eq. 1-9).

Sign convention: ``f1, f2`` and ``tau`` are the wrench the **tray exerts on each gripper** (the
load each arm carries), in the tray frame, at the grasp points. With gravity along -z, the forces
point down; ``f1 + f2 = f_com = m g``. Force-torque logs (:mod:`dmgplan.estimation.ftlog`) use the same
convention. All functions broadcast over leading dimensions so that many grasp pairs are evaluated
at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from dmgplan.errors import InputError
from dmgplan.geometry.vectors import cross3, row_norms, row_products


def gravity_force(mass, gravity=(0.0, 0.0, -9.80665)) -> np.ndarray:
    """Force at the COM, ``f_com = m g`` (N), shape (..., 3).

    Parameters
    ----------
    mass : float or array_like, shape (...)
        Total mass (kg): tray plus objects.
    gravity : array_like, shape (3,)
        Gravity acceleration (m/s^2) in the tray frame.
    """
    return np.asarray(mass, dtype=float)[..., None] * np.asarray(gravity, dtype=float)


def stick_projections(p1, p2, p_com):
    """Projections of the virtual sticks on the grasp line (WB eq. 1, 3).

    Parameters
    ----------
    p1, p2 : array_like, shape (..., 3)
        Grasp points (m).
    p_com : array_like, shape (..., 3)
        Centre of mass (m).

    Returns
    -------
    r1p, r2p : ndarray, shape (...)
        ``r1' = (p_com - p1) . p_r / |p_r|^2`` and ``r2' = (p2 - p_com) . p_r / |p_r|^2`` with
        ``p_r = p2 - p1``; ``r1' + r2' = 1``. NaN where ``p1 == p2``.
    """
    p1, p2, pc = (np.asarray(a, dtype=float) for a in (p1, p2, p_com))
    pr = p2 - p1
    nn = np.sum(pr * pr, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        r1p = np.sum((pc - p1) * pr, axis=-1) / nn
        r2p = np.sum((p2 - pc) * pr, axis=-1) / nn
    return r1p, r2p


def com_offset(p1, p2, p_com):
    """``r_a = p_com - (r1' p2 + r2' p1)`` (WB eq. 5): offset of the COM from the grasp line (m).

    Shape (..., 3).
    """
    r1p, r2p = stick_projections(p1, p2, p_com)
    p1, p2, pc = (np.asarray(a, dtype=float) for a in (p1, p2, p_com))
    return pc - (r1p[..., None] * p2 + r2p[..., None] * p1)


@dataclass(frozen=True)
class GraspWrenches:
    """Wrenches at two grasps (tray frame, tray-on-gripper convention).

    Attributes
    ----------
    r1p, r2p : ndarray, shape (...)
        Stick projections (WB eq. 3).
    f1, f2 : ndarray, shape (..., 3)
        Forces on gripper 1 and 2 (N), WB eq. 2.
    tau : ndarray, shape (..., 3)
        Torque on each gripper (N m), the same for both under rigid grasps (WB eq. 4-6).
    r_a : ndarray, shape (..., 3)
        Offset of the COM from the grasp line (m).
    f_e : ndarray, shape (..., 3)
        Force imbalance ``f2 - f1`` (N), WB eq. 7.
    tau_e : ndarray, shape (..., 3)
        Torque imbalance ``(tau1 + tau2) / 2`` (N m), WB eq. 7.
    """

    r1p: np.ndarray
    r2p: np.ndarray
    f1: np.ndarray
    f2: np.ndarray
    tau: np.ndarray
    r_a: np.ndarray
    f_e: np.ndarray
    tau_e: np.ndarray

    @property
    def force1(self) -> np.ndarray:
        """``|f1|`` (N), shape (...)."""
        return row_norms(self.f1)

    @property
    def force2(self) -> np.ndarray:
        """``|f2|`` (N), shape (...)."""
        return row_norms(self.f2)

    @property
    def torque(self) -> np.ndarray:
        """``|tau|`` (N m) carried by each arm, shape (...)."""
        return row_norms(self.tau)

    @property
    def force_error(self) -> np.ndarray:
        """``|f_e|`` (N), shape (...)."""
        return row_norms(self.f_e)

    @property
    def torque_error(self) -> np.ndarray:
        """``|tau_e|`` (N m), shape (...)."""
        return row_norms(self.tau_e)


def grasp_wrenches(p1, p2, p_com, f_com) -> GraspWrenches:
    """Forces and torques at two grasps holding a rigid tray (WB eq. 1-9), vectorised.

    Parameters
    ----------
    p1, p2 : array_like, shape (..., 3)
        Grasp points (m, tray frame).
    p_com : array_like, shape (..., 3)
        Centre of mass of tray plus objects (m).
    f_com : array_like, shape (..., 3)
        Force at the COM (N), e.g. :func:`gravity_force`.

    Returns
    -------
    GraspWrenches
        ``f1 = (1 - r1') f_com``, ``f2 = (1 - r2') f_com`` (eq. 2), ``tau = r_a x f_com`` (eq. 6),
        ``f_e = f2 - f1 = (r1' - r2') f_com``, ``tau_e = tau`` (eq. 7).
    """
    fc = np.asarray(f_com, dtype=float)
    p1, p2, pc = (np.asarray(a, dtype=float) for a in (p1, p2, p_com))
    r1p, r2p = stick_projections(p1, p2, pc)
    ra = pc - (r1p[..., None] * p2 + r2p[..., None] * p1)  # com_offset, from the projections just computed
    f1 = (1.0 - r1p)[..., None] * fc
    f2 = (1.0 - r2p)[..., None] * fc
    tau = cross3(ra, fc)  # bit-identical to np.cross, without its argument handling
    return GraspWrenches(r1p, r2p, f1, f2, tau, ra, f2 - f1, tau)


class PairGeometry(NamedTuple):
    """Grasp-line quantities of all pairs of two point sets (WB eq. 3, 5), each shape (n1, n2).

    Attributes
    ----------
    pr2 : ndarray
        ``|p_r|^2 = |p2 - p1|^2`` (m^2).
    dpr : ndarray
        ``(p_com - p1) . p_r`` (m^2).
    r1p : ndarray
        ``r1' = dpr / |p_r|^2`` (dimensionless; ``r2' = 1 - r1'``); NaN or inf where ``p1 == p2``.
    ra2 : ndarray
        ``|r_a|^2`` (m^2), the squared distance of the COM from the grasp line (WB eq. 5).
    ra2_perp : ndarray or None
        ``|r_a x f_hat|^2`` (m^2), the part of ``|r_a|^2`` perpendicular to the force direction
        ``f_hat`` (docs/theory.md#torque-cost-tilted-gravity); None when no direction was given.
    """

    pr2: np.ndarray
    dpr: np.ndarray
    r1p: np.ndarray
    ra2: np.ndarray
    ra2_perp: np.ndarray | None = None


def pair_geometry(P1, P2, p_com, f_dir=None, pr2: np.ndarray | None = None) -> PairGeometry:
    """:func:`stick_projections` and ``|r_a|^2`` of every pair ``(P1[i], P2[j])``, vectorised.

    Computed from (n1, n2) arrays and one matrix product instead of (n1, n2, 3) temporaries: with
    ``d1 = p_com - p1`` and ``p_r = p2 - p1``, ``|p_r|^2`` is summed per coordinate,
    ``d1 . p_r = d1 . p2 - d1 . p1``, ``r1' = d1 . p_r / |p_r|^2`` and, by Pythagoras,
    ``|r_a|^2 = |d1|^2 - r1' (d1 . p_r)`` (clipped at 0 against round-off).

    Parameters
    ----------
    P1 : array_like, shape (n1, 3)
        Grasp points of gripper 1 (m).
    P2 : array_like, shape (n2, 3)
        Grasp points of gripper 2 (m).
    p_com : array_like, shape (3,)
        Centre of mass (m).
    f_dir : array_like, shape (3,), optional
        Direction of the force at the COM (any length); with it ``ra2_perp`` is
        ``|r_a|^2 - (r_a . f_hat)^2`` with ``r_a . f_hat = d1 . f_hat - r1' (p_r . f_hat)``.
    pr2 : ndarray, shape (n1, n2), optional
        ``|p_r|^2`` of the pairs if known (:func:`pair_distances2`; it does not depend on the COM).
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    nn = pair_distances2(P1, P2) if pr2 is None else pr2
    d1 = p_com - P1  # (n1, 3)
    # the (n1, n2) arrays are updated in place (out=): the same operations in the same order as
    # the formulas in the docstring, without a fresh temporary per step
    dpr = row_products(d1, P2)  # d1 @ P2.T
    dpr -= np.einsum("ij,ij->i", d1, P1)[:, None]  # d1 . p_r, (n1, n2)
    with np.errstate(invalid="ignore", divide="ignore"):
        r1p = dpr / nn
        ra2 = np.multiply(r1p, dpr)
        np.subtract(np.einsum("ij,ij->i", d1, d1)[:, None], ra2, out=ra2)
        np.maximum(ra2, 0.0, out=ra2)
        perp = None
        if f_dir is not None:
            u = unit_direction(f_dir)
            rau = np.subtract((P2 @ u)[None, :], (P1 @ u)[:, None])
            np.multiply(r1p, rau, out=rau)
            np.subtract((d1 @ u)[:, None], rau, out=rau)
            np.multiply(rau, rau, out=rau)
            perp = np.subtract(ra2, rau, out=rau)
            np.maximum(perp, 0.0, out=perp)
    return PairGeometry(nn, dpr, r1p, ra2, perp)


def unit_direction(f_dir) -> np.ndarray:
    """``f_dir / |f_dir|`` (shape (3,)); a zero or non-finite direction is an error."""
    u = np.asarray(f_dir, dtype=float).reshape(3)
    n = float(np.linalg.norm(u))
    if not (math.isfinite(n) and n > 0):
        raise InputError(f"the force direction must be a non-zero finite vector, got {u.tolist()}")
    return u / n


def pair_distances2(P1: np.ndarray, P2: np.ndarray) -> np.ndarray:
    """``|p2 - p1|^2`` of every pair of rows of P1 (n1, 3) and P2 (n2, 3), shape (n1, n2) (m^2)."""
    nn = np.zeros((len(P1), len(P2)))
    for k in range(3):
        diff = P2[None, :, k] - P1[:, None, k]
        nn += diff * diff
    return nn


def wrench_norms(p1, p2, p_com, f_com) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``|f1|``, ``|f2|`` (N) and ``|tau|`` (N m) of grasp pairs (WB eq. 2-6), shapes (...).

    The same model as :func:`dmgplan.mechanics.wrench.grasp_wrenches` with fewer temporaries:
    ``|f1| = |1 - r1'| |f_com|``, ``|f2| = |r1'| |f_com|``, ``|tau|^2 = |r_a|^2 |f_com|^2 - (r_a . f_com)^2``
    with ``r_a = (p_com - p1) - r1' p_r``. NaN where ``p1 == p2``.
    """
    pr = p2 - p1
    d = p_com - p1
    W2 = float(f_com @ f_com)
    with np.errstate(divide="ignore", invalid="ignore"):
        r1p = np.einsum("...k,...k->...", d, pr) / np.einsum("...k,...k->...", pr, pr)
        ra = d - r1p[..., None] * pr
        raf = ra @ f_com
        tau = np.sqrt(np.maximum(np.einsum("...k,...k->...", ra, ra) * W2 - raf * raf, 0.0))
    W = math.sqrt(W2)
    return np.abs(1.0 - r1p) * W, np.abs(r1p) * W, tau


def refined_peak(q: np.ndarray) -> np.ndarray:
    """Largest value of each row of samples ``q`` (shape (n, K)), refined by a parabola through the
    largest sample and its neighbours when it is interior (the error is third order in the spacing)."""
    k = np.argmax(q, axis=1)
    rows = np.arange(len(q))
    top = q[rows, k]
    inner = (k > 0) & (k < q.shape[1] - 1)
    if not inner.any():
        return top
    r, kk = rows[inner], k[inner]
    a, b, c = q[r, kk - 1], q[r, kk], q[r, kk + 1]
    curv = a - 2.0 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        bump = np.where(curv < 0, -((c - a) ** 2) / (8.0 * curv), 0.0)
    out = top.copy()
    out[inner] = b + np.maximum(bump, 0.0)
    return out
