"""A 3-D recording of a plan for the rerun viewer: ``dmgplan show plan.json --out plan.rrd [--joints joints.json]``.

Needs ``rerun-sdk`` (the ``rerun`` extra). Entities (``rerun`` paths), on the timeline ``t`` (s,
the plan's time; with joints, the joint trajectory's time):

- ``world/tray``: the tray mesh (static), ``world/objects``: the objects' boxes (static);
- ``world/gripper1``, ``world/gripper2``: each gripper's boxes (its model in ``trays/grippers``) in
  its grasp frame, moved with the plan's poses;
- ``world/arm1``, ``world/arm2`` (with ``--joints``): each arm as a line strip through its URDF joint
  origins, and the scene in the robot base frame (the joints document's tray pose); without joints
  the scene is in the tray frame;
- ``wrench/force1``, ``wrench/force2`` (N) and ``wrench/torque`` (N m, each arm carries the same
  torque magnitude): the plan's wrench profile as time series.

Open with ``rerun plan.rrd``. The file is written beside its name and renamed (atomic).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.jsonio import read_json
from dmgplan.errors import InputError
from dmgplan.io.documents import both_grippers, load_tray_for, plan_view

RERUN_HINT = "pip install 'dmgplan[rerun]'"


def require_rerun():
    """Import and return ``rerun``, or raise :class:`InputError` naming the extra."""
    try:
        import rerun
    except ImportError:
        raise InputError(f"rerun recordings need rerun-sdk, which is not installed: {RERUN_HINT}") from None
    return rerun


def _poses(plan) -> tuple[np.ndarray, np.ndarray]:
    """Plan sample times (T,) and both grippers' 4x4 poses (T, 2, 4, 4), tray frame."""
    from dmgplan.geometry.frames import gripper_rotation

    t, _moving, pos, nrm, ang = both_grippers(plan)
    T = np.tile(np.eye(4), (len(t), 2, 1, 1))
    T[..., :3, :3] = gripper_rotation(nrm, ang)
    T[..., :3, 3] = pos
    return t, T


def _log_static(rec, rr, plan, tray, T_bt: np.ndarray) -> None:
    if tray is not None:
        m = tray.mesh.mesh
        v = np.asarray(m.vertices) @ T_bt[:3, :3].T + T_bt[:3, 3]
        rec.log("world/tray", rr.Mesh3D(vertex_positions=v, triangle_indices=np.asarray(m.faces),
                                        albedo_factor=[0.75, 0.75, 0.75, 1.0]), static=True)
    boxes = [o.get("geometry") or {} for o in plan.get("objects") or []]
    boxes = [g for g in boxes if g.get("type") == "box"]
    if boxes:
        c = np.array([g["center"] for g in boxes], float) @ T_bt[:3, :3].T + T_bt[:3, 3]
        rec.log("world/objects", rr.Boxes3D(centers=c, half_sizes=np.array([g["size"] for g in boxes], float) / 2,
                                            quaternions=[_quat(T_bt[:3, :3])] * len(boxes)), static=True)


def _quat(R: np.ndarray) -> list[float]:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat().tolist()


def _log_grippers(rec, rr, plan, tray, T_bt, times_map) -> None:
    t, T = _poses(plan)
    width = 2 * abs(float(np.dot(np.subtract(plan["start"]["1"]["position"], plan["start"]["1"].get(
        "grasp_point", plan["start"]["1"]["position"])), plan["start"]["1"]["normal"])))
    boxes = tray.config.gripper.boxes_at(width) if tray is not None else []
    centers = np.array([c for _, c, _ in boxes]) if boxes else np.zeros((0, 3))
    halves = np.array([s / 2 for _, _, s in boxes]) if boxes else np.zeros((0, 3))
    colors = {1: [31, 119, 180], 2: [255, 127, 14]}
    for i in range(len(t)):
        rec.set_time("t", duration=float(times_map(t[i])))
        for g in (1, 2):
            M = T_bt @ T[i, g - 1]
            rec.log(f"world/gripper{g}", rr.Transform3D(translation=M[:3, 3], mat3x3=M[:3, :3]))
            if len(centers):
                rec.log(f"world/gripper{g}", rr.Boxes3D(centers=centers, half_sizes=halves, colors=colors[g]))


def _log_wrench(rec, rr, plan, times_map) -> None:
    prof = plan.get("wrench_profile") or {}
    tt = prof.get("t") or [s["t"] for s in plan["trajectory"]["samples"]]
    f, tau = prof.get("force_N"), prof.get("torque_Nm")
    for i, ti in enumerate(tt):
        rec.set_time("t", duration=float(times_map(ti)))
        for name, v in (("force", f), ("torque", tau)):
            if v is None or i >= len(v):
                continue
            if isinstance(v[i], list):
                for g in (1, 2):
                    rec.log(f"wrench/{name}{g}", rr.Scalars(float(v[i][g - 1])))
            else:
                rec.log(f"wrench/{name}", rr.Scalars(float(v[i])))


def _log_arms(rec, rr, joints) -> None:
    from dmgplan.robot.joints import chain_points, model_from_document

    model = model_from_document(joints)
    colors = {1: [31, 119, 180], 2: [255, 127, 14]}
    for s in joints["samples"]:
        rec.set_time("t", duration=float(s["t"]))
        arms = chain_points(model, np.asarray(s["q1"], float), np.asarray(s["q2"], float))
        for g, pl in enumerate(arms, start=1):
            rec.log(f"world/arm{g}", rr.LineStrips3D([pl], colors=colors[g], radii=0.006))


def record(plan: dict[str, Any], out: str | Path, tray=None, joints: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write the rerun recording of a plan (and its joints); a summary dict."""
    rr = require_rerun()
    T_bt = np.eye(4)
    times_map = float
    if joints is not None:
        if joints.get("schema") != "dmgplan.joints/1":
            raise InputError(f"the arms come from a joints document (dmgplan.joints/1), got schema {joints.get('schema')!r}",
                             param="joints")
        from dmgplan.robot.path import tray_pose_matrix

        tp = joints["tray_pose"]
        T_bt = tray_pose_matrix(list(tp["position"]) + list(tp["quaternion"]))
        if not all("plan_t" in s for s in joints["samples"]):
            raise InputError("the joints document's samples have no plan_t; re-run dmgplan joints")
        pt = np.array([s["plan_t"] for s in joints["samples"]], float)
        jt = np.array([s["t"] for s in joints["samples"]], float)

        def times_map(x):
            return float(np.interp(x, pt, jt))
    out = Path(out)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    rec = rr.RecordingStream("dmgplan")
    rec.save(str(tmp))
    _log_static(rec, rr, plan, tray, T_bt)
    _log_grippers(rec, rr, plan, tray, T_bt, times_map)
    _log_wrench(rec, rr, plan, times_map)
    if joints is not None:
        _log_arms(rec, rr, joints)
    rec.flush()
    rec.disconnect()
    os.replace(tmp, out)
    return {"kind": "plan", "out": str(out), "bytes": out.stat().st_size, "arms": joints is not None}


def record_file(source: str | Path, out: str | Path, tray: str | Path | None = None,
                joints: str | Path | None = None) -> dict[str, Any]:
    """What ``dmgplan show PLAN --out plan.rrd [--joints J]`` does."""
    doc = read_json(source)
    plan = plan_view(doc, str(source))
    j = read_json(joints) if joints is not None else None
    return record(plan, out, load_tray_for(doc.get("tray"), tray), j)
