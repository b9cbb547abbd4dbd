"""Clearance of a gripper standing at a node: its distance from the tray and from obstacles (WB III-C.1).

The clearance at an angle is the smallest FCL distance from the palm-attached boxes (palm, body) to
the tray mesh and from every box of the gripper (fingers included) to each obstacle. It ranks the
angles of a target node's arc (:mod:`dmgplan.balance.angles`); a batch asks for it at every target
of every row, so two savings are made, both exact (every value returned is the one the plain
double loop over boxes, angles and FCL objects gives):

- The tray part depends only on the node and the angles asked for: it is computed once and kept on
  the tray mesh (:func:`tray_clearance`).
- The obstacle part only lowers a minimum. The distance between two axis-aligned bounding boxes is
  a lower bound of the distance between the shapes inside them, so a (box, obstacle part) pair
  whose bounds are farther apart than the minimum found so far cannot change it and is not
  queried (:func:`aabb_gap`); only the other pairs go to FCL.
"""

from __future__ import annotations

import numpy as np

from dmgplan.dmg.collision import box_objects, place_box, tray_object

PREFILTER_MARGIN = 1e-6
"""Slack (m) of the bounds pre-filter: a pair is skipped only when its bounds' gap exceeds the
current minimum (and 0) by more than this, far above FCL's round-off on box distances."""

_CACHE_KEY = "gripper_tray_clearance"
_CACHE_MAX = 50_000


def aabb_gap(lo1, hi1, lo2, hi2) -> np.ndarray:
    """Euclidean distance (m) between axis-aligned boxes, 0 where they overlap, broadcast.

    A lower bound of the distance between any shapes inside them.

    Parameters
    ----------
    lo1, hi1, lo2, hi2 : array_like, shape (..., 3)
        Lower and upper corners (m).

    Returns
    -------
    ndarray, shape (...)
    """
    gap = np.maximum(np.maximum(np.asarray(lo2) - hi1, np.asarray(lo1) - hi2), 0.0)
    return np.sqrt(np.add.reduce(gap * gap, axis=-1))  # np.sum's own reduction, called directly


def _obstacle_parts(obstacles) -> tuple[list, np.ndarray, np.ndarray]:
    """FCL objects of obstacles with their bounds: (objects, lo (M, 3), hi (M, 3)).

    An :class:`dmgplan.dmg.obstacles.Obstacle` made of one object per part (boxes, a gripper body)
    gives each object its part's bounds, one of a single object its bounds; a bare
    ``fcl.CollisionObject`` gets infinite bounds (never skipped).
    """
    objs, lo, hi = [], [], []
    for ob in obstacles or ():
        parts = getattr(ob, "objs", None)
        if parts is None:
            objs.append(ob)
            lo.append(np.full(3, -np.inf))
            hi.append(np.full(3, np.inf))
            continue
        plo, phi = getattr(ob, "part_lo", None), getattr(ob, "part_hi", None)
        if plo is not None and len(plo) == len(parts):
            pairs = zip(plo, phi)
        elif len(parts) == 1:
            pairs = [(ob.lo, ob.hi)]
        else:  # bounds that do not match the objects: the whole obstacle's
            pairs = [(ob.lo, ob.hi)] * len(parts)
        for o, (a, b) in zip(parts, pairs):
            objs.append(o)
            lo.append(np.asarray(a, float))
            hi.append(np.asarray(b, float))
    if not objs:
        return [], np.zeros((0, 3)), np.zeros((0, 3))
    return objs, np.array(lo), np.array(hi)


def _box_distances(box, R, pos, target, req) -> np.ndarray:
    """FCL distance (m) of one gripper box ``(center, size)`` at rotations R (m, 3, 3) to ``target``.

    One FCL box is made and moved to each pose (:func:`dmgplan.dmg.collision.place_box`: the
    transform :func:`box_objects` would give it), not one object per angle.
    """
    import fcl

    out = np.empty(len(R))
    c, _ = box
    (o,) = box_objects([box], R[0], pos) if len(R) else (None,)
    distance, result = fcl.distance, fcl.DistanceResult
    for i in range(len(R)):
        if i:
            place_box(o, c, R[i], pos)
        out[i] = distance(o, target, req, result())
    return out


_ROTATIONS: dict[tuple[bytes, bytes], np.ndarray] = {}


def _rotations(normal, thetas: np.ndarray) -> np.ndarray:
    """:func:`dmgplan.geometry.frames.gripper_rotation` (m, 3, 3) of one normal and the angles,
    kept per (normal, angles): a node's arc samples are asked for at every row (read-only)."""
    from dmgplan.geometry.frames import gripper_rotation

    n = np.asarray(normal, float)
    key = (n.tobytes(), thetas.tobytes())
    R = _ROTATIONS.get(key)
    if R is None:
        if len(_ROTATIONS) >= _CACHE_MAX:
            _ROTATIONS.clear()
        R = _ROTATIONS[key] = gripper_rotation(n, thetas)
        R.setflags(write=False)
    return R


def _gripper_key(gripper, width: float) -> tuple:
    return (gripper.clearance, float(width), tuple((b.attach, b.center.tobytes(), b.size.tobytes()) for b in gripper.boxes))


def tray_clearance(tray, position, normal, width: float, thetas, rotations=None) -> np.ndarray:
    """Smallest FCL distance (m) from the palm-attached boxes to the tray mesh, per angle, shape (m,).

    ``inf`` where the gripper has no palm-attached box. Remembered on the tray mesh by the contact,
    the width, the gripper model and the exact angles, so a node asked again (every row of a batch)
    costs a dictionary look-up.

    Parameters
    ----------
    tray : Tray
    position, normal : array_like, shape (3,)
        Contact (m) and outward unit normal.
    width : float
        Pinch width (m).
    thetas : array_like, shape (m,)
        Angles (rad).
    rotations : ndarray, shape (m, 3, 3), optional
        The gripper rotations at these angles (computed when not given).
    """
    import fcl

    th = np.atleast_1d(np.asarray(thetas, dtype=float))
    p = np.asarray(position, float)
    n = np.asarray(normal, float)
    gripper = tray.config.gripper
    derived = getattr(tray.mesh, "derived", None)
    cache = derived.setdefault(_CACHE_KEY, {}) if isinstance(derived, dict) else {}
    key = (p.tobytes(), n.tobytes(), th.tobytes(), _gripper_key(gripper, width))
    hit = cache.get(key)
    if hit is not None:
        return hit.copy()
    R = _rotations(n, th) if rotations is None else rotations
    tray_obj = tray_object(tray.mesh)
    req = fcl.DistanceRequest()
    out = np.full(len(th), np.inf)
    for b, (_, c, s) in zip(gripper.boxes, gripper.boxes_at(float(width))):
        if b.attach == "palm":
            out = np.minimum(out, _box_distances((c, s), R, p, tray_obj, req))
    if len(cache) >= _CACHE_MAX:
        cache.clear()
    cache[key] = out
    out.setflags(write=False)
    return out.copy()


def gripper_clearance(dmg, node: int, thetas, tray, obstacles=None) -> np.ndarray:
    """Clearance (m) of the gripper at a node for several angles, shape (m,).

    The distance from the palm-attached boxes (palm and body) to the tray mesh
    (:func:`tray_clearance`), and from every box of the gripper (fingers included) to each
    obstacle, minimised; FCL distance queries on box primitives, skipping the (box, obstacle part)
    pairs whose bounds are provably farther apart than the minimum so far (:func:`aabb_gap`).
    Negative values mean a collision.

    Parameters
    ----------
    dmg : DMG
    node : int
    thetas : array_like, shape (m,)
        Orientation angles (rad).
    tray : Tray
        Its mesh and gripper model (``tray.config.gripper``).
    obstacles : sequence of Obstacle or fcl.CollisionObject, optional
    """
    import fcl

    th = np.atleast_1d(np.asarray(thetas, dtype=float))
    gripper = tray.config.gripper
    width = float(dmg.widths[node])
    pos = dmg.positions[node]
    R = _rotations(dmg.normals[node], th)  # (m, 3, 3)
    out = tray_clearance(tray, pos, dmg.normals[node], width, th, R)
    objs, olo, ohi = _obstacle_parts(obstacles)
    if not objs:
        return out
    req = fcl.DistanceRequest()
    absR = np.abs(R)
    for _, c, s in gripper.boxes_at(width):
        centre = pos + R @ c  # (m, 3)
        half = absR @ (s / 2)
        gaps = aabb_gap((centre - half)[:, None], (centre + half)[:, None], olo[None], ohi[None])  # (m, M)
        o, at = None, -1  # one FCL box, moved to the angle of each query (place_box)
        for i, j in zip(*np.nonzero(gaps <= np.maximum(out, 0.0)[:, None] + PREFILTER_MARGIN)):
            if not gaps[i, j] <= max(out[i], 0.0) + PREFILTER_MARGIN:  # out[i] fell since the mask
                continue
            if o is None:
                (o,) = box_objects([(c, s)], R[i], pos)
            elif at != i:
                place_box(o, c, R[i], pos)
            at = i
            d = fcl.distance(o, objs[j], req, fcl.DistanceResult())
            if d < out[i]:
                out[i] = d
    return out
