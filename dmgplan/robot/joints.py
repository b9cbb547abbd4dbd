"""From a plan to joint trajectories of a two-arm robot (``dmgplan joints``).

Steps: the plan's gripper poses are re-sampled (:mod:`dmgplan.robot.path`: at most 1 mm and 1 deg
apart) and put in the robot base frame with the tray pose; each gripper's poses are solved by IK
(:mod:`dmgplan.robot.ik`) only where that gripper moves, the static arm's joints being copied; the
joint path is timed within the joint limits (:mod:`dmgplan.robot.timing`); every sample's forward
kinematics is compared with the pose it must reach, and the worst errors, the smallest joint-limit
margin and the peak joint speeds are recorded. The result is a ``dmgplan.joints/1`` document.

Conventions
-----------
- ``tray_pose``: ``x y z qx qy qz qw``, the tray frame in the robot base frame (as ``dmgplan
  export``); the base frame is the URDF's root link. A pose the caller gives always wins; else, for
  the bundled robot, the ``robot`` block of the tray config the plan names (when the caller gives
  no arms either); else the robot's default (:func:`placed`). The document says which
  (``tray_pose.source``).
- ``tools``: ``X Y Z R P Y`` of each gripper's grasp frame in its end-effector frame (m, rad, URDF
  angles: ``R = Rz(Y) Ry(P) Rx(R)``).
- Gripper 1 goes with end-effector 1, gripper 2 with end-effector 2.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.robot import yumi
from dmgplan.robot.ik import ArmSolver, IkOptions, rotation_vector
from dmgplan.robot.model import RobotModel, xyz_rpy_matrix
from dmgplan.robot.path import GripperPath, resample_plan, tray_pose_matrix
from dmgplan.robot.timing import DEFAULT_ACCEL_LIMIT, peak_accelerations, peak_speeds, retime

SCHEMA = schemas.JOINTS
POS_LIMIT_M = 5e-4
"""Largest FK position error a sample may have (m)."""
ANG_LIMIT_RAD = math.radians(0.5)
"""Largest FK angle error a sample may have (rad)."""

CONVENTIONS = {
    "tray_pose": "x y z qx qy qz qw: the tray frame in the robot base frame (m, unit quaternion scalar last); "
                 "source: given, tray config (its robot block) or default (the robot's)",
    "base_frame": "the URDF's root link",
    "tool": "X Y Z R P Y: the grasp frame in the end-effector frame (m, rad), R = Rz(Y) Ry(P) Rx(R) (URDF)",
    "grasp_frame": "origin at finger 1's contact point; z = outward surface normal; x = from the contact towards "
                   "the palm; y = z cross x",
    "q": "joint positions (rad, m for prismatic joints) in the order of robot.joints",
    "plan_t": "the plan's time (s) whose gripper poses the sample reaches; t is the joint trajectory's time",
}


@dataclass(frozen=True)
class RobotSpec:
    """Which robot and how the grippers sit on it.

    Attributes
    ----------
    robot : str or None
        A bundled robot (``yumi``); None with ``urdf``.
    urdf : str or None
        A URDF file (with ``ee``).
    ee : (str, str) or None
        End-effector frames of gripper 1 and 2 (default for ``yumi``: from ``arms``).
    tools : (6 floats, 6 floats) or None
        Tool offsets ``X Y Z R P Y``; default for ``yumi`` the derived one (:mod:`dmgplan.robot.yumi`),
        for a URDF the identity.
    arms : (str, str) or None
        ``yumi``: the arm (``right`` / ``left``) of gripper 1 and 2; None: the tray config's
        (:func:`placed`), else :data:`dmgplan.robot.yumi.DEFAULT_ARMS`.
    """

    robot: str | None = "yumi"
    urdf: str | None = None
    ee: tuple[str, str] | None = None
    tools: tuple[tuple[float, ...] | None, tuple[float, ...] | None] = (None, None)
    arms: tuple[str, str] | None = None


@dataclass(frozen=True)
class JointsOptions:
    """Settings of :func:`plan_joints`: the tray pose, the acceleration limit, the IK's.

    Attributes
    ----------
    tray_pose : 7 floats or None
        ``x y z qx qy qz qw`` (m, unit quaternion scalar last); None: the tray config's placement
        (its ``robot`` block) for a bundled robot, else the robot's default (:func:`placed`).
    accel_limit : float
        rad/s^2 (m/s^2), every joint.
    ik : IkOptions
    placement : TrayPlacement or None
        Where ``tray_pose`` and the arms came from, once :func:`placed` has resolved them.
    """

    tray_pose: tuple[float, ...] | None = None
    accel_limit: float = DEFAULT_ACCEL_LIMIT
    ik: IkOptions = field(default_factory=IkOptions)
    placement: TrayPlacement | None = None


@dataclass(frozen=True)
class TrayPlacement:
    """Where a joints document's tray pose (and, for YuMi, the arms) came from.

    Attributes
    ----------
    source : str
        ``given`` (by the caller), ``tray config`` (the ``robot`` block of the tray config the plan
        names, :mod:`dmgplan.model.placement`) or ``default`` (the robot's: YuMi's
        :data:`~dmgplan.robot.yumi.DEFAULT_TRAY_POSE`, the identity for a URDF).
    config : str or None
        The tray config, for ``tray config``.
    arms : (str, str) or None
        The arms of gripper 1 and 2, when they came from that config's ``robot`` block too.
    """

    source: str
    config: str | None = None
    arms: tuple[str, str] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"source": self.source, **({"config": self.config} if self.config is not None else {}),
                **({"arms": {"1": self.arms[0], "2": self.arms[1]}} if self.arms is not None else {})}

    def note(self, pose: Sequence[float]) -> str | None:
        """What was taken from a tray config's ``robot`` block, in words (None: nothing)."""
        if self.config is None:
            return None
        parts = (["tray pose " + " ".join(f"{x:.6g}" for x in pose)] if self.source == "tray config" else []) + (
            [f"arms 1={self.arms[0]} 2={self.arms[1]}"] if self.arms is not None else [])
        return " and ".join(parts) + f" from the robot block of {_config_words(self.config)}"


def _config_words(config: str) -> str:
    """A tray config's path, or ``the bundled tray config NAME.yaml`` for one of the bundled trays."""
    from pathlib import Path

    from dmgplan.model.reader import bundled_dir

    try:
        if Path(config).resolve().parent == bundled_dir().resolve():
            return f"the bundled tray config {Path(config).name}"
    except OSError:
        pass
    return config


def placed(spec: RobotSpec, options: JointsOptions, placement=None) -> tuple[RobotSpec, JointsOptions]:
    """``spec`` and ``options`` with the tray pose and arms resolved, and where they came from recorded.

    A tray pose the caller gives always wins. Otherwise, for a bundled robot, a tray config's
    placement (``placement``: :class:`dmgplan.model.placement.RobotPlacement`, its ``robot`` block)
    gives the tray pose and the arms, unless the caller gave the arms: a placement's pose is written
    for its arms, so a caller who names either places the tray himself. A URDF's base and arms are
    not the ones a config was written for: its default is the identity pose. Resolved options are
    returned unchanged.
    """
    if options.placement is not None:
        return spec, options
    if options.tray_pose is not None:
        got = TrayPlacement("given")
        pose = tuple(float(v) for v in options.tray_pose)
    elif (spec.urdf is None and spec.arms is None and placement is not None
          and (placement.tray_pose is not None or placement.arms is not None)):
        from dmgplan.robot.path import matrix_tray_pose

        src = "tray config" if placement.tray_pose is not None else "default"
        got = TrayPlacement(src, placement.source or None, None if placement.arms is None else tuple(placement.arms))
        pose = matrix_tray_pose(placement.tray_pose) if placement.tray_pose is not None else yumi.DEFAULT_TRAY_POSE
        if placement.arms is not None:
            spec = dataclasses.replace(spec, arms=tuple(placement.arms))
    else:
        got = TrayPlacement("default")
        pose = yumi.DEFAULT_TRAY_POSE if spec.urdf is None else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    if spec.urdf is None and spec.arms is None:
        spec = dataclasses.replace(spec, arms=yumi.DEFAULT_ARMS)
    return spec, dataclasses.replace(options, tray_pose=tuple(pose), placement=got)


def plan_placement(plan: Mapping[str, Any]):
    """The robot placement (:class:`dmgplan.model.placement.RobotPlacement`) of the tray config a plan
    names (``tray.config``, else the bundled tray ``tray.name``), or None (none there, or it does not load).

    Raises
    ------
    InputError
        The config the plan names places its tray for the robot but holds another mesh than the
        plan's (``tray.mesh_sha256``): the plan is of another tray, and that placement is not its.
    """
    import hashlib

    from dmgplan.errors import DmgplanError
    from dmgplan.model.config import load_tray

    tray = plan.get("tray") or {}
    want = tray.get("mesh_sha256")
    for ref, named in ((tray.get("config"), True), (tray.get("name"), False)):
        if not isinstance(ref, str) or not ref:
            continue
        if ref.lower().endswith((".stl", ".obj", ".ply", ".off", ".glb", ".gltf")):
            return None   # a bare mesh: no config
        try:
            cfg = load_tray(ref)
            got = hashlib.sha256(cfg.mesh_path.read_bytes()).hexdigest() if want else None
        except (DmgplanError, OSError):
            continue
        if cfg.robot is None or got == want:
            return cfg.robot
        if named:
            raise InputError(f"the plan is of another tray than the one its tray config {ref} holds now (mesh sha256 "
                             f"{str(want)[:12]}, the config's {got[:12]}), so that config's robot placement is not the "
                             "plan's: give the tray pose", param="tray_pose")
        return None
    return None


def load_robot(spec: RobotSpec, plan: Mapping[str, Any] | None = None) -> tuple[RobotModel, tuple[tuple[float, ...], ...]]:
    """The :class:`RobotModel` of ``spec`` and the tool offsets (X Y Z R P Y) it uses."""
    if spec.urdf is not None:
        if spec.ee is None:
            raise InputError("a URDF needs both end-effector frames (ee1, ee2)", param="ee")
        tools = tuple(tuple(t) if t is not None else (0.0,) * 6 for t in spec.tools)
        return RobotModel(spec.urdf, spec.ee, [xyz_rpy_matrix(t) for t in tools]), tools
    if spec.robot != yumi.NAME:
        raise InputError(f"unknown robot {spec.robot!r}; the bundled robot is yumi (or give a URDF)", param="robot")
    arms = tuple(spec.arms or yumi.DEFAULT_ARMS)
    if sorted(arms) != ["left", "right"]:
        raise InputError(f"the arms of gripper 1 and 2 are right and left in some order, got {list(arms)}", param="arms")
    ee = spec.ee or (yumi.EE[arms[0]], yumi.EE[arms[1]])
    half = yumi.plan_half_width(plan or {})
    tools = tuple(tuple(t) if t is not None else yumi.tool_offset(half) for t in spec.tools)
    return RobotModel(yumi.urdf_path(), ee, [xyz_rpy_matrix(t) for t in tools], name=yumi.NAME), tools


@dataclass(frozen=True)
class JointsResult:
    """Joint trajectories of both arms for a plan (see :func:`plan_joints`).

    Attributes
    ----------
    robot : RobotModel
    tools : tuple of 6-tuples
    tray_pose : ndarray, shape (7,)
        ``x y z qx qy qz qw`` (the quaternion normalised).
    t : ndarray, shape (T,)
        Times (s).
    plan_t : ndarray, shape (T,)
        The plan's time (s) whose poses each sample reaches (``t`` is later where the joints were slowed down).
    moving : ndarray of int, shape (T,)
    q1, q2 : ndarray, shape (T, n1), (T, n2)
        Gripper 1's and 2's chain joints.
    targets : ndarray, shape (T, 2, 4, 4)
        The grasp poses in the base frame the samples reach.
    stats : dict
        ``position_error_m``, ``angle_error_rad`` (worst), ``joint_margin`` (smallest, with its
        joint), ``peak_speed`` and ``peak_speed_ratio``, ``peak_acceleration``, ``ik_time_s``.
    plan_meta : dict
    """

    robot: RobotModel
    tools: tuple
    tray_pose: np.ndarray
    t: np.ndarray
    plan_t: np.ndarray
    moving: np.ndarray
    q1: np.ndarray
    q2: np.ndarray
    targets: np.ndarray
    stats: dict
    plan_meta: dict
    placement: TrayPlacement = field(default_factory=lambda: TrayPlacement("given"))
    """Where the tray pose came from."""

    def placement_note(self) -> str | None:
        """What was taken from the tray config's ``robot`` block, in words (None: nothing)."""
        return self.placement.note(self.tray_pose)

    def __len__(self) -> int:
        return len(self.t)

    def to_dict(self) -> dict[str, Any]:
        """The ``dmgplan.joints/1`` document."""
        r = self.robot
        return {
            "schema": SCHEMA,
            "robot": {
                "name": r.name, "urdf": str(r.urdf), "sha256": r.sha256, "base_frame": r.root,
                "ee": {"1": r.ee[0], "2": r.ee[1]},
                "tools": {str(k + 1): [_r(v) for v in self.tools[k]] for k in (0, 1)},
                "joints": {str(k + 1): list(r.chains[k].joints) for k in (0, 1)},
                "fixed_joints": {n: _r(v) for n, v in r.fixed_joints().items()},
                "limits": {str(k + 1): {"lower": _rl(r.chains[k].lower), "upper": _rl(r.chains[k].upper),
                                        "velocity": _rl(r.chains[k].velocity)} for k in (0, 1)},
                "accel_limit": _r(self.stats["accel_limit"]),
            },
            "tray_pose": {"position": _rl(self.tray_pose[:3]), "quaternion": _rl(self.tray_pose[3:]),
                          **self.placement.to_dict()},
            "conventions": dict(CONVENTIONS),
            "plan": dict(self.plan_meta),
            "quality": {k: v for k, v in self.stats.items() if k != "accel_limit"},
            "samples": [{"t": _r(self.t[i]), "plan_t": _r(self.plan_t[i]), "moving": int(self.moving[i]),
                         "q1": _rl(self.q1[i]), "q2": _rl(self.q2[i])} for i in range(len(self.t))],
        }


def _r(x: float) -> float:
    v = float(x)
    if not math.isfinite(v):
        return v
    return 0.0 if abs(v) < 1e-12 else float(f"{v:.12g}")


def _rl(a) -> list[float]:
    return [_r(v) for v in np.asarray(a, float).reshape(-1)]


def plan_meta(plan: Mapping[str, Any]) -> dict[str, Any]:
    """What identifies the plan a joints document was made from."""
    tray = plan.get("tray") or {}
    return {"tray": tray.get("name"), "tray_config": tray.get("config"), "mesh_sha256": tray.get("mesh_sha256"),
            "dmg": (plan.get("dmg") or {}).get("identity"), "order": plan.get("order"),
            "samples": len(((plan.get("trajectory") or {}).get("samples")) or []),
            "objects": list(plan.get("objects") or []),
            "duration_s": (plan.get("trajectory") or {}).get("duration_s")}


def _describe(T: np.ndarray) -> str:
    p = T[:3, 3]
    return f"position ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m"


def solve_arm(robot: RobotModel, path: GripperPath, targets: np.ndarray, gripper: int,
              q_full: np.ndarray, opt: IkOptions) -> np.ndarray:
    """One gripper's chain values at every sample (T, n): IK where it moves, copies elsewhere.

    Raises
    ------
    InfeasibleError
        A pose without IK solution or where the solution would jump: names the gripper, the plan
        sample, the pose and the residual.
    """
    sel = [0] + [i for i in range(1, len(path)) if path.moving[i] == gripper]
    solver = ArmSolver(robot, gripper, opt)
    qs, fail = solver.track(q_full, [targets[i, gripper - 1] for i in sel])
    if qs is None:
        i = sel[fail.index]
        raise InfeasibleError(
            f"gripper {gripper} ({robot.ee[gripper - 1]}) cannot reach trajectory sample {int(path.plan_index[i])} "
            f"(t = {path.t[i]:.3f} s, {_describe(targets[i, gripper - 1])} in {robot.root}): {fail.reason}, residual "
            f"{fail.position_error * 1e3:.2f} mm, {math.degrees(fail.angle_error):.2f} deg; move the tray (tray pose) "
            "or choose other targets")
    out = np.empty((len(path), len(qs[0])))
    j = 0
    for i in range(len(path)):
        if j + 1 < len(sel) and sel[j + 1] == i:
            j += 1
        out[i] = qs[j]
    return out


def fk_errors(robot: RobotModel, q1: np.ndarray, q2: np.ndarray, targets: np.ndarray) -> tuple[float, float]:
    """Worst position (m) and angle (rad) error of both tools over all samples."""
    ep = ea = 0.0
    for i in range(len(q1)):
        q = robot.full_q(q1[i], q2[i])
        for k in (1, 2):
            M = robot.tool_pose(q, k)
            T = targets[i, k - 1]
            ep = max(ep, float(np.linalg.norm(M[:3, 3] - T[:3, 3])))
            ea = max(ea, float(np.linalg.norm(rotation_vector(T[:3, :3] @ M[:3, :3].T))))
    return ep, ea


def _stats(robot: RobotModel, t, q1, q2, errs, accel, ik_time) -> dict[str, Any]:
    margins = [robot.chains[k].margin(q) for k, q in ((0, q1), (1, q2))]
    k = int(np.argmin([np.min(m) for m in margins]))
    j = int(np.argmin(np.min(margins[k], axis=0)))
    speeds = [peak_speeds(t, q) for q in (q1, q2)]
    ratio = max(float(np.max(s / robot.chains[k].velocity)) for k, s in enumerate(speeds))
    return {
        "position_error_m": _r(errs[0]), "angle_error_rad": _r(errs[1]),
        "joint_margin": {"value": _r(np.min(margins[k])), "joint": robot.chains[k].joints[j]},
        "peak_speed": {"1": _rl(speeds[0]), "2": _rl(speeds[1])}, "peak_speed_ratio": _r(ratio),
        "peak_acceleration": _r(max(float(np.max(peak_accelerations(t, q))) for q in (q1, q2))),
        "accel_limit": accel, "ik_time_s": _r(ik_time),
        "ik_per_sample_time_s": _r(ik_time / max(len(t), 1)),
    }


def plan_joints(plan: Mapping[str, Any], spec: RobotSpec | None = None, options: JointsOptions | None = None,
                robot: tuple[RobotModel, tuple] | None = None, source: str = "plan") -> JointsResult:
    """Joint trajectories of both arms that carry out ``plan`` (see the module docstring).

    Parameters
    ----------
    plan : mapping
        A ``dmgplan.plan/1`` document.
    spec : RobotSpec, optional
        The robot (default the bundled YuMi, gripper 1 on the right arm).
    options : JointsOptions, optional
        The tray pose (default: for the bundled YuMi the placement of the tray config the plan names,
        its ``robot`` block, else :data:`dmgplan.robot.yumi.DEFAULT_TRAY_POSE`; the identity for a
        URDF; see :func:`placed`), the acceleration limit, the IK settings.
    robot : (RobotModel, tools), optional
        An already loaded robot (from :func:`load_robot`), to solve many plans with one model (its
        arms are fixed: a tray config's placement is not looked up).

    Raises
    ------
    InputError
        A malformed plan, a bad URDF or frame, a bad tray pose or tool offset.
    InfeasibleError
        A sample no IK solution reaches within 0.5 mm and 0.5 deg (nothing is returned).
    """
    spec = spec or RobotSpec()
    opt = options or JointsOptions()
    if opt.placement is None:
        if robot is not None and robot[0].name != yumi.NAME and spec.urdf is None:
            spec = dataclasses.replace(spec, robot=None, urdf=str(robot[0].urdf))
        needs_config = robot is None and spec.urdf is None and opt.tray_pose is None and spec.arms is None
        spec, opt = placed(spec, opt, plan_placement(plan) if needs_config else None)
    model, tools = robot if robot is not None else load_robot(spec, plan)
    pose = np.asarray(opt.tray_pose, float)
    T_bt = tray_pose_matrix(pose)
    pose = pose.copy()
    pose[3:] /= np.linalg.norm(pose[3:])
    path = resample_plan(plan, source)
    targets = path.in_base(T_bt)
    t0 = time.perf_counter()
    q = model.rest.copy()
    q1 = solve_arm(model, path, targets, 1, q, opt.ik)
    q2 = solve_arm(model, path, targets, 2, q, opt.ik)
    ik_time = time.perf_counter() - t0
    errs = fk_errors(model, q1, q2, targets)
    if errs[0] > POS_LIMIT_M or errs[1] > ANG_LIMIT_RAD:
        raise InfeasibleError(f"the joint path misses a pose by {errs[0] * 1e3:.3f} mm, {math.degrees(errs[1]):.3f} deg "
                              "(limit 0.5 mm, 0.5 deg); move the tray (tray pose)")
    vmax = np.concatenate([model.chains[0].velocity, model.chains[1].velocity])
    t = retime(path.t, path.moving, np.hstack([q1, q2]), vmax, opt.accel_limit)
    stats = _stats(model, t, q1, q2, errs, opt.accel_limit, ik_time)
    return JointsResult(model, tools, pose, t, path.t, path.moving, q1, q2, targets, stats, plan_meta(plan),
                        opt.placement)


def model_from_document(doc: Mapping[str, Any]) -> RobotModel:
    """The :class:`RobotModel` a ``dmgplan.joints/1`` document was made with (its URDF, frames, tools).

    Raises
    ------
    InputError
        The URDF is gone or is not the one the document records (sha256).
    """
    r = doc["robot"]
    model = RobotModel(r["urdf"], (r["ee"]["1"], r["ee"]["2"]), [xyz_rpy_matrix(r["tools"][k]) for k in ("1", "2")],
                       name=r["name"])
    if model.sha256 != r["sha256"]:
        raise InputError(f"the URDF {r['urdf']} is not the one this joints document was made with (sha256 "
                         f"{model.sha256[:12]}, recorded {str(r['sha256'])[:12]})", param="urdf")
    return model


def chain_points(model: RobotModel, q1: np.ndarray, q2: np.ndarray) -> list[np.ndarray]:
    """Each arm as a polyline (k, 3) (m, base frame): its chain's joint origins, root to tip, then the tool."""
    pts = model.joint_positions(model.full_q(q1, q2))
    out = []
    for k in (0, 1):
        names = list(model.shared) + list(model.chains[k].joints)
        out.append(np.array([pts[n] for n in names] + [pts[f"tool{k + 1}"]]))
    return out


def tool_from_text(values: Sequence[float] | None) -> tuple[float, ...] | None:
    """A tool offset from 6 numbers (None stays None); checks they are finite."""
    if values is None:
        return None
    xyz_rpy_matrix(values)
    return tuple(float(v) for v in values)
