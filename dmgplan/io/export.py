"""Robot-frame output: gripper poses in the robot base frame (CSV, YAML) and DMGs as glTF (GLB).

Gripper poses
-------------
A plan (``dmgplan.plan/1``) gives, per trajectory sample, the moving gripper's contact point and
orientation angle in the tray frame. :func:`plan_poses` turns them into the full pose of *both*
grippers at every sample (the other gripper holds where it last stopped), expressed in the robot's
base frame given the tray's pose there (as the paper got from AprilTags):

``T_base_gripper = T_base_tray @ T_tray_gripper``

with ``T_tray_gripper`` the gripper frame of docs/dmg.md (docs/frames.md): origin at finger 1's
contact point, rotation ``gripper_rotation(n, theta)`` whose columns are the gripper's ``x``
(from the contact towards the palm), ``y = z x x`` and ``z`` (the outward surface normal ``n``).
Quaternions are ``(qx, qy, qz, qw)``, unit, with ``qw >= 0``. Positions are in metres.

The tray pose is ``x y z qx qy qz qw`` (m; quaternion of the rotation from the tray frame to the
base frame); the identity (the default) leaves the poses in the tray frame.

GLB
---
:func:`dmg_scene` builds a trimesh scene of a DMG: the tray mesh, one small sphere per node
(coloured by component, one mesh per component), each node's arc as a flat fan in its tangent plane
and the edges as lines; :func:`export_glb` writes it as binary glTF for any 3D viewer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.core.imports import import_whole
from dmgplan.core.jsonio import atomic_write, read_json
from dmgplan.errors import InputError
from dmgplan.geometry.arcs import arc_length
from dmgplan.geometry.frames import approach_direction, gripper_rotation, quaternion_from_matrix
from dmgplan.io.documents import both_grippers

POSES_SCHEMA = schemas.POSES
DMG_SCHEMA = schemas.DMG
FORMATS = ("csv", "yaml", "glb")

IDENTITY_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)

FRAME_NOTE = ("gripper frame (docs/dmg.md): origin at finger 1's contact point; z = outward surface normal; "
              "x = from the contact towards the palm; y = z cross x; quaternion qx qy qz qw (qw >= 0)")

CSV_COLUMNS = ["t", "moving",
               "p1x", "p1y", "p1z", "q1x", "q1y", "q1z", "q1w",
               "p2x", "p2y", "p2z", "q2x", "q2y", "q2z", "q2w"]
"""Columns of the CSV: time (s), the moving gripper, then position (m) and quaternion of gripper 1 and 2."""


# ---------------------------------------------------------------------------- tray pose
def pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """4x4 homogeneous transform of a pose ``x y z qx qy qz qw``.

    Parameters
    ----------
    pose : sequence of 7 floats
        Position (m) and quaternion (scalar last). A quaternion whose norm is within 1 % of 1 is
        normalised (rounded input such as ``0 0 0.707 0.707`` is fine).

    Returns
    -------
    ndarray, shape (4, 4)

    Raises
    ------
    InputError
        Not 7 finite numbers, or a quaternion far from unit norm.
    """
    from scipy.spatial.transform import Rotation

    v = np.asarray(pose, dtype=float).reshape(-1)
    if v.size != 7 or not np.all(np.isfinite(v)):
        raise InputError(f"a pose is 7 finite numbers x y z qx qy qz qw (m, quaternion scalar last), got {v.tolist()}")
    q = v[3:]
    nq = float(np.linalg.norm(q))
    if abs(nq - 1.0) > 0.01:
        raise InputError(f"the pose's quaternion (qx qy qz qw) = {q.tolist()} has norm {nq:.4g}; it must be a unit "
                         "quaternion (scalar last, e.g. 0 0 0 1 for no rotation)")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(q / nq).as_matrix()
    T[:3, 3] = v[:3]
    return T


# ---------------------------------------------------------------------------- poses from a plan
@dataclass
class PoseTable:
    """Poses of both grippers at every trajectory sample.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Time (s).
    moving : ndarray of int, shape (T,)
        The gripper that moves at that sample.
    positions : ndarray, shape (T, 2, 3)
        Gripper frame origins (finger 1's contact point) of gripper 1 and 2 (m, output frame).
    rotations : ndarray, shape (T, 2, 3, 3)
        Gripper frame axes (columns x, y, z) in the output frame.
    quaternions : ndarray, shape (T, 2, 4)
        The same as unit quaternions ``(qx, qy, qz, qw)``, ``qw >= 0``.
    tray_positions : ndarray, shape (T, 2, 3)
        The contact points in the tray frame (m), as in the plan.
    tray_pose : ndarray, shape (7,)
        The tray's pose in the output (base) frame used.
    """

    t: np.ndarray
    moving: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    quaternions: np.ndarray
    tray_positions: np.ndarray
    tray_pose: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def _check_plan(plan: Any, source: str) -> dict[str, Any]:
    from dmgplan.io.documents import plan_view

    plan = plan_view(plan, source)
    try:
        samples = plan["trajectory"]["samples"]
        start = {g: plan["start"][str(g)] for g in (1, 2)}
        plan.targets["1"], plan.targets["2"]
    except (KeyError, TypeError) as exc:
        raise InputError(f"{source}: malformed plan ({exc} missing); re-run 'dmgplan balance'") from None
    if not samples:
        raise InputError(f"{source}: the plan's trajectory has no samples")
    for g, s in start.items():
        for k in ("position", "normal", "angle"):
            if k not in s:
                raise InputError(f"{source}: start grasp of gripper {g} has no {k!r}")
    return plan


def _sample_normals(plan: Mapping[str, Any], tray=None) -> list[np.ndarray | None]:
    """The surface normal at each sample's moving contact.

    Taken from the sample when it records one; otherwise the gripper's start normal when its start
    and target normals agree (a flat face: the usual tray); otherwise from the tray mesh (the normal
    of the face nearest the contact), which needs ``tray``.
    """
    samples = plan["trajectory"]["samples"]
    out: list[np.ndarray | None] = []
    for s in samples:
        if "normal" in s:
            out.append(np.asarray(s["normal"], float))
            continue
        g = str(int(s["gripper"]))
        n0 = np.asarray(plan["start"][g]["normal"], float)
        n1 = np.asarray(plan.targets[g]["normal"], float)
        if np.allclose(n0, n1, atol=1e-9):
            out.append(n0)
            continue
        if tray is None:
            from dmgplan.io.documents import load_tray_for

            tray = load_tray_for(plan.get("tray"))
        if tray is None:
            raise InputError(f"gripper {g}'s start and target normals differ ({n0.tolist()} vs {n1.tolist()}) and the "
                             "plan's samples record no normal: give the tray to take the normals from its mesh", param="tray")
        n = _nearest_face_normal(tray, np.asarray(s["position"], float))
        out.append(n if n @ n0 >= -0.5 else n0)
    return out


def _nearest_face_normal(tray, point: np.ndarray) -> np.ndarray:
    """Outward normal of the tray mesh's triangle nearest ``point`` (m)."""
    import_whole("trimesh")
    from trimesh.triangles import closest_point

    m = tray.mesh.mesh
    tris = np.asarray(m.triangles)
    lo, hi = tris.min(axis=1), tris.max(axis=1)
    pad = 1e-3
    near = np.flatnonzero(np.all((point >= lo - pad) & (point <= hi + pad), axis=1))
    if near.size == 0:
        near = np.arange(len(tris))
    cp = closest_point(tris[near], np.tile(point, (near.size, 1)))
    return np.asarray(m.face_normals)[near[int(np.argmin(np.linalg.norm(cp - point, axis=1)))]]


def plan_poses(plan: Mapping[str, Any] | str | Path, tray_pose: Sequence[float] | None = None, tray=None,
               source: str = "plan") -> PoseTable:
    """Both grippers' poses at every trajectory sample of a plan, in the robot base frame.

    Parameters
    ----------
    plan : dict, str or Path
        A ``dmgplan.plan/1`` plan (dict or JSON file).
    tray_pose : sequence of 7 floats, optional
        The tray's pose in the base frame, ``x y z qx qy qz qw`` (default identity: tray frame).
    tray : Tray, optional
        Only needed when a gripper moves between faces of different normals (see
        :func:`_sample_normals`).
    source : str
        Name used in error messages.

    Returns
    -------
    PoseTable
        ``positions = R_bt p + t_bt`` and ``rotations = R_bt gripper_rotation(n, theta)`` per
        gripper and sample.
    """
    if isinstance(plan, (str, Path)):
        source = str(plan)
        plan = read_json(plan)
    plan = _check_plan(plan, source)
    pose = np.asarray(IDENTITY_POSE if tray_pose is None else tray_pose, float)
    T = pose_matrix(pose)
    pose[3:] /= np.linalg.norm(pose[3:])
    normals = _sample_normals(plan, tray)
    t, moving, pos, nrm, ang = both_grippers(plan, normals, source)
    R_tray = gripper_rotation(nrm, ang)                      # (T, 2, 3, 3)
    R = np.einsum("ij,tkjl->tkil", T[:3, :3], R_tray)
    P = pos @ T[:3, :3].T + T[:3, 3]
    return PoseTable(t, moving, P, R, quaternion_from_matrix(R), pos, pose)


# ---------------------------------------------------------------------------- formats
def _num(x: float) -> str:
    """Compact, deterministic text of a float: 12 significant digits (as the JSON), no negative zero."""
    x = float(x)
    if abs(x) < 1e-12:
        return "0"
    return f"{x:.12g}"


def format_csv(table: PoseTable, comments: Sequence[str] = ()) -> str:
    """The pose table as CSV (columns :data:`CSV_COLUMNS`), after ``#`` comment lines."""
    lines = [f"# {c}" for c in comments]
    lines.append(",".join(CSV_COLUMNS))
    for i in range(len(table)):
        row = [_num(table.t[i]), str(int(table.moving[i]))]
        for k in (0, 1):
            row += [_num(v) for v in table.positions[i, k]] + [_num(v) for v in table.quaternions[i, k]]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _r(x) -> Any:
    """Floats rounded to 12 significant digits (lists recursively), for YAML."""
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_r(v) for v in x]
    v = float(x)
    return 0.0 if abs(v) < 1e-12 else float(f"{v:.12g}")


def poses_document(table: PoseTable, plan: Mapping[str, Any] | None = None, frame: str = "base") -> dict[str, Any]:
    """The pose table as a JSON/YAML-ready dict (schema ``dmgplan.poses/1``)."""
    doc: dict[str, Any] = {
        "schema": POSES_SCHEMA,
        "frame": frame,
        "units": {"position": "m", "time": "s", "quaternion": "qx qy qz qw"},
        "gripper_frame": FRAME_NOTE,
        "tray_pose": {"position": _r(table.tray_pose[:3]), "quaternion": _r(table.tray_pose[3:])},
    }
    if plan is not None:
        doc["plan"] = {"tray": plan.get("tray", {}).get("name"), "dmg": plan.get("dmg", {}).get("identity"),
                       "order": plan.get("order"), "duration_s": plan.get("trajectory", {}).get("duration_s")}
    doc["samples"] = [
        {"t": _r(table.t[i]), "moving": int(table.moving[i]),
         "grippers": {str(k + 1): {"position": _r(table.positions[i, k]), "quaternion": _r(table.quaternions[i, k])}
                      for k in (0, 1)}}
        for i in range(len(table))
    ]
    return doc


def format_yaml(table: PoseTable, plan: Mapping[str, Any] | None = None, frame: str = "base") -> str:
    """The pose table as YAML (see :func:`poses_document`); keys in a fixed order."""
    import yaml

    return yaml.safe_dump(poses_document(table, plan, frame), sort_keys=False, default_flow_style=None, width=120)


def export_plan(plan: Mapping[str, Any] | str | Path, fmt: str = "csv", tray_pose: Sequence[float] | None = None,
                out: str | Path | None = None, tray=None) -> str:
    """What ``dmgplan export PLAN --format csv|yaml`` does: the poses as text, written to ``out``.

    Parameters
    ----------
    plan : dict, str or Path
    fmt : str
        ``csv`` or ``yaml``.
    tray_pose : sequence of 7 floats, optional
        The tray's pose in the robot base frame (default identity).
    out : str or Path, optional
        File to write (atomically); None only returns the text.
    tray : Tray, optional
        See :func:`plan_poses`.

    Returns
    -------
    str
        The CSV or YAML text.
    """
    source = "plan"
    if isinstance(plan, (str, Path)):
        source = str(plan)
        plan = read_json(plan)
    if fmt not in ("csv", "yaml"):
        raise InputError(f"a plan exports as csv or yaml, not {fmt!r} (glb is for a DMG)")
    table = plan_poses(plan, tray_pose, tray, source)
    frame = "tray" if tray_pose is None or np.allclose(np.asarray(tray_pose, float), IDENTITY_POSE) else "base"
    if fmt == "csv":
        p, q = table.tray_pose[:3], table.tray_pose[3:]
        text = format_csv(table, [
            f"dmgplan export: {POSES_SCHEMA}; frame {frame}; tray pose in the base frame: position "
            f"{' '.join(_num(v) for v in p)} m, quaternion {' '.join(_num(v) for v in q)}",
            FRAME_NOTE,
            "columns: t (s), moving gripper, then per gripper i: position pix piy piz (m) and quaternion qix qiy qiz qiw",
        ])
    else:
        text = format_yaml(table, plan, frame)
    if out is not None:
        atomic_write(out, text)
    return text


# ---------------------------------------------------------------------------- GLB
def _rgba(hex_color: str, alpha: int = 255) -> list[int]:
    h = hex_color.lstrip("#")
    return [int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), alpha]


def dmg_scene(dmg, tray=None, *, node_radius: float | None = None, fans: bool = True, edges: bool = True):
    """A trimesh scene of a DMG: tray mesh, node spheres per component, arc fans, edges.

    Parameters
    ----------
    dmg : DMG
    tray : Tray, optional
        Adds the tray mesh (grey) when given.
    node_radius : float, optional
        Sphere radius (m); default 0.2 times the node spacing, at least 0.5 mm.
    fans : bool
        Add each node's arc as a flat fan (radius 0.45 spacing) in its tangent plane, lifted 0.2 mm
        off the surface: geometry ``arcs``.
    edges : bool
        Add the edges as line segments: geometry ``edges``.

    Returns
    -------
    trimesh.Scene
        Geometries ``tray``, ``nodes_component_<c>``, ``arcs``, ``edges``; the nodes' spheres are
        in node id order within each component.
    """
    trimesh = import_whole("trimesh")

    from dmgplan.core.palette import COMPONENT_COLORS

    spacing = dmg.node_spacing
    r = node_radius if node_radius is not None else max(0.2 * spacing, 0.0005)
    scene = trimesh.Scene()
    if tray is not None:
        m = tray.mesh.mesh.copy()
        m.visual.face_colors = [190, 190, 190, 255]
        scene.add_geometry(m, geom_name="tray", node_name="tray")
    if dmg.n_nodes == 0:
        return scene
    comps = np.unique(dmg.component)
    ball = trimesh.creation.icosphere(subdivisions=1, radius=r)
    nv, nf = len(ball.vertices), len(ball.faces)
    for k, c in enumerate(comps):
        idx = np.flatnonzero(dmg.component == c)
        verts = (ball.vertices[None, :, :] + dmg.positions[idx][:, None, :]).reshape(-1, 3)
        faces = (ball.faces[None, :, :] + (np.arange(len(idx)) * nv)[:, None, None]).reshape(-1, 3)
        mesh = trimesh.Trimesh(verts, faces, process=False)
        mesh.visual.face_colors = np.tile(_rgba(COMPONENT_COLORS[k % len(COMPONENT_COLORS)]), (len(idx) * nf, 1))
        scene.add_geometry(mesh, geom_name=f"nodes_component_{int(c)}", node_name=f"nodes_component_{int(c)}")
    if fans:
        fr = 0.45 * spacing
        a = dmg.resolution.angle_step_rad or 0.0
        half = 0.5 * float(a)
        verts, faces, colors = [], [], []
        col = {int(c): _rgba(COMPONENT_COLORS[k % len(COMPONENT_COLORS)], 150) for k, c in enumerate(comps)}
        base = 0
        lengths = np.minimum(arc_length(dmg.arc_start, dmg.arc_end) + 2 * half, 2 * math.pi)
        for i in range(dmg.n_nodes):
            n = max(int(math.ceil(lengths[i] / math.radians(10))), 2)
            th = dmg.arc_start[i] - half + np.linspace(0.0, lengths[i], n + 1)
            nrm = dmg.normals[i]
            d = approach_direction(np.broadcast_to(nrm, (len(th), 3)), th)
            apex = dmg.positions[i] + 0.0002 * nrm
            verts.append(np.vstack([apex, apex + fr * d]))
            faces.append(np.column_stack([np.zeros(n, int), np.arange(1, n + 1), np.arange(2, n + 2)]) + base)
            colors.extend([col[int(dmg.component[i])]] * n)
            base += n + 2
        mesh = trimesh.Trimesh(np.vstack(verts), np.vstack(faces), process=False)
        mesh.visual.face_colors = np.asarray(colors, np.uint8)
        scene.add_geometry(mesh, geom_name="arcs", node_name="arcs")
    if edges and dmg.n_edges:
        seg = dmg.positions[dmg.edges]
        path = trimesh.load_path(seg)
        scene.add_geometry(path, geom_name="edges", node_name="edges")
    return scene


def export_glb(dmg: Any, out: str | Path, tray=None, **options) -> dict[str, Any]:
    """Write a DMG (a :class:`~dmgplan.dmg.graph.DMG`, a dict or a JSON file) as binary glTF.

    Parameters
    ----------
    dmg : DMG, dict, str or Path
    out : str or Path
        The ``.glb`` file (written atomically).
    tray : Tray, optional
        The tray mesh to include; see :func:`dmg_scene` for ``options``.

    Returns
    -------
    dict
        ``out``, ``bytes``, ``nodes``, ``edges``, ``geometries`` (names).
    """
    from dmgplan.dmg.graph import DMG

    if isinstance(dmg, (str, Path)):
        doc = read_json(dmg)
        if not isinstance(doc, dict) or doc.get("schema") != DMG_SCHEMA:
            got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
            raise InputError(f"{dmg}: glb export takes a DMG ({DMG_SCHEMA}), got schema {got!r}")
        dmg = DMG.from_dict(doc, source=str(dmg))
    elif isinstance(dmg, dict):
        dmg = DMG.from_dict(dmg)
    scene = dmg_scene(dmg, tray, **options)
    data = scene.export(file_type="glb")
    atomic_write(out, data)
    return {"out": str(out), "bytes": len(data), "nodes": dmg.n_nodes, "edges": dmg.n_edges,
            "geometries": sorted(scene.geometry)}
