"""Artificial potentials of the control basis (MG section 3, docs/theory.md#control-basis).

A potential is a scalar function ``eps(q)`` of the configuration vector ``q`` (shape ``(n,)``, the
coordinates of every resource stacked; units are those of the coordinates, usually m or rad). A
controller (:mod:`dmgplan.control.composite`) descends it by moving some of the coordinates.

Every potential here is *quadratic*: ``eps(q) = r(q)^T r(q)`` for a residual vector ``r`` (shape
``(m,)``) with Jacobian ``J = dr/dq`` (shape ``(m, n)``), so ``d eps/dq = 2 J^T r``. The residual
Jacobian is what a superior controller protects in the "residual" nullspace mode of MG eq. 3.

- :class:`GraspPotential` (``Phi_g``): wrench-closure error ``eps_w = w^T w``, ``w = sum_i w_i``
  (MG eq. 1); its :meth:`~GraspPotential.gradient` projects the moment part into the nullspace of
  the force part (MG eq. 2).
- :class:`ContactPotential` (``Phi_c``): squared distance of contacts from a surface or region.
- :class:`MotionPotential` (``Phi_m``): ``|x_goal - x|^2``.
- :class:`KinematicPotential` (``Phi_k``): ``|q_center - q|^2``.

Wrenches are ``(f, m)``: in the plane (points of dimension 2) ``w = (f_x, f_y, m_z)``, in space
``w = (f_x, f_y, f_z, m_x, m_y, m_z)``; forces in N (or unit forces, dimensionless), moments in N m
about a reference point.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import ClassVar

import numpy as np

from dmgplan.errors import InputError

#: A contact map: ``q (n,) -> (points (k, d), forces (k, d))``, the contact points (m) and the
#: forces they apply to the object (N or unit), d = 2 or 3. One map is one (virtual) contact.
ContactMap = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

NULLSPACE_MODES = ("gradient", "residual")


def nullspace_projector(jac, atol: float = 1e-12, rtol: float = 1e-6) -> np.ndarray:
    """Projector onto the nullspace of ``J``: ``N(J) = I - J^+ J`` (MG eq. 2, 3).

    Parameters
    ----------
    jac : array_like, shape (m, n) or (n,)
        Jacobian (a single gradient row is accepted as shape ``(n,)``). ``m = 0`` gives ``I``.
    atol, rtol : float
        Singular values of ``J`` at or below ``max(atol, rtol * s_max)`` count as zero, so
        ``N(0) = I`` and finite-difference noise in a Jacobian does not remove a direction.

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric, idempotent; ``J N = 0``.
    """
    jac = np.asarray(jac, dtype=float)
    if jac.ndim == 1:
        jac = jac[None, :]
    n = jac.shape[1]
    eye = np.eye(n)
    if jac.shape[0] == 0:
        return eye
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    basis = vt[s > max(atol, rtol * (s.max() if s.size else 0.0))]
    return eye - basis.T @ basis


def numerical_jacobian(fn: Callable[[np.ndarray], np.ndarray], x, step: float = 1e-7) -> np.ndarray:
    """Central-difference Jacobian of ``fn`` at ``x``.

    Parameters
    ----------
    fn : callable
        ``fn(x) -> array, shape (m,)``.
    x : array_like, shape (n,)
    step : float
        Difference step, in the units of ``x``.

    Returns
    -------
    ndarray, shape (m, n)
    """
    x = np.asarray(x, dtype=float)
    f0 = np.atleast_1d(np.asarray(fn(x), dtype=float))
    jac = np.empty((f0.size, x.size))
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = step
        fp = np.atleast_1d(np.asarray(fn(x + e), dtype=float))
        fm = np.atleast_1d(np.asarray(fn(x - e), dtype=float))
        jac[:, j] = (fp - fm) / (2.0 * step)
    return jac


def _as_vector(x, name: str = "q") -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise InputError(f"{name} must be a 1-D configuration vector, got shape {x.shape}")
    return x


def _as_index(index, name: str = "index") -> np.ndarray:
    idx = np.asarray(index, dtype=int)
    if idx.size == 0:
        raise InputError(f"{name} must select at least one coordinate")
    if np.any(idx < 0):
        raise InputError(f"{name} must hold non-negative coordinate indices, got {idx.tolist()}")
    return idx


def _check_index(idx: np.ndarray, n: int, name: str = "index") -> None:
    if idx.max() >= n:
        raise InputError(f"{name} {idx.max()} is outside a configuration of {n} coordinates")


def wrench(points, forces, reference=None) -> np.ndarray:
    """Net wrench of point contacts: ``w = sum_i (f_i, (p_i - p_ref) x f_i)`` (MG eq. 1).

    Parameters
    ----------
    points : array_like, shape (k, d)
        Contact points (m), d = 2 (planar) or 3.
    forces : array_like, shape (k, d)
        Forces applied to the object (N).
    reference : array_like, shape (d,), optional
        Point the moments are taken about (m); the origin by default.

    Returns
    -------
    ndarray, shape (3,) for d = 2, (6,) for d = 3
        ``(f, m)``; in the plane ``m`` is the z moment.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    f = np.atleast_2d(np.asarray(forces, dtype=float))
    if p.shape != f.shape or p.shape[1] not in (2, 3):
        raise InputError(f"points and forces must both have shape (k, 2) or (k, 3), got {p.shape} and {f.shape}")
    ref = np.zeros(p.shape[1]) if reference is None else np.asarray(reference, dtype=float)
    arm = p - ref
    if p.shape[1] == 2:
        m = np.sum(arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])
        return np.concatenate([f.sum(axis=0), [m]])
    return np.concatenate([f.sum(axis=0), np.cross(arm, f).sum(axis=0)])


class Potential(ABC):
    """An artificial potential ``eps(q)`` over the configuration vector ``q`` (shape ``(n,)``).

    Subclasses give :meth:`value` and :meth:`gradient`. ``gradient`` is the direction a controller
    descends (``q <- q - gain * gradient``); it is the exact gradient except where a paper's
    equation says otherwise (the grasp potential, MG eq. 2), in which case :meth:`value_gradient`
    stays the exact one.
    """

    #: one-letter name in the control-basis notation: ``Phi_g``, ``Phi_c``, ``Phi_m``, ``Phi_k``
    symbol: ClassVar[str] = "?"

    @abstractmethod
    def value(self, q) -> float:
        """Potential at ``q`` (units of the residual squared)."""

    @abstractmethod
    def gradient(self, q) -> np.ndarray:
        """Descent direction ``d eps/dq`` at ``q``, shape ``(n,)``."""

    def value_gradient(self, q) -> np.ndarray:
        """Exact gradient of :meth:`value`, shape ``(n,)``; first-order change is ``g . dq``."""
        return self.gradient(q)

    def constraint_jacobian(self, q, mode: str = "gradient") -> np.ndarray:
        """Jacobian whose nullspace a subordinate controller is confined to (MG eq. 3).

        Parameters
        ----------
        q : array_like, shape (n,)
        mode : {"gradient", "residual"}
            ``"gradient"``: the exact gradient as one row, ``d eps_P/dq`` as MG eq. 3 writes it.
            ``"residual"``: the Jacobian of the residual (quadratic potentials only; others fall
            back to the gradient row).

        Returns
        -------
        ndarray, shape (m, n)
        """
        if mode not in NULLSPACE_MODES:
            raise InputError(f"nullspace mode must be one of {NULLSPACE_MODES}, got {mode!r}")
        return self.value_gradient(q)[None, :]

    def holds(self, q, tol: float = 1e-6) -> bool:
        """Convergence bit: ``value(q) <= tol``."""
        return bool(self.value(q) <= tol)


class QuadraticPotential(Potential):
    """``eps(q) = r(q)^T r(q)``; subclasses give the residual ``r`` and its Jacobian."""

    @abstractmethod
    def residual(self, q) -> np.ndarray:
        """Residual ``r(q)``, shape ``(m,)``."""

    @abstractmethod
    def residual_jacobian(self, q) -> np.ndarray:
        """``dr/dq``, shape ``(m, n)``."""

    def value(self, q) -> float:
        r = self.residual(q)
        return float(r @ r)

    def gradient(self, q) -> np.ndarray:
        """``d eps/dq = 2 J^T r``, shape ``(n,)``."""
        return 2.0 * self.residual_jacobian(q).T @ self.residual(q)

    def constraint_jacobian(self, q, mode: str = "gradient") -> np.ndarray:
        if mode == "residual":
            return self.residual_jacobian(q)
        return super().constraint_jacobian(q, mode)


class GravityContact:
    """Gravity as a virtual contact (MG 3.1): at the COM, magnitude equal to the net contact force.

    Its force is ``|sum_i f_i| g_hat``: the object is in equilibrium only when the contacts push
    against gravity (``sum_i f_i`` along ``-g_hat``) and their resultant passes through the COM.

    Parameters
    ----------
    com : array_like, shape (d,)
        Centre of mass (m), d = 2 or 3.
    direction : array_like, shape (d,), optional
        Direction of gravity (normalised here); ``-y`` in the plane, ``-z`` in space by default.
    """

    def __init__(self, com, direction=None):
        self.com = np.asarray(com, dtype=float)
        if self.com.shape not in ((2,), (3,)):
            raise InputError(f"gravity contact: com must have shape (2,) or (3,), got {self.com.shape}")
        d = self.com.size
        if direction is None:
            direction = np.eye(d)[d - 1] * -1.0
        g = np.asarray(direction, dtype=float)
        norm = np.linalg.norm(g)
        if g.shape != self.com.shape or norm == 0.0:
            raise InputError("gravity contact: direction must be a non-zero vector of the same dimension as com")
        self.direction = g / norm

    def contact(self, net_force) -> tuple[np.ndarray, np.ndarray]:
        """Point (shape ``(1, d)``, m) and force (shape ``(1, d)``) of the gravity contact."""
        mag = float(np.linalg.norm(net_force))
        return self.com[None, :], (mag * self.direction)[None, :]


class SphereContacts:
    """Contact map for point contacts pressing on a sphere (a disc in the plane).

    Each contact is a free point of the configuration, ``p_i = q[index[i]]``; it applies a unit
    force along the inward normal, ``f_i = (c - p_i) / |c - p_i|``.

    Parameters
    ----------
    center : array_like, shape (d,)
        Sphere centre (m), d = 2 or 3.
    index : array_like of int, shape (k, d)
        Coordinates of each contact point in ``q``.
    """

    def __init__(self, center, index):
        self.center = np.asarray(center, dtype=float)
        self.index = np.atleast_2d(_as_index(index))
        if self.center.shape not in ((2,), (3,)) or self.index.shape[1] != self.center.size:
            raise InputError(
                f"sphere contacts: index must have shape (k, {self.center.size}) for a centre of shape "
                f"{self.center.shape}, got {self.index.shape}"
            )

    def __call__(self, q) -> tuple[np.ndarray, np.ndarray]:
        q = _as_vector(q)
        _check_index(self.index, q.size)
        p = q[self.index]
        to_c = self.center - p
        dist = np.linalg.norm(to_c, axis=1, keepdims=True)
        if np.any(dist == 0.0):
            raise InputError("sphere contacts: a contact point sits on the centre, its normal is undefined")
        return p, to_c / dist


class GraspPotential(QuadraticPotential):
    """Grasp potential ``Phi_g``: wrench-closure error ``eps_w = w^T w``, ``w = sum_i w_i`` (MG eq. 1).

    Parameters
    ----------
    contacts : sequence of callables
        Contact maps ``q -> (points (k, d), forces (k, d))``, one per (virtual) contact; the wrench of
        a virtual contact is the sum over its points.
    gravity : GravityContact, optional
        Gravity as a further virtual contact.
    reference : array_like, shape (d,), optional
        Point the moments are taken about (m); the gravity COM if given, else the origin.
    split : bool
        True (default): :meth:`gradient` is MG eq. 2,
        ``d eps/dq = d eps_f/dq + N(d eps_f/dq) d eps_m/dq``; False: the plain gradient of ``eps_w``.
    fd_step : float
        Step of the central differences that give ``dw/dq`` (units of ``q``).

    Notes
    -----
    Zero error means the contact wrenches cancel: with the forces strictly inside their friction
    cones this is non-marginal equilibrium, a sufficient condition for wrench closure (MG 3).
    """

    symbol = "g"

    def __init__(self, contacts: Sequence[ContactMap], gravity: GravityContact | None = None, reference=None,
                 split: bool = True, fd_step: float = 1e-7):
        if callable(contacts):
            contacts = [contacts]
        self.contacts = list(contacts)
        if not self.contacts:
            raise InputError("grasp potential: give at least one contact map")
        self.gravity = gravity
        if reference is None and gravity is not None:
            reference = gravity.com
        self.reference = None if reference is None else np.asarray(reference, dtype=float)
        self.split = bool(split)
        self.fd_step = float(fd_step)

    def contact_wrenches(self, q) -> np.ndarray:
        """Wrench of each virtual contact (gravity last if given), shape ``(c, 3)`` or ``(c, 6)``."""
        q = _as_vector(q)
        out, net = [], None
        for cmap in self.contacts:
            p, f = cmap(q)
            out.append(wrench(p, f, self.reference))
            net = np.asarray(f, dtype=float).sum(axis=0) if net is None else net + np.asarray(f).sum(axis=0)
        if self.gravity is not None:
            out.append(wrench(*self.gravity.contact(net), self.reference))
        return np.array(out)

    def residual(self, q) -> np.ndarray:
        """Net wrench ``w(q) = sum_i w_i``, shape ``(3,)`` (planar) or ``(6,)``."""
        return self.contact_wrenches(q).sum(axis=0)

    def residual_jacobian(self, q) -> np.ndarray:
        """``dw/dq`` by central differences, shape ``(3, n)`` or ``(6, n)``."""
        return numerical_jacobian(self.residual, _as_vector(q), self.fd_step)

    def _split(self, q) -> tuple[np.ndarray, np.ndarray]:
        w = self.residual(q)
        jac = self.residual_jacobian(q)
        nf = 2 if w.size == 3 else 3
        g_f = 2.0 * jac[:nf].T @ w[:nf]
        g_m = 2.0 * jac[nf:].T @ w[nf:]
        return g_f, g_m

    def force_error(self, q) -> float:
        """``eps_f = f^T f`` (N^2)."""
        w = self.residual(q)
        nf = 2 if w.size == 3 else 3
        return float(w[:nf] @ w[:nf])

    def moment_error(self, q) -> float:
        """``eps_m = m^T m`` (N^2 m^2)."""
        w = self.residual(q)
        nf = 2 if w.size == 3 else 3
        return float(w[nf:] @ w[nf:])

    def force_gradient(self, q) -> np.ndarray:
        """``d eps_f/dq = 2 (df/dq)^T f``, shape ``(n,)``."""
        return self._split(q)[0]

    def moment_gradient(self, q) -> np.ndarray:
        """``d eps_m/dq = 2 (dm/dq)^T m``, shape ``(n,)``."""
        return self._split(q)[1]

    def value_gradient(self, q) -> np.ndarray:
        """Exact ``d eps_w/dq = d eps_f/dq + d eps_m/dq``, shape ``(n,)``."""
        g_f, g_m = self._split(q)
        return g_f + g_m

    def gradient(self, q) -> np.ndarray:
        """Grasp descent direction, MG eq. 2: ``g_f + N(g_f) g_m``, shape ``(n,)``.

        The moment gradient acts only in the nullspace of the force gradient (a single row), so to
        first order it leaves the force error unchanged. With ``split=False``, ``g_f + g_m``.
        """
        g_f, g_m = self._split(q)
        if not self.split:
            return g_f + g_m
        return g_f + nullspace_projector(g_f) @ g_m


class ContactPotential(QuadraticPotential):
    """Contact potential ``Phi_c``: ``eps_c = sum_i d_i(q)^2``, ``d_i`` the distance of contact i from
    its surface (or from its allowed region; zero inside).

    Parameters
    ----------
    distance : callable
        ``q (n,) -> d (k,)`` signed distances (m).
    jacobian : callable, optional
        ``q -> dd/dq (k, n)``; central differences when omitted.
    fd_step : float
        Difference step (units of ``q``).
    """

    symbol = "c"

    def __init__(self, distance: Callable[[np.ndarray], np.ndarray], jacobian=None, fd_step: float = 1e-7):
        self.distance = distance
        self.jacobian = jacobian
        self.fd_step = float(fd_step)

    @classmethod
    def on_sphere(cls, center, radius: float, index) -> ContactPotential:
        """Contacts stay on a sphere (disc): ``d_i = |p_i - c| - R``.

        Parameters
        ----------
        center : array_like, shape (d,)
            Centre (m).
        radius : float
            Radius (m), > 0.
        index : array_like of int, shape (k, d)
            Coordinates of each contact point in ``q``.
        """
        c = np.asarray(center, dtype=float)
        idx = np.atleast_2d(_as_index(index))
        if radius <= 0 or idx.shape[1] != c.size:
            raise InputError(f"contact on sphere: need radius > 0 and index of shape (k, {c.size})")

        def dist(q):
            q = _as_vector(q)
            _check_index(idx, q.size)
            return np.linalg.norm(q[idx] - c, axis=1) - radius

        def jac(q):
            q = _as_vector(q)
            out = np.zeros((idx.shape[0], q.size))
            v = q[idx] - c
            norm = np.linalg.norm(v, axis=1, keepdims=True)
            u = np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)
            for i in range(idx.shape[0]):
                out[i, idx[i]] = u[i]
            return out

        return cls(dist, jac)

    @classmethod
    def in_box(cls, lower, upper, index) -> ContactPotential:
        """Coordinates stay in a box (a reachable band): ``d_j = max(lo_j - x_j, 0) + max(x_j - hi_j, 0)``.

        Parameters
        ----------
        lower, upper : array_like, shape (k,)
            Bounds (units of ``q``), ``lower <= upper``.
        index : array_like of int, shape (k,)
            Bounded coordinates of ``q``.
        """
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        hi = np.atleast_1d(np.asarray(upper, dtype=float))
        idx = np.atleast_1d(_as_index(index))
        if not (lo.shape == hi.shape == idx.shape) or np.any(lo > hi):
            raise InputError("contact in box: lower, upper and index must have the same length and lower <= upper")

        def dist(q):
            q = _as_vector(q)
            _check_index(idx, q.size)
            x = q[idx]
            return np.maximum(lo - x, 0.0) + np.maximum(x - hi, 0.0)

        def jac(q):
            q = _as_vector(q)
            x = q[idx]
            out = np.zeros((idx.size, q.size))
            out[np.arange(idx.size), idx] = np.where(x < lo, -1.0, np.where(x > hi, 1.0, 0.0))
            return out

        return cls(dist, jac)

    def residual(self, q) -> np.ndarray:
        return np.atleast_1d(np.asarray(self.distance(_as_vector(q)), dtype=float))

    def residual_jacobian(self, q) -> np.ndarray:
        q = _as_vector(q)
        if self.jacobian is not None:
            return np.atleast_2d(np.asarray(self.jacobian(q), dtype=float))
        return numerical_jacobian(self.residual, q, self.fd_step)


class _TargetPotential(QuadraticPotential):
    """``|y(q) - target|^2`` for ``y = q[index]`` or ``y = forward(q)``."""

    def __init__(self, target, index=None, forward=None, fd_step: float = 1e-7):
        self.target = np.atleast_1d(np.asarray(target, dtype=float))
        if (index is None) == (forward is None):
            raise InputError(f"{type(self).__name__}: give exactly one of index or forward")
        self.index = None if index is None else np.atleast_1d(_as_index(index))
        if self.index is not None and self.index.shape != self.target.shape:
            raise InputError(f"{type(self).__name__}: index has shape {self.index.shape}, target {self.target.shape}")
        self.forward = forward
        self.fd_step = float(fd_step)

    def output(self, q) -> np.ndarray:
        """The controlled quantity ``y(q)``, shape like the target."""
        q = _as_vector(q)
        if self.index is not None:
            _check_index(self.index, q.size)
            return q[self.index]
        return np.atleast_1d(np.asarray(self.forward(q), dtype=float))

    def residual(self, q) -> np.ndarray:
        y = self.output(q)
        if y.shape != self.target.shape:
            raise InputError(f"{type(self).__name__}: output shape {y.shape} differs from target {self.target.shape}")
        return y - self.target

    def residual_jacobian(self, q) -> np.ndarray:
        q = _as_vector(q)
        if self.index is not None:
            out = np.zeros((self.index.size, q.size))
            out[np.arange(self.index.size), self.index] = 1.0
            return out
        return numerical_jacobian(self.output, q, self.fd_step)


class MotionPotential(_TargetPotential):
    """Motion potential ``Phi_m``: ``eps = |x_goal - x(q)|^2`` (MG 3).

    Parameters
    ----------
    goal : array_like, shape (d,)
        Goal position (m).
    index : array_like of int, shape (d,), optional
        Coordinates of ``q`` that are the position ``x``.
    forward : callable, optional
        ``q -> x (d,)`` forward kinematics instead of ``index`` (Jacobian by central differences).
    """

    symbol = "m"

    def __init__(self, goal, index=None, forward=None, fd_step: float = 1e-7):
        super().__init__(goal, index, forward, fd_step)

    @property
    def goal(self) -> np.ndarray:
        """Goal position, shape ``(d,)``."""
        return self.target


class KinematicPotential(_TargetPotential):
    """Kinematic potential ``Phi_k``: ``eps = |q_center - q|^2`` over some joints (MG 3).

    Parameters
    ----------
    center : array_like, shape (j,)
        Centre of each joint's range (rad).
    index : array_like of int, shape (j,)
        The joints' coordinates in ``q``.
    """

    symbol = "k"

    def __init__(self, center, index):
        super().__init__(center, index=index)

    @classmethod
    def from_limits(cls, lower, upper, index) -> KinematicPotential:
        """Centre each joint in its range ``[lower, upper]`` (rad), shapes ``(j,)``."""
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        hi = np.atleast_1d(np.asarray(upper, dtype=float))
        if lo.shape != hi.shape or np.any(lo > hi):
            raise InputError("kinematic potential: lower and upper must have the same shape and lower <= upper")
        return cls(0.5 * (lo + hi), index)

    @property
    def center(self) -> np.ndarray:
        """Joint-range centres, shape ``(j,)``."""
        return self.target
