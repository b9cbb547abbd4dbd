"""An independent re-check of a plan or gait (``dmgplan verify``, docs/plan.md#verifying-a-plan).

Every claim a plan makes about its motion is checked again from the document itself, the DMG it
names and the tray, without the planner's bookkeeping (no edge costs, no lazy edge checks, no
segments): the motion is re-sampled from the trajectory samples. Only the gripper-to-FCL geometry
(:class:`dmgplan.dmg.collision.GripperGeometry`) is shared with the planner.

Checks (each ``{"ok": bool, "detail": str}``):

- ``paths_walk_dmg``: every path (gait: every run) is a walk on DMG edges from its gripper's start
  node (or the end of its previous run) and ends at its target;
- ``targets_in_regions``: each target's grasp point lies in its own gripper's region;
- ``samples_on_paths``: each trajectory sample lies within :data:`ON_PATH_TOL` of its gripper's
  path, in path order;
- ``motion_collision_free``: re-sampled at :data:`STEP` / :data:`ANGLE_STEP`, no gripper body
  overlaps an object or the other gripper at any instant, and the fingers stay on the surface;
- ``timing``: speeds and accelerations keep the plan's ``vmax``, ``amax``, ``wmax``, ``alpha_max``;
- ``wrench_profile``: forces and torques recomputed at every sample (WB eq. 2-6) match the plan's
  within 1 %, and the limit flags agree.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.errors import InputError

SCHEMA = schemas.VERIFY
ON_PATH_TOL = 5e-4
"""Largest distance (m) of a trajectory sample from its path."""
STEP = 1e-3
"""Largest distance (m) between re-sampled poses along a slide."""
ANGLE_STEP = math.radians(1.0)
"""Largest rotation (rad) between re-sampled poses."""
SURFACE_TOL = 5e-4
"""Largest distance (m) of a contact from the tray surface."""
WRENCH_RTOL = 0.01
"""Relative tolerance of the recomputed wrenches."""


def _check(ok: bool, detail: str) -> dict[str, Any]:
    return {"ok": bool(ok), "detail": detail}


def _paths(doc: dict) -> list[tuple[int, list[int]]]:
    """(gripper, nodes) of each path (plan) or run (gait), in execution order."""
    if "gait" in doc:
        return [(int(r["gripper"]), [int(n) for n in r["nodes"]]) for r in doc["gait"]["runs"]]
    return [(int(p["gripper"]), [int(n) for n in p["nodes"]]) for p in doc["paths"]]


def _targets(doc: dict) -> dict[int, int]:
    t = doc["reached"] if "reached" in doc else doc["targets"]
    return {g: int(t[str(g)]["node"]) for g in (1, 2)}


def check_walks(doc: dict, dmg) -> dict:
    """Every path is a walk on DMG edges from its gripper's start and ends at its target."""
    adj = {(int(u), int(v)) for u, v in dmg.edges} | {(int(v), int(u)) for u, v in dmg.edges}
    at = {g: int(doc["start"][str(g)]["node"]) for g in (1, 2)}
    for g, nodes in _paths(doc):
        if not nodes or nodes[0] != at[g]:
            return _check(False, f"gripper {g}'s path starts at node {nodes[0] if nodes else None}, not at {at[g]}")
        for a, b in zip(nodes[:-1], nodes[1:]):
            if (a, b) not in adj:
                return _check(False, f"gripper {g}'s path jumps from node {a} to node {b}: no DMG edge joins them")
        at[g] = nodes[-1]
    tg = _targets(doc)
    for g in (1, 2):
        if at[g] != tg[g]:
            return _check(False, f"gripper {g} ends at node {at[g]}, not at its target {tg[g]}")
    return _check(True, f"{len(_paths(doc))} paths, every step a DMG edge, from the start nodes to the targets")


def check_regions(doc: dict, dmg) -> dict:
    """Each target's grasp point (x, y) lies in its own gripper's region."""
    from dmgplan.geometry.polygons import Region

    for g, n in _targets(doc).items():
        reg = Region.from_polygon(doc["regions"][str(g)]["polygon"])
        xy = dmg.grasp_points[n, :2]
        if not bool(np.all(reg.contains(xy[None]))):
            return _check(False, f"gripper {g}'s target node {n} at ({xy[0]:.4f}, {xy[1]:.4f}) m is outside its region")
    return _check(True, "both targets lie in their own gripper's region")


def _samples(doc: dict):
    s = doc["trajectory"]["samples"]
    return (np.array([x["t"] for x in s], float), np.array([x["gripper"] for x in s], int),
            np.array([x["position"] for x in s], float), np.array([x["normal"] for x in s], float),
            np.array([x["angle"] for x in s], float))


def _project(p, a, b) -> tuple[float, float]:
    """Distance (m) of p from segment ab and the fraction along it."""
    ab = b - a
    L2 = float(ab @ ab)
    f = 0.0 if L2 == 0 else min(max(float((p - a) @ ab) / L2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + f * ab))), f


def track_samples(doc: dict, dmg) -> tuple[dict, np.ndarray | None]:
    """The ``samples_on_paths`` check and each sample's pinch width (m, shape (T,)) from the path."""
    t, gs, P, _, _ = _samples(doc)
    poly = {1: [], 2: []}
    for g, nodes in _paths(doc):
        poly[g].extend(nodes if not poly[g] else nodes[1:])
    for g in (1, 2):
        if not poly[g]:
            poly[g] = [int(doc["start"][str(g)]["node"])]
    cursor = {1: 0, 2: 0}
    widths = np.zeros(len(t))
    for i in range(len(t)):
        g = int(gs[i])
        nodes = poly[g]
        best = None
        for k in range(cursor[g], max(len(nodes) - 1, 1)):
            a = dmg.positions[nodes[k]]
            b = dmg.positions[nodes[min(k + 1, len(nodes) - 1)]]
            dist, f = _project(P[i], a, b)
            if dist <= ON_PATH_TOL:
                best = (k, f)
                break
        if best is None:
            return _check(False, f"sample {i} (t = {t[i]:.3f} s) of gripper {g} at {np.round(P[i], 4).tolist()} m is not "
                                 f"within {ON_PATH_TOL * 1000:.1f} mm of its path after node {nodes[cursor[g]]}"), None
        k, f = best
        cursor[g] = k
        w0, w1 = dmg.widths[nodes[k]], dmg.widths[nodes[min(k + 1, len(nodes) - 1)]]
        widths[i] = w0 + f * (w1 - w0)
    return _check(True, f"{len(t)} samples within {ON_PATH_TOL * 1000:.1f} mm of their paths, in path order"), widths


def _poses(doc: dict, dmg, widths):
    """Both grippers' poses at every sample: positions (T, 2, 3), normals, widths (T, 2), angles (T, 2)."""
    t, gs, P, N, A = _samples(doc)
    cur = {}
    for g in (1, 2):
        s = doc["start"][str(g)]
        cur[g] = [np.asarray(s["position"], float), np.asarray(s["normal"], float),
                  float(dmg.widths[int(s["node"])]), float(s["angle"])]
    out_p, out_n, out_w, out_a = [], [], [], []
    for i in range(len(t)):
        cur[int(gs[i])] = [P[i], N[i], float(widths[i]), float(A[i])]
        out_p.append([cur[1][0], cur[2][0]])
        out_n.append([cur[1][1], cur[2][1]])
        out_w.append([cur[1][2], cur[2][2]])
        out_a.append([cur[1][3], cur[2][3]])
    return np.array(out_p), np.array(out_n), np.array(out_w), np.array(out_a)


def _objects(doc: dict):
    from dmgplan.dmg.obstacles import Obstacle

    out = []
    for ob in doc.get("objects", []):
        geo = ob.get("geometry", {})
        if geo.get("type") != "box":
            raise InputError(f"object {ob.get('name')!r}: only box objects can be rebuilt from a plan, got {geo.get('type')!r}")
        out.append(Obstacle.box(geo["center"], geo["size"], geo.get("rotation"), name=str(ob.get("name", "box"))))
    return out


def _resample(p0, p1, n0, n1, w0, w1, a0, a1):
    """Poses between two consecutive poses of a gripper, at most STEP / ANGLE_STEP apart (ends included)."""
    da = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi  # samples are at most a few degrees apart
    n = max(int(math.ceil(max(np.linalg.norm(p1 - p0) / STEP, abs(da) / ANGLE_STEP))), 1)
    s = np.linspace(0.0, 1.0, n + 1)
    P = p0 + s[:, None] * (p1 - p0)
    N = n0 + s[:, None] * (n1 - n0)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    return P, N, w0 + s * (w1 - w0), a0 + s * da


def check_motion(doc: dict, dmg, tray, widths) -> dict:
    """No gripper body overlaps an object or the other gripper at any re-sampled instant, and the
    contacts stay on the tray surface."""
    import fcl

    from dmgplan.dmg.collision import GripperGeometry, tray_object
    from dmgplan.dmg.obstacles import Obstacle
    from dmgplan.planning.inhand import dmg_gripper

    model = dmg_gripper(dmg)
    geom = GripperGeometry(model, dmg.resolution.angle_samples)
    objs = _objects(doc)
    Pp, Nn, Ww, Aa = _poses(doc, dmg, widths)
    _, gs, _, _, _ = _samples(doc)
    tray_obj = tray_object(tray.mesh)
    probe = fcl.CollisionObject(fcl.Sphere(1e-7), fcl.Transform())
    req = fcl.DistanceRequest()
    checked = 0
    for i in range(len(gs)):
        g = int(gs[i])
        o = 3 - g
        j = max(i - 1, 0)
        P, N, W, A = _resample(Pp[j, g - 1], Pp[i, g - 1], Nn[j, g - 1], Nn[i, g - 1], Ww[j, g - 1], Ww[i, g - 1],
                               Aa[j, g - 1], Aa[i, g - 1])
        other = Obstacle.gripper(geom, Pp[i, o - 1], Nn[i, o - 1], Ww[i, o - 1], Aa[i, o - 1], name=f"gripper {o}")
        for ob in [*objs, other]:
            for fo in ob.objs:
                hit = geom.poses_collide(P, N, W, None, fo, thetas=A)
                if hit.any():
                    k = int(np.argmax(hit))
                    moving = float(np.linalg.norm(P[-1] - P[0])) > 1e-9
                    turning = abs(float(A[-1] - A[0])) > 1e-9
                    what = "sliding" if moving else ("turning in place" if turning else "at rest")
                    out = _check(False, f"gripper {g}'s body overlaps {ob.name} between samples {j} and {i} ({what}) at "
                                        f"{np.round(P[k], 4).tolist()} m, angle {math.degrees(A[k]) % 360:.1f} deg")
                    out["while"] = what
                    return out
        for p in P[[0, -1]]:
            probe.setTranslation(p)
            d = fcl.distance(probe, tray_obj, req, fcl.DistanceResult())
            if d > SURFACE_TOL:
                return _check(False, f"gripper {g}'s contact {np.round(p, 4).tolist()} m is {d * 1000:.2f} mm off the tray surface")
        checked += len(P)
    return _check(True, f"{checked} re-sampled poses (<= {STEP * 1000:.0f} mm, <= {math.degrees(ANGLE_STEP):.0f} deg): no "
                        f"gripper body overlaps the {len(objs)} objects or the other gripper; contacts on the surface")


def check_timing(doc: dict) -> dict:
    """Speeds and accelerations between samples keep the plan's motion limits (1e-6 relative slack)."""
    t, gs, P, _, A = _samples(doc)
    lim = doc["trajectory"]["motion_limits"]
    if np.any(np.diff(t) < 0):
        return _check(False, "the sample times decrease")
    worst = {"vmax_m_s": 0.0, "amax_m_s2": 0.0, "wmax_rad_s": 0.0, "alpha_max_rad_s2": 0.0}
    cur = {g: (np.asarray(doc["start"][str(g)]["position"], float), float(doc["start"][str(g)]["angle"])) for g in (1, 2)}
    seq = {1: ([], []), 2: ([], [])}
    for i in range(len(t)):
        cur[int(gs[i])] = (P[i], float(A[i]))
        for g in (1, 2):
            seq[g][0].append(cur[g][0])
            seq[g][1].append(cur[g][1])
    dt = np.diff(t)
    ok = dt > 1e-12
    tm = 0.5 * (t[1:] + t[:-1])[ok]
    for g in (1, 2):
        pp, aa = np.array(seq[g][0]), np.unwrap(np.array(seq[g][1]))
        if len(pp) < 2:
            continue
        vv = np.diff(pp, axis=0)[ok] / dt[ok, None]
        ww = np.diff(aa)[ok] / dt[ok]
        dtm = np.maximum(np.diff(tm), 1e-12)
        arrs = {"vmax_m_s": np.linalg.norm(vv, axis=1), "wmax_rad_s": np.abs(ww),
                "amax_m_s2": np.linalg.norm(np.diff(vv, axis=0), axis=1) / dtm, "alpha_max_rad_s2": np.abs(np.diff(ww)) / dtm}
        for k, arr in arrs.items():
            if len(arr):
                worst[k] = max(worst[k], float(arr.max()))
    bad = [k for k in worst if worst[k] > lim[k] * (1 + 1e-6) + 1e-9]
    detail = ", ".join(f"{k} {worst[k]:.4g} <= {lim[k]:.4g}" if k not in bad else f"{k} {worst[k]:.4g} > {lim[k]:.4g}"
                       for k in worst)
    return _check(not bad, "largest between samples: " + detail)


def check_wrenches(doc, pc, f, wp, widths, start_widths) -> dict:
    """Forces and torques recomputed at every sample (WB eq. 2-6, written out here) match the
    plan's within 1 %, and the limit flags agree (``start_widths``: gripper -> pinch width at its
    start node, m)."""
    t, gs, P, N, A = _samples(doc)
    Pp, Nn, Ww, _ = _poses_nodmg(doc, widths, start_widths)
    gp = Pp - Nn * Ww[..., None] / 2
    p1, p2 = gp[:, 0], gp[:, 1]
    pr = p2 - p1
    r1 = np.einsum("ij,ij->i", pc - p1, pr) / np.einsum("ij,ij->i", pr, pr)
    F = np.linalg.norm(f)
    f1, f2 = np.abs(1 - r1) * F, np.abs(r1) * F
    ra = (pc - p1) - r1[:, None] * pr
    tau = np.linalg.norm(np.cross(ra, f), axis=1)
    force = np.asarray(wp["force_N"], float).reshape(-1, 2)
    torque = np.asarray(wp["torque_Nm"], float)
    if force.shape != (len(t), 2) or torque.shape != (len(t),):
        return _check(False, f"the wrench profile has {len(torque)} samples for {len(t)} trajectory samples")
    fs, ts = max(float(np.max(np.abs(force), initial=0)), 1e-9), max(float(np.max(torque, initial=0)), 1e-9)
    ef = np.abs(np.stack([f1, f2], 1) - force) / np.maximum(np.abs(np.stack([f1, f2], 1)), 1e-3 * fs)
    et = np.abs(tau - torque) / np.maximum(tau, 1e-3 * ts)
    if ef.max(initial=0) > WRENCH_RTOL or et.max(initial=0) > WRENCH_RTOL:
        i = int(np.argmax(np.maximum(ef.max(axis=1), et)))
        return _check(False, f"sample {i}: recomputed forces {np.round([f1[i], f2[i]], 4).tolist()} N, torque {tau[i]:.4g} N m; "
                             f"the plan says {np.round(force[i], 4).tolist()} N, {torque[i]:.4g} N m")
    lim = wp["limits"]
    flim, tlim = float(lim["force_N"]), float(lim["torque_Nm"])
    mine = set(np.flatnonzero((np.stack([f1, f2], 1) > flim).any(axis=1) | (tau > tlim)).tolist())
    theirs = {int(v["index"]) for v in doc.get("limit_violations", [])}
    near = {i for i in mine ^ theirs if abs(max(f1[i], f2[i]) - flim) < WRENCH_RTOL * flim or abs(tau[i] - tlim) < WRENCH_RTOL * tlim}
    if (mine ^ theirs) - near:
        return _check(False, f"limit flags disagree: recomputed {len(mine)} violating samples, the plan lists {len(theirs)}")
    return _check(True, f"{len(t)} samples within {WRENCH_RTOL:.0%} of the recomputed wrenches; {len(theirs)} limit violations agree")


def _poses_nodmg(doc, widths, start_widths):
    t, gs, P, N, A = _samples(doc)
    cur = {g: [np.asarray(doc["start"][str(g)]["position"], float), np.asarray(doc["start"][str(g)]["normal"], float),
               float(start_widths[g])] for g in (1, 2)}
    pp, nn, ww = [], [], []
    for i in range(len(t)):
        cur[int(gs[i])] = [P[i], N[i], float(widths[i])]
        pp.append([cur[1][0], cur[2][0]])
        nn.append([cur[1][1], cur[2][1]])
        ww.append([cur[1][2], cur[2][2]])
    return np.array(pp), np.array(nn), np.array(ww), None


def verify_plan(doc: dict, dmg, tray) -> dict[str, Any]:
    """Re-check a plan or gait document against its DMG and tray; returns the ``dmgplan.verify/1`` report.

    Raises
    ------
    InputError
        The document is not a plan or gait, or names another DMG.
    """
    from dmgplan.io.documents import file_kind

    kind = file_kind(doc, "plan")
    if kind not in ("plan", "gait"):
        raise InputError(f"expected a plan or a gait, got a {kind} document")
    ident = (doc.get("dmg") or {}).get("identity")
    if ident is not None and ident != dmg.identity():
        raise InputError(f"the plan was made on DMG {ident}, the DMG given is {dmg.identity()}")
    checks = {"paths_walk_dmg": check_walks(doc, dmg), "targets_in_regions": check_regions(doc, dmg)}
    on_path, widths = track_samples(doc, dmg)
    checks["samples_on_paths"] = on_path
    if widths is None:
        skipped = _check(False, "not checked: the samples do not lie on their paths")
        checks.update({"motion_collision_free": skipped, "timing": check_timing(doc), "wrench_profile": skipped})
    else:
        start_widths = {g: float(dmg.widths[int(doc["start"][str(g)]["node"])]) for g in (1, 2)}
        checks["motion_collision_free"] = check_motion(doc, dmg, tray, widths)
        checks["timing"] = check_timing(doc)
        checks["wrench_profile"] = check_wrenches(doc, np.asarray(doc["com"], float), np.asarray(doc["f_com_N"], float),
                                             doc["wrench_profile"], widths, start_widths)
    claims = bool(doc.get("collision_free", True))
    return {"schema": SCHEMA, "ok": all(c["ok"] for c in checks.values()), "kind": kind,
            "dmg_identity": dmg.identity(), "claims_collision_free": claims, "checks": checks}
