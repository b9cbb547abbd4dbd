"""Building a DMG from a tray mesh and a gripper model (WB III-C.2, docs/theory.md#dmg).

1. Sample reachable contact points on the smooth regions (:mod:`dmgplan.dmg.surface`).
2. For each point and each of the K sampled orientations, place the whole gripper and decide
   collision with the tray: a probe point of the palm that lies inside the solid proves a
   collision at once (vectorised winding numbers, closed meshes only); every other pose is checked
   with python-fcl. The probes also catch a palm wholly inside the material, which FCL's surface
   test would miss.
3. Contiguous feasible orientations form arcs (wrapping through 0); one node per arc.
4. Neighbouring points of one smooth region whose arcs intersect are joined when the straight slide
   at a common angle (the middle of the largest common run) is collision-free, checked with FCL at
   samples every ``slide_step`` along the edge.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.core.version import __version__
from dmgplan.dmg.assumed import assumed_record, build_resolution
from dmgplan.dmg.collision import GripperGeometry, tray_object
from dmgplan.dmg.curved import SmoothSurface
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.precheck import PoseCheck
from dmgplan.dmg.surface import sample_contacts, smooth_regions
from dmgplan.errors import EmptyDmgError, InputError
from dmgplan.geometry.arcs import TWO_PI
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.geometry.graphs import connected_components, radius_pairs
from dmgplan.geometry.kernels import ray_first_hit
from dmgplan.model.tray import Tray

LOG = logging.getLogger("dmgplan")

Progress = Callable[[int, int], None]


def angle_samples(angle_step: float) -> int:
    """Number K of sampled orientations for an angle step (rad); 2 pi / step must be whole."""
    if not (math.isfinite(angle_step) and angle_step > 0):
        raise InputError(f"angle step must be positive, got {angle_step}")
    k = round(TWO_PI / angle_step)
    if k < 4 or k > 3600:
        raise InputError(f"angle step {math.degrees(angle_step):g} deg gives {k} orientations; use 0.1 to 90 deg")
    if abs(k * angle_step - TWO_PI) > 1e-6:
        raise InputError(f"angle step {math.degrees(angle_step):g} deg does not divide 360 deg; use e.g. 5, 10, 15, 20")
    return k


def palm_probes(gripper, width) -> np.ndarray:
    """Probe points (gripper frame, m) just inside the palm's near face, on the pinch mid-plane.

    Three probes: the middle and the two lateral corners of the palm's near face (1 mm inside).
    A probe inside the tray's solid proves that the palm collides.

    Parameters
    ----------
    gripper : GripperModel
    width : array_like, shape (...)
        Pinch widths (m).

    Returns
    -------
    ndarray, shape (3, ..., 3)
    """
    w = np.asarray(width, float)
    palms = [b for b in gripper.boxes if b.attach == "palm"]
    near = min(palms, key=lambda b: b.center[0] - b.size[0] / 2)
    inset = min(0.001, 0.25 * float(near.size[0]), 0.25 * float(near.size[1]))
    x = float(near.center[0] - near.size[0] / 2) + inset
    ys = [float(near.center[1]), float(near.center[1] - near.size[1] / 2) + inset, float(near.center[1] + near.size[1] / 2) - inset]
    return np.stack([np.stack([np.full_like(w, x), np.full_like(w, y), -w / 2.0], axis=-1) for y in ys])


def probe_collisions(solid, gripper, points, rotations, widths) -> np.ndarray:
    """Poses whose palm provably lies in the tray's material (any probe inside the solid).

    Parameters
    ----------
    solid : callable
        Inside test ``solid(points (M, 3)) -> bool (M,)``.
    gripper : GripperModel
    points : ndarray, shape (N, 3)
    rotations : ndarray, shape (N, 3, 3)
    widths : ndarray, shape (N,)

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    probes = palm_probes(gripper, widths)  # (3, N, 3)
    hit = np.zeros(len(points), dtype=bool)
    for local in probes:
        todo = np.flatnonzero(~hit)
        if len(todo) == 0:
            break
        world = points[todo] + np.einsum("nij,nj->ni", rotations[todo], local[todo])
        hit[todo] = solid(world)
    return hit


def feasibility(geom: GripperGeometry, tray_obj, points, normals, widths, solid=None,
                progress: Progress | None = None, precheck: PoseCheck | None = None) -> tuple[np.ndarray, dict]:
    """Collision-free orientations at each contact point.

    Parameters
    ----------
    geom : GripperGeometry
    tray_obj : fcl.CollisionObject
    points, normals : ndarray, shape (P, 3)
    widths : ndarray, shape (P,)
    solid : callable or None
        ``solid(points (M, 3)) -> bool (M,)`` inside test of the tray's material; None skips the
        probe shortcut (open meshes).
    precheck : PoseCheck, optional
        Certain verdicts before FCL (closed meshes); FCL decides only the rest.

    Returns
    -------
    free : ndarray of bool, shape (P, K)
    stats : dict
        ``poses``, ``probe_rejected``, ``precheck_free``, ``precheck_hit`` and ``fcl_checks`` (the
        poses FCL decided).
    """
    P, K = len(points), geom.k
    rotations = _Rotations(normals, geom.thetas)
    certain = np.zeros((P, K), dtype=bool)
    if solid is not None:
        # points in blocks, so that the (block x K) rotations and probes stay small
        block = max(1, 16384 // K)
        for b in range(0, P, block):
            pb = np.arange(b, min(b + block, P))
            certain[pb] = probe_collisions(solid, geom.gripper, np.repeat(points[pb], K, axis=0),
                                           rotations.of_points(pb).reshape(-1, 3, 3), np.repeat(widths[pb], K)).reshape(-1, K)
    todo = np.argwhere(~certain)
    hit = certain.copy()
    stats = {"poses": P * K, "probe_rejected": int(certain.sum()), "precheck_free": 0, "precheck_hit": 0, "fcl_checks": 0}
    known = None
    if precheck is not None:
        i, k = todo[:, 0], todo[:, 1]
        known = precheck.classify(points[i], rotations.of_poses(i, k), widths[i])
        stats["precheck_free"], stats["precheck_hit"] = int(np.sum(known == 0)), int(np.sum(known == 1))
    chunk = 4096  # FCL groups poses by normal and width within a chunk (see poses_collide)
    for s in range(0, len(todo), chunk):
        part = todo[s : s + chunk]
        i, k = part[:, 0], part[:, 1]
        kn = None if known is None else known[s : s + chunk]
        hit[i, k] = geom.poses_collide(points[i], normals[i], widths[i], k, tray_obj, known=kn)
        stats["fcl_checks"] += int(len(part) if kn is None else np.sum(kn < 0))
        if progress:
            progress(min(s + chunk, len(todo)), len(todo))
    return ~hit, stats


class _Rotations:
    """Gripper frames ``gripper_rotation(normal, theta_k)`` of points (P, 3) at the K sampled angles.

    Points of a planar region share their normal: when the points have few distinct normals, the
    frames are computed once per (normal, angle) and looked up (the same floats: the function works
    element by element); otherwise per call.
    """

    def __init__(self, normals: np.ndarray, thetas: np.ndarray, max_table: int = 1 << 18):
        self.normals, self.thetas = normals, thetas
        self.table = None
        uniq, inv = np.unique(normals, axis=0, return_inverse=True)
        if len(uniq) * len(thetas) <= max_table:
            self.table, self.inv = gripper_rotation(uniq[:, None, :], thetas[None, :]), inv.reshape(-1)

    def of_points(self, idx: np.ndarray) -> np.ndarray:
        """Frames of points ``idx`` (n,) at every angle, shape (n, K, 3, 3)."""
        if self.table is None:
            return gripper_rotation(self.normals[idx, None, :], self.thetas[None, :])
        return self.table[self.inv[idx]]

    def of_poses(self, idx: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Frames of the poses (point ``idx``, angle ``k``), shape (n, 3, 3)."""
        if self.table is None:
            return gripper_rotation(self.normals[idx], self.thetas[k])
        return self.table[self.inv[idx], k]


def cyclic_runs(masks: np.ndarray):
    """Maximal cyclic runs of True in each row of a boolean matrix, vectorised.

    Parameters
    ----------
    masks : ndarray of bool, shape (P, K)

    Returns
    -------
    row, first, last : ndarray of int, shape (R,)
        One entry per run, sorted by row then first index; ``last < first`` when the run wraps
        through index 0; a full row gives ``(0, K - 1)``.
    """
    m = np.asarray(masks, dtype=bool)
    p, k = m.shape
    full = m.all(axis=1)
    starts = m & ~np.roll(m, 1, axis=1)  # True preceded (cyclically) by False
    ends = m & ~np.roll(m, -1, axis=1)
    sr, sc = np.nonzero(starts)
    er, ec = np.nonzero(ends)
    # the run starting at (r, c) ends at the first end at or after c, cyclically: ends of a row are
    # sorted, so the matching end is the next one, or the row's first end for a wrapping run
    row_first_end = np.searchsorted(er, np.arange(p))
    pos = np.searchsorted(er * k + ec, sr * k + sc)
    wrap = (pos >= len(er)) | (er[np.minimum(pos, len(er) - 1)] != sr)
    pos = np.where(wrap, row_first_end[sr], pos)
    row = np.concatenate([sr, np.flatnonzero(full)])
    first = np.concatenate([sc, np.zeros(int(full.sum()), int)])
    last = np.concatenate([ec[pos] if len(er) else np.zeros(0, int), np.full(int(full.sum()), k - 1)])
    order = np.lexsort((first, row))
    return row[order], first[order], last[order]


def largest_run_middle(masks: np.ndarray) -> np.ndarray:
    """Index of the middle of the longest cyclic run (ties: the lowest start) of each row, shape (P,)."""
    k = masks.shape[1]
    row, first, last = cyclic_runs(masks)
    length = (last - first) % k
    order = np.lexsort((first, -length, row))
    row, first, length = row[order], first[order], length[order]
    keep = np.r_[True, row[1:] != row[:-1]]
    mid = np.empty(len(masks), dtype=int)
    mid[row[keep]] = (first[keep] + length[keep] // 2) % k
    return mid


def build_dmg(tray: Tray, step: float | None = None, angle_step: float | None = None,
              smooth_angle: float = math.radians(10.0), slide_step: float = 0.0025,
              rotation_weight: float = 0.0, progress: Progress | None = None) -> DMG:
    """Build the DMG of a tray for its gripper model.

    Parameters
    ----------
    tray : Tray
    step : float, optional
        Spacing of the contact points (m); None: the tray config's ``dmg`` step, else 5 mm (recorded
        as assumed, :mod:`dmgplan.dmg.assumed`).
    angle_step : float, optional
        Orientation sampling (rad); must divide 2 pi. None: the config's, else 5 deg (assumed).
    smooth_angle : float
        Largest normal change (rad) between adjacent faces of one smooth region.
    slide_step : float
        Spacing (m) of the collision samples along an edge's slide.
    rotation_weight : float
        Metres per radian added to an edge's length for the change of arc middle.
    progress : callable, optional
        ``progress(done, total)`` during the orientation checks.

    Returns
    -------
    DMG
        Raises :class:`EmptyDmgError` when the gripper can grasp the tray nowhere.
    """
    res = build_resolution(tray.config, step, angle_step)
    step, angle_step = res.step, res.angle_step
    _check_parameters(tray, step, slide_step, smooth_angle, rotation_weight)
    k = angle_samples(angle_step)
    t0 = time.perf_counter()
    g = tray.config.gripper
    mesh = tray.mesh
    regions = smooth_regions(mesh, smooth_angle)
    max_width = g.max_opening - 2 * g.clearance
    surface = SmoothSurface(mesh, regions, tray.up)
    samples = sample_contacts(mesh, regions, step, max_width, g.reach(), up=tray.up, symmetric=g.symmetric,
                              surface=surface)
    if len(samples.points) == 0:
        raise EmptyDmgError(_why_empty(tray, max_width))
    geom = GripperGeometry(g, k)
    tray_obj = tray_object(tray.mesh)
    solid = tray.mesh.contains if tray.mesh.closed else None
    precheck = PoseCheck(g, tray.mesh.solids()) if tray.mesh.closed else None
    free, stats = feasibility(geom, tray_obj, samples.points, samples.normals, samples.widths, solid, progress,
                              precheck)
    pt, first, last = cyclic_runs(free)
    if len(pt) == 0:
        raise EmptyDmgError(
            f"the gripper '{g.name}' collides with the tray at every sampled pose ({len(samples.points)} points x {k} angles); "
            "check the gripper model (finger length, palm size) and the mesh units"
        )
    thetas = geom.thetas
    masks = (np.arange(k)[None, :] - first[:, None]) % k <= ((last - first) % k)[:, None]  # each node's arc
    nodes = _Nodes(samples.points[pt], samples.normals[pt], samples.widths[pt], samples.region[pt], pt, masks,
                   first, last)
    checks = _SlideChecks(geom, tray_obj, solid, precheck, _SurfaceFollower(surface, step, max_width))
    edges, lengths, angles, e_stats = _edges(checks, nodes, samples, _Spacing(step, slide_step, rotation_weight))
    pos, nrm, wid = nodes.positions, nodes.normals, nodes.widths
    n = len(pt)
    if len(edges):
        _, comp = connected_components(n, edges[:, 0], edges[:, 1])
    else:
        comp = np.arange(n)
    comp = _renumber(comp)
    build_time = time.perf_counter() - t0
    meta = _meta(tray, step, k, slide_step, smooth_angle, rotation_weight, build_time, len(samples.points),
                 {**stats, **e_stats})
    meta["tray"].update(assumed_record(tray.config, res.assumed))
    return DMG(pos, nrm, wid, thetas[first], thetas[last], comp, pt, edges, lengths, angles, lengths, None, meta)


def _check_parameters(tray: Tray, step: float, slide_step: float, smooth_angle: float, rotation_weight: float) -> None:
    """Refuse build parameters that cannot make a graph (see :func:`build_dmg`)."""
    size = float(np.max(tray.mesh.extents))
    if not (math.isfinite(step) and step > 0):
        raise InputError(f"step must be a positive length (m), got {step}")
    if step > size / 2:
        raise InputError(f"step {step * 1000:g} mm is coarser than half the tray ({size * 1000:g} mm across); use a smaller step", param="step")
    if not (math.isfinite(slide_step) and slide_step > 0):
        raise InputError(f"slide step must be positive, got {slide_step}")
    if not (0 < smooth_angle < math.pi):
        raise InputError(f"smooth angle must be between 0 and 180 degrees, got {math.degrees(smooth_angle):g}")
    if not (math.isfinite(rotation_weight) and rotation_weight >= 0):
        raise InputError(f"rotation weight must be a finite number >= 0 (m/rad), got {rotation_weight}")


def _meta(tray: Tray, step: float, k: int, slide_step: float, smooth_angle: float, rotation_weight: float,
          build_time: float, points: int, stats: dict) -> dict:
    """The DMG's ``meta``: the tray's provenance, the resolution, the gripper and the build's counts."""
    g = tray.config.gripper
    return {
        "tray": {
            "name": tray.name,
            "source": str(tray.mesh.source.name),
            "config": tray.config.source,
            "units": tray.mesh.units or "m",
            "scale": tray.mesh.scale,
            "sha256": tray.mesh.sha256,
            "bounds_m": tray.mesh.bounds.tolist(),
            "defects": tray.mesh.defect_summary(),
        },
        "resolution": {"step_m": step, "angle_step_rad": TWO_PI / k, "angle_samples": k, "slide_step_m": slide_step,
                       "smooth_angle_rad": smooth_angle, "rotation_weight_m_per_rad": rotation_weight},
        "gripper": g.to_dict(),
        "build": {"time_s": build_time, "dmgplan_version": __version__, "points": int(points),
                  **stats},
    }


def _renumber(comp: np.ndarray) -> np.ndarray:
    """Component labels renumbered by first appearance (deterministic)."""
    _, first_idx, inv = np.unique(comp, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first_idx))
    return order[inv.reshape(-1)]


class _SurfaceFollower:
    """Slide samples of edges on curved regions moved onto the surface (not along the chord)."""

    def __init__(self, surface: SmoothSurface, step: float, max_width: float):
        self.surface, self.step, self.max_width = surface, step, max_width
        self.curved = np.array([not r.planar for r in surface.regions], dtype=bool)

    def __call__(self, sp, sn, sw, sreg):
        """Samples (S, 3), normals (S, 3), widths (S,), regions (S,) -> the same on the surface, bad (S,).

        On a curved region each sample is cast onto the region along its blended normal, takes the
        surface's normal there, and its pinch width from a new cast along ``-normal``; a sample
        whose cast misses (off the region, or no opposite face within the opening) is bad.
        """
        bad = np.zeros(len(sp), dtype=bool)
        todo = np.flatnonzero(self.curved[sreg]) if len(sp) else np.zeros(0, int)
        if len(todo) == 0:
            return sp, sn, sw, bad
        sp, sn, sw = sp.copy(), sn.copy(), sw.copy()
        for r in np.unique(sreg[todo]):
            sel = todo[sreg[todo] == r]
            p, n, ok = self.surface.project(sp[sel], sn[sel], int(r), self.step)
            sp[sel], sn[sel] = p, n
            bad[sel] = ~ok
        tri = self.surface.tri
        t, f = ray_first_hit(sp[todo] - sn[todo] * 1e-9, -sn[todo], tri, max_t=self.max_width)
        facing = np.zeros(len(todo), dtype=bool)
        hit = f >= 0
        facing[hit] = np.einsum("ij,ij->i", self.surface.mesh.face_normals[f[hit]], sn[todo][hit]) < -0.5
        bad[todo] |= ~facing
        sw[todo] = np.where(facing, t, sw[todo])
        return sp, sn, sw, bad


@dataclass(frozen=True)
class _Nodes:
    """The DMG's nodes while it is built: contact (N, 3) m, normal (N, 3), width (N,) m, smooth region
    (N,), sampled point (N,), feasible orientations (N, K) bool and the arcs' first/last samples (N,)."""

    positions: np.ndarray
    normals: np.ndarray
    widths: np.ndarray
    region: np.ndarray
    point: np.ndarray
    masks: np.ndarray
    first: np.ndarray
    last: np.ndarray


@dataclass(frozen=True)
class _SlideChecks:
    """What decides whether a gripper pose collides with the tray: the FCL geometry and tray object,
    the solid's inside test (closed meshes), the analytic pre-check and the curved-surface follower."""

    geom: GripperGeometry
    tray_obj: Any
    solid: Callable | None = None
    precheck: PoseCheck | None = None
    follow: Callable | None = None


@dataclass(frozen=True)
class _Spacing:
    """Lattice step (m), slide-sample spacing (m) and rotation weight (m/rad) of the build."""

    step: float
    slide_step: float
    rotation_weight: float


def _no_edges() -> tuple:
    return np.zeros((0, 2), int), np.zeros(0), np.zeros(0), {"edge_candidates": 0, "edges_rejected_slide": 0}


def _candidates(nodes: _Nodes, samples, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Node pairs (u, v) of neighbouring points of one region whose arcs intersect, and the index of the
    middle of their largest common run of orientations; None when there is none."""
    pt = nodes.point
    pairs = radius_pairs(samples.points, step * math.sqrt(2) * 1.05)
    if len(pairs) == 0:
        return None
    pairs = pairs[samples.region[pairs[:, 0]] == samples.region[pairs[:, 1]]]
    # nodes of each point
    order = np.argsort(pt, kind="stable")
    starts = np.searchsorted(pt[order], np.arange(len(samples.points)))
    ends = np.searchsorted(pt[order], np.arange(len(samples.points)), side="right")
    uu, vv = _node_pairs(pairs, order, starts, ends)
    if len(uu) == 0:
        return None
    inter = nodes.masks[uu] & nodes.masks[vv]
    ok = inter.any(axis=1)
    uu, vv, inter = uu[ok], vv[ok], inter[ok]
    return uu, vv, largest_run_middle(inter)


def _slides_collide(checks: _SlideChecks, nodes: _Nodes, uu, vv, kidx, d, slide_step: float):
    """Which candidate edges' straight slides collide at an interior sample (bool (M,)) and the number
    of interior samples checked."""
    geom = checks.geom
    pos, nrm, wid = nodes.positions, nodes.normals, nodes.widths
    nint = np.maximum(np.ceil(d / slide_step - 1e-9).astype(int) - 1, 0)
    e_id = np.repeat(np.arange(len(uu)), nint)
    rank = np.arange(len(e_id)) - np.repeat(np.cumsum(nint) - nint, nint)  # 0 .. nint - 1 within each edge
    s = (rank + 1).astype(float) / (nint[e_id] + 1)  # the interior fractions j / (nint + 1), j = 1 .. nint
    sp = pos[uu[e_id]] + s[:, None] * (pos[vv[e_id]] - pos[uu[e_id]])
    sn = nrm[uu[e_id]] + s[:, None] * (nrm[vv[e_id]] - nrm[uu[e_id]])
    sn /= np.linalg.norm(sn, axis=1, keepdims=True)
    sw = wid[uu[e_id]] + s * (wid[vv[e_id]] - wid[uu[e_id]])
    sk = kidx[e_id]
    bad = np.zeros(len(sp), dtype=bool)
    if checks.follow is not None:
        sp, sn, sw, bad = checks.follow(sp, sn, sw, nodes.region[uu[e_id]])
    if checks.solid is not None and len(sp):
        rest = np.flatnonzero(~bad)
        bad[rest] = probe_collisions(checks.solid, geom.gripper, sp[rest],
                                     gripper_rotation(sn[rest], geom.thetas[sk[rest]]), sw[rest])
    rest = np.flatnonzero(~bad)
    if len(rest):
        known = None if checks.precheck is None else \
            checks.precheck.classify(sp[rest], gripper_rotation(sn[rest], geom.thetas[sk[rest]]), sw[rest])
        bad[rest] = geom.poses_collide(sp[rest], sn[rest], sw[rest], sk[rest], checks.tray_obj, known=known)
    edge_bad = np.zeros(len(uu), dtype=bool)
    np.logical_or.at(edge_bad, e_id, bad)
    return edge_bad, len(sp)


def _edges(checks: _SlideChecks, nodes: _Nodes, samples, spacing: _Spacing):
    """Candidate neighbour pairs -> intersecting arcs -> collision-free slides.

    Returns the edges (E, 2) (``u < v``, sorted), their lengths (E,) (m, plus the rotation term),
    their slide angles (E,) (rad) and the build's edge counts.
    """
    geom = checks.geom
    k = geom.k
    cand = _candidates(nodes, samples, spacing.step)
    if cand is None:
        return _no_edges()
    uu, vv, kidx = cand
    d = np.linalg.norm(nodes.positions[vv] - nodes.positions[uu], axis=1)
    edge_bad, n_samples = _slides_collide(checks, nodes, uu, vv, kidx, d, spacing.slide_step)
    keep = ~edge_bad
    uu, vv, d, kidx = uu[keep], vv[keep], d[keep], kidx[keep]
    lengths = d.copy()
    if spacing.rotation_weight:
        first, last = nodes.first, nodes.last

        def mid(f, e):
            return geom.thetas[(f + ((e - f) % k) // 2) % k]

        dm = np.abs((mid(first[vv], last[vv]) - mid(first[uu], last[uu]) + np.pi) % TWO_PI - np.pi)
        lengths = lengths + spacing.rotation_weight * dm
    e = np.sort(np.stack([uu, vv], axis=1), axis=1)
    order = np.lexsort((e[:, 1], e[:, 0]))
    stats = {"edge_candidates": int(len(keep)), "edges_rejected_slide": int(edge_bad.sum()), "slide_samples": int(n_samples)}
    return e[order], lengths[order], geom.thetas[kidx][order], stats


def _node_pairs(pairs, order, starts, ends) -> tuple[np.ndarray, np.ndarray]:
    """Every (node of point a, node of point b) for the point pairs (E, 2), pair by pair.

    The nodes of point p are ``order[starts[p]:ends[p]]``; within a pair, a's nodes vary slowest
    (the order of two nested loops). Returns node indices uu, vv, shape (M,) each.
    """
    a, b = pairs[:, 0], pairs[:, 1]
    na, nb = ends[a] - starts[a], ends[b] - starts[b]
    cnt = na * nb
    pid = np.repeat(np.arange(len(pairs)), cnt)
    r = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return order[starts[a][pid] + r // nb[pid]].astype(int), order[starts[b][pid] + r % nb[pid]].astype(int)


def _why_empty(tray: Tray, max_width: float) -> str:
    """Explain why no contact point was kept (the most likely cause first)."""
    ext = tray.mesh.extents
    thin = float(np.min(ext))
    g = tray.config.gripper
    if thin > max_width:
        return (
            f"the gripper '{g.name}' opens {g.max_opening * 1000:g} mm but the tray is {thin * 1000:g} mm thick at its "
            "thinnest: no pinch fits; use a gripper with a wider max_opening"
        )
    return (
        f"no reachable pinch on the tray: no pair of opposite faces within the gripper's {g.max_opening * 1000:g} mm "
        f"opening lies within its {g.reach() * 1000:g} mm reach of a rim; check the mesh and the gripper model"
    )
