"""Independent re-check of a joints document (``dmgplan.joints/1``) against its plan and the URDF.

Nothing here is shared with the code that made the document: the URDF is parsed with
``xml.etree``, each gripper's chain is found by walking the URDF's joints from the end-effector
link to the root, and the chain is evaluated with numpy 4x4 products
(``T = prod origin(xyz, rpy) @ motion(axis, q)``, URDF angles ``Rz(Y) Ry(P) Rx(R)``; a revolute or
continuous joint turns about its axis, a prismatic one slides along it). The plan's gripper poses
are interpolated here from the plan's samples at each joints sample's ``plan_t`` (position and
angle linearly, the normal along its great circle, by Rodrigues' rotation about ``a x b``).

Checks (each ``{name, ok, detail}``):

- ``urdf``: the URDF file exists, parses, and its sha256 is the one the document records;
- ``plan``: the document was made from this plan (tray, mesh, DMG identity, sample count);
- ``chains``: each gripper's joint names are the movable joints from the root to its end-effector
  (the shared ones excluded), in order;
- ``limits``: every joint value within the URDF's position limits;
- ``speeds``: every joint's finite-difference speed within the URDF's velocity limit;
- ``accelerations``: every joint's finite-difference acceleration within the acceleration limit the
  document states (``robot.accel_limit``; URDFs carry none);
- ``static_arm``: the arm that does not move keeps its joints exactly;
- ``poses``: the forward kinematics of both tools (the end-effector composed with the document's
  tool offset) reproduces the plan's gripper poses, in the base frame through the tray pose, within
  0.5 mm and 0.5 deg at every sample;
- ``sampling``: neighbouring samples' tool poses are at most 1 mm and 1 deg apart (plus twice the
  worst pose error).
"""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

POS_TOL = 5e-4
ANG_TOL = math.radians(0.5)
STEP_M = 1e-3
STEP_RAD = math.radians(1.0)
SLACK = 1e-6
"""Relative slack of the velocity check and absolute slack (rad, m) of the limit check."""


# ---------------------------------------------------------------------------- URDF chain evaluation
def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    v = np.array([float(x) for x in text.split()])
    if v.size != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return v


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _homogeneous(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = _rpy(*rpy)
    T[:3, 3] = xyz
    return T


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF as written there."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float

    @property
    def movable(self) -> bool:
        return self.kind in ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Urdf:
    """A URDF's joints by child link, its root link."""

    joints: dict[str, UrdfJoint]
    by_name: dict[str, UrdfJoint]
    root: str

    @classmethod
    def parse(cls, path: str | Path) -> Urdf:
        root = ET.parse(path).getroot()
        if root.tag != "robot":
            raise ValueError(f"the root element is <{root.tag}>, not <robot>")
        joints = {}
        for j in root.findall("joint"):
            o, a, lim = j.find("origin"), j.find("axis"), j.find("limit")
            kind = j.get("type", "")
            lo = float(lim.get("lower", "-inf")) if lim is not None and kind != "continuous" else -math.inf
            hi = float(lim.get("upper", "inf")) if lim is not None and kind != "continuous" else math.inf
            vel = float(lim.get("velocity", "inf")) if lim is not None else math.inf
            origin = _homogeneous(_floats(o.get("xyz") if o is not None else None, 3),
                                  _floats(o.get("rpy") if o is not None else None, 3))
            axis = _floats(a.get("xyz") if a is not None else None, 3) if a is not None else np.array([1.0, 0, 0])
            n = np.linalg.norm(axis)
            joints[j.find("child").get("link")] = UrdfJoint(j.get("name"), kind, j.find("parent").get("link"),
                                                             j.find("child").get("link"), origin,
                                                             axis / (n if n > 0 else 1.0), lo, hi, vel)
        links = {link.get("name") for link in root.findall("link")}
        roots = sorted(links - set(joints))
        return cls(joints, {j.name: j for j in joints.values()}, roots[0] if roots else "")

    def chain(self, link: str) -> list[UrdfJoint]:
        """Every joint from the root to ``link`` (a link, or a joint: its child link), root first."""
        if link not in self.joints and link in self.by_name:
            link = self.by_name[link].child
        if link != self.root and link not in self.joints:
            raise KeyError(f"no link or joint {link!r} in the URDF")
        out = []
        while link in self.joints:
            j = self.joints[link]
            out.append(j)
            link = j.parent
        return out[::-1]


def _motion(j: UrdfJoint, q: np.ndarray) -> np.ndarray:
    """Joint motion transforms (T, 4, 4) for values ``q`` (T,)."""
    M = np.tile(np.eye(4), (len(q), 1, 1))
    if j.kind in ("revolute", "continuous"):
        k = j.axis
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
        M[:, :3, :3] = np.eye(3) + s * K + (1 - c) * (K @ K)
    elif j.kind == "prismatic":
        M[:, :3, 3] = q[:, None] * j.axis
    return M


def chain_fk(urdf: Urdf, link: str, values: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """Poses (n, 4, 4) of ``link`` in the root frame; ``values``: joint name -> (n,) values (missing: 0)."""
    T = np.tile(np.eye(4), (n, 1, 1))
    for j in urdf.chain(link):
        T = T @ j.origin
        if j.movable:
            T = T @ _motion(j, np.broadcast_to(np.asarray(values.get(j.name, 0.0), float), (n,)))
    return T


# ---------------------------------------------------------------------------- plan poses
def _grasp_rotation(n: np.ndarray, theta: float) -> np.ndarray:
    """Grasp axes (columns x, y, z) for outward normal ``n`` and orientation angle ``theta``."""
    n = n / np.linalg.norm(n)
    ref = np.array([0.0, 1.0, 0.0]) if abs(n[0]) > 1 - 1e-6 else np.array([1.0, 0.0, 0.0])
    t1 = ref - (ref @ n) * n
    t1 /= np.linalg.norm(t1)
    x = math.cos(theta) * t1 + math.sin(theta) * np.cross(n, t1)
    return np.column_stack([x, np.cross(n, x), n])


def _plan_states(plan: Mapping[str, Any]) -> tuple[list, list]:
    """The plan's samples as (t, gripper, p, n, angle) and both start grasps."""
    start = [(np.asarray(plan["start"][g]["position"], float), np.asarray(plan["start"][g]["normal"], float),
              float(plan["start"][g]["angle"])) for g in ("1", "2")]
    out = []
    for s in plan["trajectory"]["samples"]:
        g = int(s["gripper"])
        n = s.get("normal")
        out.append((float(s["t"]), g, np.asarray(s["position"], float), None if n is None else np.asarray(n, float),
                    float(s["angle"])))
    return out, start


def _great_circle(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """Unit normal a fraction ``u`` of the turn from ``a`` to ``b`` (about their common perpendicular)."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    if s < 1e-9:
        return a if c > 0 or u < 0.5 else b
    k = axis / s
    w = u * math.atan2(s, c)
    return a * math.cos(w) + np.cross(k, a) * math.sin(w) + k * (k @ a) * (1 - math.cos(w))


def plan_pose_at(samples: list, start: list, tau: float) -> list[np.ndarray]:
    """Both grippers' 4x4 poses (tray frame) at plan time ``tau``: samples up to ``tau`` applied, the next one in part."""
    cur = [list(s) for s in start]
    t_prev = samples[0][0] if samples else 0.0
    for t, g, p, n, a in samples:
        n = cur[g - 1][1] if n is None else n
        if t <= tau + 1e-12:
            cur[g - 1] = [p, n, a]
        else:
            u = 0.0 if t - t_prev <= 0 else max(0.0, min(1.0, (tau - t_prev) / (t - t_prev)))
            p0, n0, a0 = cur[g - 1]
            da = math.remainder(a - a0, 2 * math.pi)
            cur[g - 1] = [p0 + u * (p - p0), _great_circle(n0, n, u), a0 + u * da]
            break
        t_prev = t
    out = []
    for p, n, a in cur:
        T = np.eye(4)
        T[:3, :3] = _grasp_rotation(np.asarray(n, float), a)
        T[:3, 3] = p
        out.append(T)
    return out


def _quat(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angles (rad) of ``Ra^T Rb`` for stacks (..., 3, 3)."""
    c = (np.einsum("...ji,...ji->...", Ra, Rb) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


# ---------------------------------------------------------------------------- the check
@dataclass(frozen=True)
class JointsCheck:
    """The outcome of :func:`check_joints`: ``ok`` when every check holds."""

    checks: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(c["ok"] for c in self.checks)

    def to_dict(self) -> dict[str, Any]:
        return {"ok": self.ok, "checks": [dict(c) for c in self.checks]}


def _check(out: list, name: str, ok: bool, detail: str) -> None:
    out.append({"name": name, "ok": bool(ok), "detail": detail})


def _urdf(joints: Mapping[str, Any], urdf_path, out: list) -> Urdf | None:
    rec = joints["robot"]
    path = Path(urdf_path if urdf_path is not None else rec["urdf"])
    if not path.is_file():
        _check(out, "urdf", False, f"the URDF {path} is not there; give it")
        return None
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    try:
        urdf = Urdf.parse(path)
    except (ET.ParseError, ValueError, AttributeError, TypeError) as exc:
        _check(out, "urdf", False, f"{path} is not a readable URDF ({exc})")
        return None
    _check(out, "urdf", sha == rec.get("sha256"),
           f"{path}: sha256 {sha[:12]}" + ("" if sha == rec.get("sha256") else f", the document records {str(rec.get('sha256'))[:12]}"))
    return urdf


def _plan_match(plan: Mapping[str, Any], joints: Mapping[str, Any], out: list) -> None:
    tray = plan.get("tray") or {}
    want = {"tray": tray.get("name"), "mesh_sha256": tray.get("mesh_sha256"), "dmg": (plan.get("dmg") or {}).get("identity"),
            "samples": len(plan["trajectory"]["samples"])}
    got = joints.get("plan") or {}
    bad = [k for k, v in want.items() if got.get(k) != v]
    _check(out, "plan", not bad, "made from this plan" if not bad else
           "made from another plan: " + ", ".join(f"{k} {got.get(k)!r} vs {want[k]!r}" for k in bad))


def _chains(urdf: Urdf, joints: Mapping[str, Any], out: list) -> None:
    rec = joints["robot"]
    chains = [[j.name for j in urdf.chain(rec["ee"][k]) if j.movable] for k in ("1", "2")]
    shared = set(chains[0]) & set(chains[1])
    bad = [k for i, k in enumerate(("1", "2")) if [n for n in chains[i] if n not in shared] != list(rec["joints"][k])]
    _check(out, "chains", not bad, "each gripper's joints are its chain's movable joints, root to tip" if not bad
           else f"gripper {', '.join(bad)}: the joint names are not the chain's ({chains})")


def _values(joints: Mapping[str, Any], urdf: Urdf) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    rec = joints["robot"]
    S = joints["samples"]
    vals: dict[str, np.ndarray] = {n: np.full(len(S), float(v)) for n, v in (rec.get("fixed_joints") or {}).items()}
    for k in ("1", "2"):
        Q = np.array([s[f"q{k}"] for s in S], float)
        for i, n in enumerate(rec["joints"][k]):
            vals[n] = Q[:, i]
    t = np.array([s["t"] for s in S], float)
    moving = np.array([int(s["moving"]) for s in S])
    return vals, t, moving


def _limits(urdf: Urdf, joints, vals, t, moving, out: list) -> None:
    worst, where = math.inf, ""
    speed, swhere = 0.0, ""
    for n, v in vals.items():
        j = urdf.by_name.get(n)
        if j is None:
            _check(out, "limits", False, f"joint {n!r} is not in the URDF")
            return
        m = float(np.min(np.minimum(v - j.lower, j.upper - v)))
        if m < worst:
            worst, where = m, n
        dt = np.diff(t)
        dv = np.abs(np.diff(v))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(dv > 0, dv / np.where(dt > 0, dt, 0.0) / j.velocity, 0.0)
        if r.size and float(np.max(r)) > speed:
            speed, swhere = float(np.max(r)), n
    _check(out, "limits", worst >= -SLACK, f"smallest joint-limit margin {worst:.4g} ({where})")
    _check(out, "speeds", speed <= 1 + SLACK, f"peak joint speed {100 * speed:.3g} % of its limit ({swhere})")
    rec = joints["robot"]
    held = []
    for k, other in ((1, "2"), (2, "1")):
        Q = np.array([s[f"q{other}"] for s in joints["samples"]], float)
        same = np.all(Q[1:] == Q[:-1], axis=1)
        bad = np.flatnonzero((moving[1:] == k) & ~same)
        if bad.size:
            held.append(f"gripper {other}'s joints ({rec['ee'][other]}) change at sample {int(bad[0]) + 1} while gripper {k} moves")
    _check(out, "static_arm", not held, "the static arm's joints do not change" if not held else "; ".join(held))


def _accelerations(joints, vals, t, out: list) -> None:
    """Every joint's acceleration (the speeds of neighbouring intervals over the time between their middles)
    within the acceleration limit the document states (``robot.accel_limit``: URDFs carry none)."""
    amax = float(joints["robot"].get("accel_limit") or 0.0)
    keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, bool)
    tk = t[keep]
    peak, where = 0.0, ""
    if len(tk) >= 3:
        mid = (tk[1:] + tk[:-1]) / 2.0
        for n, v in vals.items():
            speed = np.diff(v[keep]) / np.diff(tk)
            a = np.abs(np.diff(speed) / np.diff(mid))
            if float(np.max(a)) > peak:
                peak, where = float(np.max(a)), n
    ok = amax > 0 and peak <= amax * (1 + 1e-6)
    _check(out, "accelerations", ok, f"peak joint acceleration {peak:.4g} rad/s^2 ({where or 'none'}), the document's "
           f"limit {amax:.4g}")


def _poses(urdf: Urdf, plan, joints, vals, tray_pose, out: list) -> None:
    rec = joints["robot"]
    S = joints["samples"]
    if tray_pose is not None and np.shape(tray_pose) == (4, 4):
        T_bt = np.asarray(tray_pose, float)
    else:
        tp = joints["tray_pose"] if tray_pose is None else {"position": list(tray_pose[:3]), "quaternion": list(tray_pose[3:])}
        T_bt = np.eye(4)
        T_bt[:3, :3] = _quat(tp["quaternion"])
        T_bt[:3, 3] = tp["position"]
    samples, start = _plan_states(plan)
    want = np.array([[T_bt @ T for T in plan_pose_at(samples, start, float(s["plan_t"]))] for s in S])
    ep = ea = 0.0
    worst = ""
    step_p = step_a = 0.0
    for i, k in enumerate(("1", "2")):
        tool = rec["tools"][k]
        F = chain_fk(urdf, rec["ee"][k], vals, len(S)) @ _homogeneous(tool[:3], tool[3:])
        dp = np.linalg.norm(F[:, :3, 3] - want[:, i, :3, 3], axis=1)
        da = _angle(F[:, :3, :3], want[:, i, :3, :3])
        if max(dp.max(), 0) > ep or da.max() > ea:
            j = int(np.argmax(dp / POS_TOL + da / ANG_TOL))
            worst = f" (worst: gripper {k}, sample {j})"
        ep, ea = max(ep, float(dp.max())), max(ea, float(da.max()))
        if len(S) > 1:
            step_p = max(step_p, float(np.max(np.linalg.norm(np.diff(F[:, :3, 3], axis=0), axis=1))))
            step_a = max(step_a, float(np.max(_angle(F[1:, :3, :3], F[:-1, :3, :3]))))
    _check(out, "poses", ep <= POS_TOL and ea <= ANG_TOL,
           f"FK reproduces the plan's poses within {ep * 1e3:.4f} mm and {math.degrees(ea):.4f} deg{worst} "
           "(limit 0.5 mm, 0.5 deg)")
    # the poses the samples reach are 1 mm / 1 deg apart; each tool pose may be off by the errors above
    _check(out, "sampling", step_p <= STEP_M + 2 * ep + 1e-9 and step_a <= STEP_RAD + 2 * ea + 1e-9,
           f"neighbouring samples at most {step_p * 1e3:.4f} mm and {math.degrees(step_a):.4f} deg apart "
           "(limit 1 mm, 1 deg, plus twice the pose error)")


def check_joints(plan: Mapping[str, Any], joints: Mapping[str, Any], urdf_path=None, tray_pose=None) -> JointsCheck:
    """Re-check a ``dmgplan.joints/1`` document against its plan and the URDF (see the module docstring).

    Parameters
    ----------
    plan : mapping
        The ``dmgplan.plan/1`` document the joints were made from.
    joints : mapping
        The ``dmgplan.joints/1`` document.
    urdf_path : path-like, optional
        The URDF to check against (default the path the document records).
    tray_pose : 7 floats or ndarray (4, 4), optional
        The tray pose ``x y z qx qy qz qw`` (or its 4x4 transform, m) to check against (default the
        document's).

    Returns
    -------
    JointsCheck
    """
    out: list = []
    if joints.get("schema") != "dmgplan.joints/1":
        _check(out, "document", False, f"not a joints document (schema {joints.get('schema')!r})")
        return JointsCheck(out)
    _plan_match(plan, joints, out)
    urdf = _urdf(joints, urdf_path, out)
    if urdf is None:
        return JointsCheck(out)
    try:
        _chains(urdf, joints, out)
    except KeyError as exc:
        _check(out, "chains", False, str(exc).strip("'\""))
        return JointsCheck(out)
    vals, t, moving = _values(joints, urdf)
    _limits(urdf, joints, vals, t, moving, out)
    _accelerations(joints, vals, t, out)
    if not any(c["name"] == "limits" and not c["ok"] and "not in the URDF" in c["detail"] for c in out):
        _poses(urdf, plan, joints, vals, tray_pose, out)
    return JointsCheck(out)
