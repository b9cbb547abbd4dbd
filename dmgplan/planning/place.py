"""Where to put an object: every placement of a box on the tray's top face, with the grippers held still.

The grippers hold the tray at fixed nodes and do not slide. A new object, an axis-aligned box of
size ``(sx, sy, sz)`` (m) and mass ``m`` (kg), rests on the tray's top face with its centre on a
grid. A placement is feasible when its footprint lies on the face, the box is clear of both
grippers' bodies (FCL, the DMG's gripper model) and of the objects already on the tray, and both
arms stay within their payload and torque limits. For each placement the wrench model of WB eq.
1-9 gives the per-arm forces and the torque and force errors; the best placement has the least
torque error, ties going to the most margin from the limits (docs/theory.md#where-to-place-an-object).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.errors import InfeasibleError, InputError, mass_error
from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force

SCHEMA = schemas.PLACE

TIE_NM = 1e-9
"""Torque errors (N m) closer than this are a tie (decided by the margin)."""

STATUS = ("ok", "off the face", "hits a gripper", "hits an object", "force limit", "torque limit")
"""Per-cell status codes of the placement grid, in the order the constraints are checked."""


# ---------------------------------------------------------------------------- the top face
def top_face(tray, tol: float = 5e-4) -> np.ndarray:
    """The tray's top face as x-y triangles (m), shape (F, 3, 2), and its height (m).

    The up-facing triangles (normal within ~8 degrees of +z) whose vertices lie within ``tol`` of
    the highest such triangle.

    Raises
    ------
    InputError
        The tray's up is not along +z of its frame, or it has no up-facing face.
    """
    up = tray.up
    if up[2] < 0.99:
        raise InputError(f"placement needs a tray whose up (against gravity) is +z of its frame, got {np.round(up, 3).tolist()}")
    m = tray.mesh.mesh
    v = np.asarray(m.vertices)
    f = np.asarray(m.faces)[np.asarray(m.face_normals)[:, 2] > 0.99]
    if len(f) == 0:
        raise InputError("the tray has no up-facing face to place an object on")
    z = v[f][:, :, 2]
    top = z.max()
    sel = np.all(z >= top - tol, axis=1)
    return v[f[sel]][:, :, :2], float(top)


def _clip(poly: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon (k, 2) to the rectangle ``[lo, hi]``."""
    for axis, bound, keep_below in ((0, lo[0], False), (0, hi[0], True), (1, lo[1], False), (1, hi[1], True)):
        if len(poly) == 0:
            break
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            ina = a[axis] <= bound if keep_below else a[axis] >= bound
            inb = b[axis] <= bound if keep_below else b[axis] >= bound
            if ina:
                out.append(a)
            if ina != inb:
                t = (bound - a[axis]) / (b[axis] - a[axis])
                out.append(a + t * (b - a))
        poly = np.array(out).reshape(-1, 2)
    return poly


def _area(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def on_face(tris: np.ndarray, lo: np.ndarray, hi: np.ndarray, rel: float = 1e-9) -> bool:
    """True when the rectangle ``[lo, hi]`` (m, x-y) lies on the union of the face's triangles.

    Exact up to round-off: the triangles of a face do not overlap, so the rectangle lies on their
    union iff the areas of its intersections with them add up to its own area.
    """
    area = float(np.prod(hi - lo))
    tlo, thi = tris.min(axis=1), tris.max(axis=1)
    near = np.all((tlo < hi) & (thi > lo), axis=1)
    covered = sum(_area(_clip(t, lo, hi)) for t in tris[near])
    return covered >= area * (1.0 - rel)


def on_face_all(tris: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """:func:`on_face` of many rectangles ``[lo[k], hi[k]]`` (K, 2), shape (K,) of bool.

    When the face is convex (the triangles' areas add up to their convex hull's), a rectangle lies
    on it iff its four corners do: a vectorised half-plane test. Otherwise :func:`on_face` per
    rectangle.
    """
    from scipy.spatial import ConvexHull

    pts = tris.reshape(-1, 2)
    hull = ConvexHull(pts)
    x, y = tris[:, :, 0], tris[:, :, 1]
    area = 0.5 * np.abs((x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])).sum()
    if abs(area - hull.volume) > 1e-9 * hull.volume:
        return np.array([on_face(tris, a, b) for a, b in zip(lo, hi)], dtype=bool)
    A, b = hull.equations[:, :2], hull.equations[:, 2]  # A x + b <= 0 inside
    scale = float(np.abs(pts).max())
    ok = np.ones(len(lo), dtype=bool)
    for cx in (lo[:, 0], hi[:, 0]):
        for cy in (lo[:, 1], hi[:, 1]):
            ok &= np.all(np.outer(cx, A[:, 0]) + np.outer(cy, A[:, 1]) + b <= 1e-12 * scale, axis=1)
    return ok


# ---------------------------------------------------------------------------- placements
@dataclass
class PlaceProblem:
    """Everything a placement search needs.

    Attributes
    ----------
    tray : Tray
    dmg : DMG
    start : (int, int)
        The nodes the grippers hold (they do not slide).
    angles : (float, float)
        The grippers' orientations (rad) at those nodes.
    size : ndarray, shape (3,)
        The new box's extents (m).
    mass : float
        Its mass (kg), > 0.
    objects : list of TrayObject
        Objects already on the tray (obstacles and mass).
    step : float
        Grid step (m) of the box's centre.
    """

    tray: Any
    dmg: Any
    start: tuple[int, int]
    angles: tuple[float, float]
    size: np.ndarray
    mass: float
    objects: list
    step: float = 0.005

    def __post_init__(self):
        self.size = np.asarray(self.size, float).reshape(-1)
        if self.size.size != 3 or not np.all(np.isfinite(self.size)) or np.any(self.size <= 0):
            raise InputError(f"the object's size must be 3 positive numbers (m), got {self.size.tolist()}")
        if not (math.isfinite(self.mass) and self.mass > 0):
            raise mass_error("the object's mass", self.mass, positive=True)
        if not (math.isfinite(self.step) and self.step > 0):
            raise InputError(f"the grid step must be a positive length (m), got {self.step}")

    @classmethod
    def create(cls, tray, dmg, size, mass: float, objects: Sequence = (), start: Sequence | None = None,
               step: float = 0.005, angle_rule: str = "clearance") -> PlaceProblem:
        """A placement problem with the grippers at ``start`` (node ids, labels or points; default the
        tray's start grasps), oriented by the target-angle rule with the objects as obstacles
        (:func:`dmgplan.balance.angles.target_angle`)."""
        from dmgplan.balance.angles import target_angle
        from dmgplan.balance.problem import resolve_start
        from dmgplan.dmg.objects import object_obstacle

        refs = list(tray.start_points().values()) if start is None else list(start)
        if len(refs) != 2:
            raise InputError(f"give two start grasps (gripper 1 and 2), got {len(refs)}")
        nodes = tuple(resolve_start(dmg, r, gripper=g) for g, r in enumerate(refs, start=1))
        if nodes[0] == nodes[1]:
            raise InputError(f"grippers 1 and 2 hold the same node ({nodes[0]}); give two distinct grasps")
        obs = [object_obstacle(o) for o in objects]
        angles = tuple(float(target_angle(dmg, n, tray, obs, angle_rule).angle) for n in nodes)
        return cls(tray, dmg, nodes, angles, size, float(mass), list(objects), float(step))


def grid_centres(tris: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid of x and y values (m): the multiples of ``step`` within the face's bounds."""
    lo, hi = tris.reshape(-1, 2).min(axis=0), tris.reshape(-1, 2).max(axis=0)
    xs = np.arange(math.ceil(lo[0] / step - 1e-9), math.floor(hi[0] / step + 1e-9) + 1) * step
    ys = np.arange(math.ceil(lo[1] / step - 1e-9), math.floor(hi[1] / step + 1e-9) + 1) * step
    return xs, ys


def _gripper_obstacles(p: PlaceProblem) -> list:
    from dmgplan.dmg.collision import GripperGeometry
    from dmgplan.dmg.obstacles import Obstacle

    geom = GripperGeometry(p.tray.config.gripper, p.dmg.resolution.angle_samples)
    d = p.dmg
    return [Obstacle.gripper(geom, d.positions[n], d.normals[n], d.widths[n], a, f"gripper {g}")
            for g, (n, a) in enumerate(zip(p.start, p.angles), start=1)]


def _hits(box_lo: np.ndarray, box_hi: np.ndarray, obstacle) -> bool:
    """The solid box ``[box_lo, box_hi]`` intersects the obstacle (bounds first, then FCL)."""
    import fcl

    from dmgplan.dmg.collision import box_objects

    if np.any(box_hi <= obstacle.lo) or np.any(box_lo >= obstacle.hi):
        return False
    box = box_objects([(0.5 * (box_lo + box_hi), box_hi - box_lo)], np.eye(3), np.zeros(3))[0]
    req = fcl.CollisionRequest()
    return any(fcl.collide(box, o, req, fcl.CollisionResult()) > 0 for o in obstacle.objs)


def _geometry_status(p: PlaceProblem, tris, top, xs, ys) -> np.ndarray:
    """Per-cell status (ny, nx) of int: 0 ok so far, 1 off the face, 2 hits a gripper, 3 hits an object."""
    from dmgplan.dmg.objects import object_obstacle

    half = p.size / 2
    grippers = _gripper_obstacles(p)
    objs = [object_obstacle(o) for o in p.objects]
    st = np.zeros((len(ys), len(xs)), dtype=int)
    z = top + half[2]
    X, Y = np.meshgrid(xs, ys)
    c = np.stack([X.ravel(), Y.ravel()], axis=1)
    face = on_face_all(tris, c - half[:2], c + half[:2]).reshape(st.shape)
    st[~face] = 1
    for iy, y in enumerate(ys):
        for ix, x in enumerate(xs):
            if not face[iy, ix]:
                continue
            lo, hi = np.array([x, y]) - half[:2], np.array([x, y]) + half[:2]
            blo, bhi = np.array([lo[0], lo[1], top]), np.array([hi[0], hi[1], z + half[2]])
            if any(_hits(blo, bhi, g) for g in grippers):
                st[iy, ix] = 2
            elif any(_hits(blo, bhi, o) for o in objs):
                st[iy, ix] = 3
    return st


def placement_wrenches(p: PlaceProblem, centres: np.ndarray):
    """Wrenches at the held grasps for the new box at ``centres`` (K, 3) (m) (WB eq. 1-9).

    Returns
    -------
    GraspWrenches
        Vectorised over the K placements.
    """
    tray = p.tray
    m0 = tray.config.mass + sum(o.mass for o in p.objects)
    c0 = tray.config.mass * tray.com + sum((o.mass * o.com for o in p.objects), np.zeros(3))
    M = m0 + p.mass
    com = (c0[None, :] + p.mass * centres) / M
    f = gravity_force(M, tray.config.gravity)
    gp = p.dmg.grasp_points
    return grasp_wrenches(gp[p.start[0]], gp[p.start[1]], com, f)


def zero_torque_line(p: PlaceProblem, z: float, bounds) -> dict | None:
    """Centres (m, at height ``z``) where the torque error vanishes, when they form a line.

    ``tau_e`` is affine in the centre's x, y (``A c + b``, A of shape (3, 2) from three
    evaluations); the zero set is a line when A has rank 1 and ``-b`` lies in its range. The line is
    clipped to ``bounds`` (``(lo, hi)``, x-y, m); None when it misses them or is not a line.
    """
    pts = np.array([[0.0, 0.0, z], [1.0, 0.0, z], [0.0, 1.0, z]])
    tau = placement_wrenches(p, pts).tau_e
    b = tau[0]
    A = np.stack([tau[1] - b, tau[2] - b], axis=1)
    U, s, Vt = np.linalg.svd(A)
    if s[0] == 0 or s[1] > 1e-9 * s[0]:
        return None
    c0 = -(U[:, 0] @ b) / s[0] * Vt[0]
    if np.linalg.norm(A @ c0 + b) > 1e-9 * max(np.linalg.norm(b), 1e-12):
        return None
    d = Vt[1]
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    tmin, tmax = -math.inf, math.inf
    for k in range(2):
        if abs(d[k]) < 1e-15:
            if not lo[k] <= c0[k] <= hi[k]:
                return None
            continue
        t1, t2 = (lo[k] - c0[k]) / d[k], (hi[k] - c0[k]) / d[k]
        tmin, tmax = max(tmin, min(t1, t2)), min(tmax, max(t1, t2))
    if tmin > tmax:
        return None
    return {"point": c0.tolist(), "direction": d.tolist(),
            "segment": [(c0 + tmin * d).tolist(), (c0 + tmax * d).tolist()]}


def _record(c, w, k, limits) -> dict[str, Any]:
    f1, f2, t = float(w.force1[k]), float(w.force2[k]), float(w.torque[k])
    return {"center": [float(x) for x in c], "torque_error_Nm": float(w.torque_error[k]),
            "force_error_N": float(w.force_error[k]), "force_N": [f1, f2], "torque_Nm": t,
            "margin": margin(f1, f2, t, limits)}


def margin(f1: float, f2: float, tau: float, limits) -> float:
    """Smallest relative margin from the limits: ``min(1 - |f_i| / F_max, 1 - |tau| / T_max)``."""
    return float(min(1.0 - f1 / limits.force, 1.0 - f2 / limits.force, 1.0 - tau / limits.torque))


def best_index(records: Sequence[dict]) -> int:
    """Index of the least torque error; ties (within :data:`TIE_NM`) to the most margin, then the first."""
    te = np.array([r["torque_error_Nm"] for r in records])
    tied = np.flatnonzero(te <= te.min() + TIE_NM)
    mg = np.array([records[i]["margin"] for i in tied])
    return int(tied[int(np.argmax(mg))])


def place(p: PlaceProblem) -> dict[str, Any]:
    """Evaluate every placement on the grid; returns the ``dmgplan.place/1`` document.

    Raises
    ------
    InfeasibleError
        No placement is feasible; the message names the binding constraint.
    """
    t0 = time.perf_counter()
    tris, top = top_face(p.tray)
    xs, ys = grid_centres(tris, p.step)
    if len(xs) == 0 or len(ys) == 0:
        raise InfeasibleError(f"the grid step {p.step * 1000:g} mm leaves no grid point on the top face")
    st = _geometry_status(p, tris, top, xs, ys)
    X, Y = np.meshgrid(xs, ys)
    z = top + p.size[2] / 2
    C = np.stack([X.ravel(), Y.ravel(), np.full(X.size, z)], axis=1)
    w = placement_wrenches(p, C)
    lim = p.tray.config.limits
    s = st.ravel()
    geo_ok = s == 0
    s[geo_ok & ((w.force1 > lim.force) | (w.force2 > lim.force))] = 4
    s[(s == 0) & (w.torque > lim.torque)] = 5
    st = s.reshape(st.shape)
    ok = np.flatnonzero(s == 0)
    records = [_record(C[k], w, k, lim) for k in ok]
    face_lo, face_hi = tris.reshape(-1, 2).min(axis=0), tris.reshape(-1, 2).max(axis=0)
    grid = PlaceGrid(xs, ys, z, st, w.torque_error.reshape(st.shape))
    doc = _document(p, grid, records, zero_torque_line(p, z, (face_lo, face_hi)), time.perf_counter() - t0)
    if not records:
        raise InfeasibleError(_binding(st, w, lim))
    return doc


def _binding(st: np.ndarray, w, lim) -> str:
    """Why no placement is feasible: the constraint that removed the last candidates."""
    n = st.size
    counts = {STATUS[k]: int((st == k).sum()) for k in range(1, len(STATUS))}
    if counts["off the face"] == n:
        return f"no placement is feasible: the object's footprint fits on the top face nowhere on the grid ({n} centres)"
    geo = st >= 4
    if not geo.any():
        binding = "hits a gripper" if counts["hits a gripper"] >= counts["hits an object"] else "hits an object"
        what = "the grippers' bodies" if binding == "hits a gripper" else "the objects already on the tray"
        return (f"no placement is feasible: every placement on the face collides with {what} "
                f"({counts['hits a gripper']} hit a gripper, {counts['hits an object']} an object)")
    g = geo.ravel()
    fmax = float(np.maximum(w.force1, w.force2)[g].min())
    tmin = float(w.torque[g].min())
    force = (f"the arms' payload limit (the least peak arm force over the {int(g.sum())} clear placements is "
             f"{fmax:.3f} N > {lim.force:.3f} N)")
    torque = (f"the arms' torque limit (the least torque over the {int(g.sum())} clear placements is "
              f"{tmin:.4f} N m > {lim.torque:.4f} N m)")
    if not counts["torque limit"]:
        return f"no placement is feasible: binding constraint: {force}"
    if not counts["force limit"]:
        return f"no placement is feasible: binding constraint: {torque}"
    return (f"no placement is feasible: {counts['force limit']} clear placements exceed the payload limit and "
            f"{counts['torque limit']} the torque limit; {force}; {torque}")


@dataclass(frozen=True)
class PlaceGrid:
    """The evaluated grid of box centres.

    Attributes
    ----------
    xs, ys : ndarray, shapes (nx,), (ny,)
        The centres' x and y (m, tray frame).
    z : float
        The centres' height (m): the top face plus half the box.
    status : ndarray, shape (ny, nx)
        Each centre's :data:`STATUS` code.
    torque_error : ndarray, shape (ny, nx)
        |tau_e| (N m) with the box at each centre.
    """

    xs: np.ndarray
    ys: np.ndarray
    z: float
    status: np.ndarray
    torque_error: np.ndarray


def _document(p: PlaceProblem, grid: PlaceGrid, records, line, elapsed) -> dict[str, Any]:
    from dmgplan.planning.planner import provenance

    d = p.dmg
    xs, ys, z, st, te = grid.xs, grid.ys, grid.z, grid.status, grid.torque_error
    best = records[best_index(records)] if records else None
    return {
        "schema": SCHEMA,
        **provenance(p.tray, d),
        "object": {"size": p.size.tolist(), "mass_kg": p.mass},
        "objects": [o.to_dict() for o in p.objects],
        "grippers": {str(g): {"node": int(n), "grasp_point": d.grasp_points[n].tolist(), "position": d.positions[n].tolist(),
                              "normal": d.normals[n].tolist(), "width": float(d.widths[n]), "angle": float(a)}
                     for g, (n, a) in enumerate(zip(p.start, p.angles), start=1)},
        "limits": p.tray.config.limits.to_dict(),
        "grid": {"step_m": p.step, "x": xs.tolist(), "y": ys.tolist(), "z": z,
                 "status_codes": list(STATUS), "status": st.tolist(), "torque_error_Nm": te.tolist()},
        "best": best,
        "placements": records,
        "zero_torque_line": line,
        "counts": {STATUS[k]: int((st == k).sum()) for k in range(len(STATUS))},
        "compute_time_s": elapsed,
    }
