"""A robot with two end-effectors, from a URDF: kinematic chains, tool frames, FK and Jacobians.

The URDF is loaded by pinocchio (the ``robot`` extra: ``pip install 'dmgplan[robot]'``), imported
only here and only when a robot is loaded. The robot base frame is the URDF's root link (a fixed
base). Gripper ``k`` (1 or 2) is carried by end-effector frame ``ee_k`` (a link or any other
frame of the URDF) with a fixed tool offset ``T_ee_tool``: the plan's gripper frame (its origin at
finger 1's contact, ``z`` the outward surface normal, ``x`` towards the palm) expressed in the
end-effector frame.

Joints
------
A gripper's chain is every movable joint from the root to its end-effector frame, in root-to-tip
order. Joints on both chains (a torso) are *shared*: they are held fixed at their rest value
during a plan, as are the joints on neither chain (a head, the fingers). The rest value of a joint
is 0 clipped into its limits. Only one-degree-of-freedom joints (revolute, prismatic) can be on a
chain; a continuous joint or a floating base is refused.
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dmgplan.errors import InputError
from dmgplan.geometry.frames import rotation_from_rpy

PIN_HINT = "pip install 'dmgplan[robot]'"


def require_pinocchio():
    """Import and return pinocchio, or raise :class:`InputError` naming the extra."""
    try:
        import pinocchio
    except ImportError:
        raise InputError(f"robot kinematics need pinocchio, which is not installed: {PIN_HINT}") from None
    return pinocchio


rpy_matrix = rotation_from_rpy
"""Rotation of URDF angles ``(R, P, Y)`` (rad): ``Rz(Y) @ Ry(P) @ Rx(R)``; shape (3, 3)."""


def xyz_rpy_matrix(xyzrpy: Sequence[float]) -> np.ndarray:
    """4x4 transform of ``X Y Z R P Y`` (m, rad, URDF convention)."""
    v = np.asarray(xyzrpy, dtype=float).reshape(-1)
    if v.size != 6 or not np.all(np.isfinite(v)):
        raise InputError(f"a tool offset is 6 finite numbers X Y Z R P Y (m, rad), got {v.tolist()}")
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(v[3:])
    T[:3, 3] = v[:3]
    return T


def _check_xml(data: bytes, source) -> None:
    """Refuse a file that is not XML with a ``<robot>`` root (before the URDF parser prints its own errors)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(f"{source} is not a valid URDF (XML error: {exc}); give a robot description file",
                         param="urdf") from None
    if root.tag != "robot":
        raise InputError(f"{source} is not a URDF (its root element is <{root.tag}>, not <robot>)", param="urdf")


@contextlib.contextmanager
def _quiet_stderr():
    """Silence file descriptor 2 (the C++ URDF parser writes its diagnostics there)."""
    import os
    import sys

    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(null)


@dataclass(frozen=True)
class Chain:
    """The joints that move one gripper.

    Attributes
    ----------
    gripper : int
        1 or 2.
    frame : str
        End-effector frame name.
    joints : tuple of str
        Every movable joint from the root to ``frame`` that is not shared, root to tip.
    idx : ndarray of int, shape (n,)
        Their indices in the configuration vector.
    lower, upper, velocity : ndarray, shape (n,)
        Position limits (rad or m) and velocity limits (rad/s or m/s) from the URDF.
    """

    gripper: int
    frame: str
    joints: tuple[str, ...]
    idx: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def margin(self, q_arm: np.ndarray) -> np.ndarray:
        """Distance of each joint to its nearer limit, shape (..., n) (negative outside)."""
        return np.minimum(q_arm - self.lower, self.upper - q_arm)


class RobotModel:
    """A URDF loaded for two grippers (see the module docstring).

    Parameters
    ----------
    urdf : str or Path
        The URDF file.
    ee : (str, str)
        End-effector frames of gripper 1 and 2.
    tools : (ndarray (4, 4), ndarray (4, 4))
        Tool offsets ``T_ee_tool`` of gripper 1 and 2.
    name : str, optional
        The robot's name (default the URDF's ``<robot name>``).

    Raises
    ------
    InputError
        pinocchio missing, the file unreadable or not a URDF, an unknown frame, both grippers on one
        frame, a chain with a joint that is not one-degree-of-freedom, a chain without joints.
    """

    def __init__(self, urdf, ee: Sequence[str], tools: Sequence[np.ndarray], name: str | None = None):
        pin = self.pin = require_pinocchio()
        self.urdf = Path(urdf).resolve()
        if not self.urdf.is_file():
            raise InputError(f"URDF {urdf} not found; give an existing .urdf file", param="urdf")
        data = self.urdf.read_bytes()
        self.sha256 = hashlib.sha256(data).hexdigest()
        _check_xml(data, urdf)
        try:
            with _quiet_stderr():
                self.model = pin.buildModelFromUrdf(str(self.urdf))
        except (RuntimeError, ValueError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unreadable"
            raise InputError(f"{urdf} is not a valid URDF ({first}); give a robot description file", param="urdf") from None
        self.name = name or self.model.name
        self.root = self.model.frames[1].name if len(self.model.frames) > 1 else "universe"
        if len(ee) != 2 or ee[0] == ee[1]:
            raise InputError(f"two different end-effector frames are needed, got {list(ee)}", param="ee")
        self.ee = tuple(str(e) for e in ee)
        self.tools = tuple(np.asarray(T, dtype=float) for T in tools)
        fids = [self._frame_id(f) for f in self.ee]
        self.tool_ids = tuple(self._add_tool_frame(k + 1, fids[k], self.tools[k]) for k in (0, 1))
        self.data = self.model.createData()
        self.rest = self._rest()
        self.chains, self.shared = self._chains(fids)

    # ------------------------------------------------------------------ set-up
    def _frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            body = self.model.frames[0].type.__class__.BODY
            links = [f.name for f in self.model.frames if f.type == body]
            hint = ", ".join(links[-6:])
            raise InputError(f"frame {name!r} is not in {self.urdf.name} (its last frames: {hint})", param="ee")
        return int(self.model.getFrameId(name))

    def _add_tool_frame(self, k: int, fid: int, T: np.ndarray) -> int:
        pin = require_pinocchio()
        f = self.model.frames[fid]
        placement = f.placement * pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        return int(self.model.addFrame(pin.Frame(f"dmgplan_tool_{k}", f.parentJoint, fid, placement,
                                                 pin.FrameType.OP_FRAME)))

    def _rest(self) -> np.ndarray:
        m = self.model
        q = np.zeros(m.nq)
        lo, hi = np.asarray(m.lowerPositionLimit, float), np.asarray(m.upperPositionLimit, float)
        ok = np.isfinite(lo) & np.isfinite(hi) & (lo <= hi)
        q[ok] = np.clip(q[ok], lo[ok], hi[ok])
        return q

    def _chain_joints(self, fid: int) -> list[int]:
        jid = int(self.model.frames[fid].parentJoint)
        return [int(j) for j in self.model.supports[jid] if int(j) > 0]

    def _chains(self, fids: Sequence[int]) -> tuple[tuple[Chain, Chain], tuple[str, ...]]:
        m = self.model
        per = [self._chain_joints(f) for f in fids]
        shared = [j for j in per[0] if j in per[1]]
        chains = []
        for k, joints in enumerate(per):
            own = [j for j in joints if j not in shared]
            for j in own:
                if m.joints[j].nq != 1 or m.joints[j].nv != 1:
                    raise InputError(f"joint {m.names[j]!r} on the chain to {self.ee[k]!r} is not revolute or prismatic "
                                     f"({m.joints[j].shortname()}); only one-degree-of-freedom joints are supported",
                                     param="urdf")
            if not own:
                raise InputError(f"no movable joint moves {self.ee[k]!r} alone; choose an end-effector frame on an arm",
                                 param="ee")
            idx = np.array([m.joints[j].idx_q for j in own], dtype=int)
            lo, hi = np.asarray(m.lowerPositionLimit, float)[idx], np.asarray(m.upperPositionLimit, float)[idx]
            vel = np.asarray(m.velocityLimit, float)[[m.joints[j].idx_v for j in own]]
            chains.append(Chain(k + 1, self.ee[k], tuple(m.names[j] for j in own), idx, lo, hi, vel))
        return (chains[0], chains[1]), tuple(m.names[j] for j in shared)

    # ------------------------------------------------------------------ kinematics
    def fixed_joints(self) -> dict[str, float]:
        """The shared joints and their held values (rad or m)."""
        return {n: float(self.rest[self.model.joints[self.model.getJointId(n)].idx_q]) for n in self.shared}

    def full_q(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """The whole configuration with gripper 1's and 2's chain values, every other joint at rest."""
        q = self.rest.copy()
        q[self.chains[0].idx] = q1
        q[self.chains[1].idx] = q2
        return q

    def tool_pose(self, q: np.ndarray, gripper: int) -> np.ndarray:
        """4x4 pose of gripper ``gripper``'s tool frame in the base frame at configuration ``q``."""
        pin = require_pinocchio()
        fid = self.tool_ids[gripper - 1]
        pin.forwardKinematics(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, fid)
        return np.asarray(M.homogeneous)

    def tool_pose_and_jacobian(self, q: np.ndarray, gripper: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool rotation (3, 3), position (3,) and the chain's Jacobian (6, n), world-aligned axes.

        The Jacobian's first three rows are the tool origin's linear velocity, the last three the
        angular velocity, both in the base frame's axes, per unit speed of each chain joint.
        """
        pin = self.pin
        fid = self.tool_ids[gripper - 1]
        chain = self.chains[gripper - 1]
        pin.computeJointJacobians(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, fid)
        J = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.asarray(M.rotation), np.asarray(M.translation), np.asarray(J)[:, chain.idx]

    def joint_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Origins (m, base frame) of every joint of both chains, the end-effectors and the tools."""
        pin = require_pinocchio()
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        out = {self.model.names[j]: np.asarray(self.data.oMi[j].translation).copy() for j in range(1, self.model.njoints)}
        for k in (0, 1):
            out[f"tool{k + 1}"] = np.asarray(self.data.oMf[self.tool_ids[k]].translation).copy()
        return out
