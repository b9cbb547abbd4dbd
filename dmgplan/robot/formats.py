"""Joint trajectories as CSV and as ROS 2 bags, for replay on a robot.

CSV: ``#`` comment lines (robot, URDF, tray pose, units, the joints held fixed: on both chains), then a header ``t,moving,<joints of
gripper 1>,<joints of gripper 2>`` and one row per sample (s, 1|2, rad or m).

Bags (``bag2``: sqlite3 storage, ``mcap``: mcap storage; written with ``rosbags``, the ``ros``
extra): one ``trajectory_msgs/msg/JointTrajectory`` message per arm, on :data:`TOPICS`, each the
whole motion of that arm: its joint names and one point per sample with ``positions`` (rad or m),
``velocities`` (finite differences, zero at both ends) and ``time_from_start``.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import InputError

FORMATS = ("json", "csv", "bag2", "mcap")
TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
TOPICS = ("/gripper1/joint_trajectory", "/gripper2/joint_trajectory")


def _num(x: float) -> str:
    x = float(x)
    return "0" if abs(x) < 1e-12 else f"{x:.12g}"


def joints_csv(doc: dict[str, Any]) -> str:
    """A ``dmgplan.joints/1`` document as CSV text (see the module docstring)."""
    r = doc["robot"]
    tp = doc["tray_pose"]
    lines = [f"# dmgplan.joints/1 robot {r['name']} urdf {r['urdf']} sha256 {r['sha256']}",
             f"# base frame {r['base_frame']}; ee 1 {r['ee']['1']}, ee 2 {r['ee']['2']}",
             f"# tray pose {' '.join(_num(v) for v in tp['position'] + tp['quaternion'])} (x y z qx qy qz qw)"
             + _pose_source(tp),
             "# t in s; joints in rad (m for prismatic joints)"]
    fixed = r.get("fixed_joints") or {}
    if fixed:
        lines.append("# held fixed (on both chains): " + ", ".join(f"{n} = {_num(v)}" for n, v in fixed.items()))
    lines.append(",".join(["t", "moving", *r["joints"]["1"], *r["joints"]["2"]]))
    for s in doc["samples"]:
        lines.append(",".join([_num(s["t"]), str(int(s["moving"])), *map(_num, s["q1"]), *map(_num, s["q2"])]))
    return "\n".join(lines) + "\n"


def _pose_source(tp: dict[str, Any]) -> str:
    src = tp.get("source")
    if src is None:
        return ""
    return f"; {src}" + (f" {tp['config']}" if tp.get("config") else "")


def _velocities(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    v = np.zeros_like(q)
    if len(t) > 2:
        dt = t[2:] - t[:-2]
        v[1:-1] = np.where(dt[:, None] > 0, (q[2:] - q[:-2]) / np.where(dt > 0, dt, 1.0)[:, None], 0.0)
    return v


def _message(ts, names: list[str], t: np.ndarray, q: np.ndarray, frame: str):
    T = ts.types
    Dur, Time = T["builtin_interfaces/msg/Duration"], T["builtin_interfaces/msg/Time"]
    Point = T["trajectory_msgs/msg/JointTrajectoryPoint"]
    v = _velocities(t, q)
    points = []
    for i in range(len(t)):
        ns = int(round(float(t[i]) * 1e9))
        points.append(Point(positions=q[i].astype(np.float64), velocities=v[i].astype(np.float64),
                            accelerations=np.zeros(0), effort=np.zeros(0),
                            time_from_start=Dur(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
    hdr = T["std_msgs/msg/Header"](stamp=Time(sec=0, nanosec=0), frame_id=frame)
    return T[TRAJECTORY_TYPE](header=hdr, joint_names=list(names), points=points)


def write_joints_bag(path: str | os.PathLike, doc: dict[str, Any], storage: str = "sqlite3") -> Path:
    """Write both arms' trajectories as a new ROS 2 bag folder (atomically: built beside it, renamed).

    Raises
    ------
    InputError
        rosbags missing, an unknown storage, ``path`` exists.
    """
    from dmgplan.estimation.bags import require_rosbags

    require_rosbags()
    if storage not in ("sqlite3", "mcap"):
        raise InputError(f"a joints bag is sqlite3 (bag2) or mcap, got {storage!r}")
    path = Path(path)
    if path.exists():
        raise InputError(f"{path} exists; a bag is written to a new folder", param="out")
    if not (path.parent if str(path.parent) else Path(".")).is_dir():
        raise InputError(f"cannot write {path}: its folder does not exist", param="out")
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    t = np.array([s["t"] for s in doc["samples"]], float)
    scratch = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir()
    try:
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        with Writer(scratch / path.name, version=9, storage_plugin=plugin) as w:
            for k, topic in zip(("1", "2"), TOPICS):
                q = np.array([s[f"q{k}"] for s in doc["samples"]], float)
                conn = w.add_connection(topic, TRAJECTORY_TYPE, typestore=ts)
                msg = _message(ts, doc["robot"]["joints"][k], t, q, doc["robot"]["base_frame"])
                w.write(conn, 0, ts.serialize_cdr(msg, TRAJECTORY_TYPE))
        os.replace(scratch / path.name, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return path
