"""Collision and surface checks of re-sampled poses with the checker's own kernel (:mod:`dmgplan.check.sat`).

Every re-sampled pose of the moving gripper, and both start poses, are tested against the tray
mesh (its triangles, and its solid for a box wholly inside the material), every object and the
other gripper at its held pose; every contact must lie within :data:`SURFACE_TOL` of the mesh.
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.check import sat
from dmgplan.check.gripper import GripperBoxes

SURFACE_TOL = 5e-4
"""Largest distance (m) of a contact from the tray surface."""


def _pairs_near(ca, ra, cb, rb):
    """Index pairs (i, j) whose bounding spheres (centres (I, 3), (J, 3), radii) come close."""
    d = np.linalg.norm(ca[:, None, :] - cb[None, :, :], axis=2)
    return np.nonzero(d <= np.asarray(ra)[:, None] + np.asarray(rb)[None, :] + 1e-6)


def _tray_hits(C, R, H, triangles) -> np.ndarray:
    """Boxes (centres (M, 3), axes (M, 3, 3), halves (M, 3)) touching the tray's triangles or
    inside its solid; (M,) bool."""
    tc = triangles.mean(axis=1)
    tr = np.linalg.norm(triangles - tc[:, None, :], axis=2).max(axis=1)
    rb = np.linalg.norm(H, axis=1)
    hit = np.zeros(len(C), bool)
    for s in range(0, len(C), 2048):
        i, j = _pairs_near(C[s:s + 2048], rb[s:s + 2048], tc, tr)
        if len(i):
            ok = sat.box_triangle_overlap(C[s + i], R[s + i], H[s + i], triangles[j])
            np.logical_or.at(hit, s + i[ok], True)
    lo, hi = triangles.reshape(-1, 3).min(axis=0), triangles.reshape(-1, 3).max(axis=0)
    cand = np.flatnonzero(~hit & np.all((C >= lo) & (C <= hi), axis=1))
    if len(cand):
        hit[cand] = sat.winding_number(C[cand], triangles) > 0.5
    return hit


def _box_hits(C, R, H, obstacles) -> np.ndarray:
    """(M, O) bool: box m touches obstacle o (:class:`dmgplan.check.world.Box`)."""
    out = np.zeros((len(C), len(obstacles)), bool)
    for k, ob in enumerate(obstacles):
        rb = np.linalg.norm(H, axis=1)
        near = np.flatnonzero(np.linalg.norm(C - ob.center, axis=1) <= rb + np.linalg.norm(ob.size) / 2 + 1e-6)
        if len(near):
            m = len(near)
            out[near, k] = sat.boxes_overlap(C[near], R[near], H[near], np.broadcast_to(ob.center, (m, 3)),
                                             np.broadcast_to(ob.rotation, (m, 3, 3)), np.broadcast_to(ob.size / 2, (m, 3)))
    return out


def collisions(motion, world) -> dict:
    """The ``motion_collision_free`` check of a :class:`dmgplan.check.motion.Motion`."""
    boxes = GripperBoxes(world.tray.config.gripper)
    Cn, Rn, half = boxes.place(motion.P, motion.Nrm, motion.W, motion.A)  # (N, B, 3), (N, 3, 3)
    N, B = Cn.shape[:2]
    C = Cn.reshape(-1, 3)
    R = np.repeat(Rn, B, axis=0)
    H = np.tile(half, (N, 1))
    hit_what: list[tuple[np.ndarray, str]] = []
    tri = np.asarray(world.tray.mesh.triangles, float)
    hit_what.append((_tray_hits(C, R, H, tri).reshape(N, B).any(axis=1), "the tray"))
    if world.objects:
        ob = _box_hits(C, R, H, world.objects).reshape(N, B, -1).any(axis=1)
        for k, o in enumerate(world.objects):
            hit_what.append((ob[:, k], f"object {o.name}"))
    Co, Ro, _ = boxes.place(*motion.other)
    # every box of this gripper against every box of the other, pose by pose
    ia, ib = np.meshgrid(np.arange(B), np.arange(B), indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    pa = np.repeat(np.arange(N), len(ia))
    cross = sat.boxes_overlap(Cn[pa, np.tile(ia, N)], Rn[pa], half[np.tile(ia, N)],
                              Co[pa, np.tile(ib, N)], Ro[pa], half[np.tile(ib, N)])
    hit_what.append((cross.reshape(N, -1).any(axis=1), "the other gripper"))
    first = None
    for hit, what in hit_what:
        if hit.any():
            k = int(np.argmax(hit))
            if first is None or k < first[0]:
                first = (k, what)
    if first is not None:
        k, what = first
        i, g = int(motion.sample[k]), int(motion.gripper[k])
        when = "at its start pose" if i < 0 else f"on the way to sample {i}"
        out = {"ok": False, "detail": f"gripper {g}'s body touches {what} {when} ({motion.what[k]}) at "
                                      f"{np.round(motion.P[k], 4).tolist()} m, angle {math.degrees(motion.A[k]) % 360:.1f} deg",
               "while": motion.what[k]}
        return out
    n_obj = len(world.objects)
    return {"ok": True, "detail": f"{N} poses (<= 1 mm, <= 1 deg, both grippers): no gripper box touches the tray, "
                                  f"the {n_obj} objects or the other gripper (margin {sat.MARGIN * 1e6:.1f} um)"}


def on_surface(motion, world) -> dict:
    """The ``contacts_on_surface`` check: every re-sampled contact within :data:`SURFACE_TOL` of the mesh."""
    return points_on_surface(motion.P, motion.gripper, motion.sample, world)


def points_on_surface(P, grippers, samples, world) -> dict:
    """Contacts (N, 3) of ``grippers`` (N,) at trajectory ``samples`` (N,) within :data:`SURFACE_TOL`
    of the tray mesh (a hole is not surface)."""
    tri = np.asarray(world.tray.mesh.triangles, float)
    d = sat.point_triangle_distance(P, tri)
    bad = np.flatnonzero(d > SURFACE_TOL)
    if len(bad):
        k = int(bad[0])
        return {"ok": False, "detail": f"gripper {int(grippers[k])}'s contact {np.round(P[k], 4).tolist()} m "
                                       f"is {d[k] * 1000:.2f} mm off the tray surface (sample {int(samples[k])})"}
    return {"ok": True, "detail": f"{len(d)} contacts within {SURFACE_TOL * 1000:.1f} mm of the tray surface "
                                  f"(largest {d.max() * 1000:.3f} mm)"}
