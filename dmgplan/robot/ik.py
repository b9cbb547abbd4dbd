"""Inverse kinematics of one gripper's chain: damped least squares, warm-started along a path.

One step (the chain's Jacobian ``J``, shape (6, n), world-aligned; the pose error ``e`` = position
error (m) and the rotation vector ``log(R_target R^T)`` (rad), both in the base frame):

``dq = J^T (J J^T + lambda^2 I)^-1 e  +  (I - J^+ J) k (q_mid - q) / range^2``

the second term pulling the joints towards the middle of their range in the null space of the
task (for a redundant arm: a 7-joint YuMi arm), with ``k (q_mid - q) / range^2 + g exp(-2 m / m0)
sign(q_mid - q)`` (``m`` the joint's margin to its nearer limit, ``m0`` = 0.2 rad) pushing a
joint near a limit away from it; the new ``q`` is clipped into the URDF's limits. A pose is
reached when its position error is below :data:`POS_TOL` and its angle error below
:data:`ANG_TOL`; a pose reached with a joint within ``m0`` of a limit is iterated on in the null
space for as long as the smallest margin grows (the clipping alone would leave the joint on its
limit where the arm's redundancy could move it off).

The first pose of a path is solved from several starts (the middle of the joint ranges, the rest
pose and seeded random configurations); the solutions are tried in the order of their joint-limit
margin, largest first, and the first that follows the whole path without a jump (no neighbouring
samples more than :data:`MAX_JUMP` apart in any joint: one IK branch) is kept.

A path that cannot be followed fails at the deepest sample any start reached, and what happened up
to there depends on its poses up to there alone (each step starts from the previous one's result;
the random starts are seeded): a later path of the same gripper from the same configuration whose
first poses are those, bit for bit, fails there in the same way; a path solved whole is solved the
same way again. Both are kept per robot (:data:`PATHS_KEPT`) and answered without solving again
-- the reachability search (:mod:`dmgplan.robot.reach`) tries many target pairs whose motions share
their first slides.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dmgplan.robot.model import Chain, RobotModel

POS_TOL = 1e-5
"""Position error (m) below which a pose is reached."""
ANG_TOL = 1e-4
"""Angle error (rad) below which a pose is reached."""
MAX_JUMP = 0.25
"""Largest joint change (rad or m) between neighbouring samples of one path (1 mm / 1 deg apart)."""
PATHS_KEPT = 64
"""Paths kept (failed, or solved whole) per robot, gripper, options and start configuration (the oldest
go first)."""

_PATHS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Per robot: ``(gripper, options, start configuration bytes) -> [(poses, their bytes, IkFailure or
None, chain values or None)]``: a failure's poses up to its sample, a solved path's all."""


@dataclass(frozen=True)
class IkOptions:
    """Settings of the solver.

    Attributes
    ----------
    damping : float
        lambda of the damped least squares (dimensionless: m and rad mixed).
    null_gain : float
        Gain ``k`` of the pull towards mid-range.
    max_step : float
        Largest joint change of one iteration (rad or m, infinity norm).
    iterations : int
        Iterations per pose along the path (the first pose: ``2 * iterations`` per start, a start
        still more than 1 mm off after ``iterations`` is dropped).
    restarts : int
        Random starts for the first pose (besides mid-range and rest).
    seed : int
        Seed of the random starts.
    limit_zone : float
        Joint-limit margin (rad or m) below which a reached pose is improved: the joints move in
        the null space away from the limit (see :meth:`ArmSolver.solve`).
    limit_gain : float
        Largest step (rad or m per iteration) of that push, for a joint on its limit (it falls off as
        ``exp(-2 margin / limit_zone)``).
    """

    damping: float = 1e-3
    null_gain: float = 0.05
    max_step: float = 0.3
    iterations: int = 60
    restarts: int = 12
    seed: int = 0
    limit_zone: float = 0.2
    limit_gain: float = 0.02


@dataclass(frozen=True)
class IkFailure:
    """Where a path could not be followed: sample index (in the path), its residuals."""

    index: int
    position_error: float
    angle_error: float
    reason: str


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, rad) of a rotation matrix, shape (3,)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    c = max(-1.0, min(1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    angle = math.acos(c)
    w = np.array([r21 - r12, r02 - r20, r10 - r01])
    if angle < 1e-7:
        return w / 2.0
    if math.pi - angle < 1e-4:
        # near a half turn: the axis from the symmetric part, its sign from the skew part
        B = (R + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        axis = B[:, k] / math.sqrt(max(B[k, k], 1e-12))
        return (-axis if axis @ w < 0 else axis) * angle
    return w * (angle / (2.0 * math.sin(angle)))


class ArmSolver:
    """DLS IK for one gripper of a :class:`RobotModel` (the other chain's joints stay as given)."""

    def __init__(self, robot: RobotModel, gripper: int, options: IkOptions | None = None):
        self.robot = robot
        self.gripper = gripper
        self.chain: Chain = robot.chains[gripper - 1]
        self.opt = options or IkOptions()
        ch = self.chain
        finite = np.isfinite(ch.lower) & np.isfinite(ch.upper)
        self.lo = np.where(finite, ch.lower, -np.pi)
        self.hi = np.where(finite, ch.upper, np.pi)
        self.mid = (self.lo + self.hi) / 2.0
        self.range2 = np.maximum(self.hi - self.lo, 1e-6) ** 2
        self.iterations_done = 0

    def error(self, q_full: np.ndarray, target: np.ndarray):
        """Pose error (6,), Jacobian (6, n) at ``q_full`` for a 4x4 ``target``."""
        R, p, J = self.robot.tool_pose_and_jacobian(q_full, self.gripper)
        e = np.concatenate([target[:3, 3] - p, rotation_vector(target[:3, :3] @ R.T)])
        return e, J

    def solve(self, q_full: np.ndarray, target: np.ndarray, iterations: int,
              give_up: float = math.inf) -> tuple[np.ndarray, float, float]:
        """Iterate from ``q_full`` towards ``target``; the final chain values and position/angle errors.

        Once the pose is reached with a joint closer than :attr:`IkOptions.limit_zone` to a limit, the
        iterations go on, moving the joints in the task's null space away from the limit, for as long
        as the smallest margin grows; the reached configuration of largest margin is returned.
        ``give_up`` (m): stop after a quarter of the iterations when the position error is still
        above 20 times it, after half of them when it is still above it.
        """
        q = q_full.copy()
        idx, lam2 = self.chain.idx, self.opt.damping ** 2
        eye6 = lam2 * np.eye(6)
        gain, mid, r2, lo, hi, cap = self.opt.null_gain, self.mid, self.range2, self.lo, self.hi, self.opt.max_step
        zone, push = self.opt.limit_zone, self.opt.limit_gain
        solve = np.linalg.solve
        best: tuple[float, np.ndarray, float, float] | None = None
        for it in range(iterations):
            e, J = self.error(q, target)
            self.iterations_done += 1
            ep, ea = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2), math.sqrt(e[3] ** 2 + e[4] ** 2 + e[5] ** 2)
            qa = q[idx]
            margin = np.minimum(qa - lo, hi - qa)
            if ep < POS_TOL and ea < ANG_TOL:
                m = float(np.min(margin))
                if m >= zone or (best is not None and m <= best[0] + 1e-6):
                    return (qa, ep, ea) if best is None or m > best[0] else best[1:]
                best = (m, qa.copy(), ep, ea)
            elif best is None and ((4 * it == iterations and ep > 20 * give_up) or (2 * it == iterations and ep > give_up)):
                return qa, ep, ea
            # the pull towards mid-range, and a push away from a limit within the zone
            z = gain * (mid - qa) / r2
            if zone > 0:
                z = z + push * np.exp(-margin / (zone / 2)) * np.sign(mid - qa)
            # J^+ e + (I - J^+ J) z  =  z + J^T (J J^T + lambda^2 I)^-1 (e - J z)
            dq = z + J.T @ solve(J @ J.T + eye6, e - J @ z)
            step = float(np.max(np.abs(dq)))
            if step > cap:
                dq *= cap / step
            q[idx] = np.minimum(np.maximum(qa + dq, lo), hi)
        if best is not None:
            return best[1:]
        e, _ = self.error(q, target)
        return q[idx], math.sqrt(float(e[:3] @ e[:3])), math.sqrt(float(e[3:] @ e[3:]))

    def first_solutions(self, q_full: np.ndarray, target: np.ndarray) -> list[np.ndarray]:
        """Chain solutions of ``target`` from every start, largest joint-limit margin first."""
        rng = np.random.default_rng(self.opt.seed)
        starts = [self.mid, np.clip(q_full[self.chain.idx], self.lo, self.hi)]
        starts += list(rng.uniform(self.lo, self.hi, size=(self.opt.restarts, len(self.lo))))
        found: list[tuple[float, np.ndarray]] = []
        for s in starts:
            q = q_full.copy()
            q[self.chain.idx] = s
            qa, ep, ea = self.solve(q, target, 2 * self.opt.iterations, give_up=1e-3)
            if ep < POS_TOL and ea < ANG_TOL:
                m = float(np.min(self.chain.margin(qa)))
                if not any(np.max(np.abs(qa - f)) < 1e-3 for _, f in found):
                    found.append((m, qa))
        found.sort(key=lambda x: -x[0])
        return [f for _, f in found]

    def follow(self, q_full: np.ndarray, targets: Sequence[np.ndarray], q_first: np.ndarray
               ) -> tuple[np.ndarray | None, IkFailure | None]:
        """Chain values (T, n) along ``targets`` from ``q_first``, or the first failure."""
        out = np.empty((len(targets), len(self.chain.idx)))
        q = q_full.copy()
        q[self.chain.idx] = q_first
        out[0] = q_first
        for i in range(1, len(targets)):
            qa, ep, ea = self.solve(q, targets[i], self.opt.iterations)
            if not (ep < POS_TOL and ea < ANG_TOL):
                return None, IkFailure(i, ep, ea, "no IK solution")
            if np.max(np.abs(qa - out[i - 1])) > MAX_JUMP:
                return None, IkFailure(i, ep, ea, "the IK solution jumps to another branch")
            out[i] = qa
            q[self.chain.idx] = qa
        return out, None

    def track(self, q_full: np.ndarray, targets: Sequence[np.ndarray]) -> tuple[np.ndarray | None, IkFailure | None]:
        """Solve a whole path (see the module docstring); the chain values (T, n) or the failure.

        A path whose first poses are those of a kept failure (same gripper, options and ``q_full``)
        gets that failure, and a path solved before its chain values (a copy), without being solved
        (the module docstring)."""
        kept = _PATHS.setdefault(self.robot, {}).setdefault(
            (self.gripper, self.opt, np.asarray(q_full, float).tobytes()), [])
        poses = b"".join(np.asarray(t, dtype=float).tobytes() for t in targets)  # the path, bit for bit
        step = len(poses) // max(len(targets), 1)  # bytes a pose
        for size, prefix, fail, path in kept:
            if (len(targets) >= size if path is None else len(targets) == size) and poses.startswith(prefix):
                return (None, fail) if path is None else (path.copy(), None)
        path, fail = self._track(q_full, targets)
        if len(kept) >= PATHS_KEPT:
            kept.pop(0)
        size = len(targets) if fail is None else fail.index + 1
        kept.append((size, poses[:size * step], fail, None if path is None else path.copy()))
        return path, fail

    def _track(self, q_full: np.ndarray, targets: Sequence[np.ndarray]) -> tuple[np.ndarray | None, IkFailure | None]:
        """:meth:`track` solved."""
        firsts = self.first_solutions(q_full, targets[0])
        if not firsts:
            qa, ep, ea = self.solve(q_full, targets[0], 4 * self.opt.iterations)
            return None, IkFailure(0, ep, ea, "no IK solution")
        worst: IkFailure | None = None
        for qf in firsts:
            path, fail = self.follow(q_full, targets, qf)
            if path is not None:
                return path, None
            if worst is None or fail.index > worst.index:
                worst = fail
        return None, worst
