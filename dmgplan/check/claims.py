"""Checks of what a plan says about itself and its world against the world and the DMG.

Each function returns one check ``{"ok": bool, "detail": str}``.
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.check.motion import POSE_TOL, TWO_PI, gripper_paths, in_arcs
from dmgplan.check.world import UNVERIFIED, Box
from dmgplan.check.wrench import close


def _ok(detail: str) -> dict:
    return {"ok": True, "detail": detail}


def _fail(detail: str) -> dict:
    return {"ok": False, "detail": detail}


def ends(doc: dict) -> dict[str, dict[int, int]]:
    """Start and final nodes of both grippers: {"before": {1: n, 2: n}, "after": {...}}."""
    t = doc["reached"] if "gait" in doc else doc["targets"]
    return {"before": {g: int(doc["start"][str(g)]["node"]) for g in (1, 2)},
            "after": {g: int(t[str(g)]["node"]) for g in (1, 2)}}


def check_walks(doc: dict, dmg) -> dict:
    """``paths_walk_dmg``: every path (gait: run) is a walk on DMG edges from its gripper's start
    node (or the end of its previous run), ending at its target."""
    adj = {(int(u), int(v)) for u, v in dmg.edges} | {(int(v), int(u)) for u, v in dmg.edges}
    at = dict(ends(doc)["before"])
    runs = doc["gait"]["runs"] if "gait" in doc else doc["paths"]
    for r in runs:
        g, nodes = int(r["gripper"]), [int(n) for n in r["nodes"]]
        if nodes[0] != at[g]:
            return _fail(f"gripper {g}'s path starts at node {nodes[0]}, not at {at[g]}")
        for a, b in zip(nodes[:-1], nodes[1:]):
            if (a, b) not in adj:
                return _fail(f"gripper {g}'s path jumps from node {a} to node {b}: no DMG edge joins them")
        at[g] = nodes[-1]
    for g, n in ends(doc)["after"].items():
        if at[g] != n:
            return _fail(f"gripper {g} ends at node {at[g]}, not at its target {n}")
    return _ok(f"{len(runs)} paths, every step a DMG edge, from the start nodes to the targets")


def _inside(poly: np.ndarray, xy: np.ndarray) -> bool:
    """Point in polygon (even-odd rule), the boundary included within 1e-9 m."""
    x, y = float(xy[0]), float(xy[1])
    inside = False
    for (x0, y0), (x1, y1) in zip(poly, np.roll(poly, -1, axis=0)):
        seg = np.array([x1 - x0, y1 - y0])
        L2 = float(seg @ seg)
        f = 0.0 if L2 == 0 else min(max(((x - x0) * seg[0] + (y - y0) * seg[1]) / L2, 0.0), 1.0)
        if math.hypot(x - x0 - f * seg[0], y - y0 - f * seg[1]) <= 1e-9:
            return True
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def check_regions(doc: dict, world) -> dict:
    """``targets_in_regions``: each target's grasp point (x, y) in its gripper's region (the
    tray config's), and the plan's copy of the regions equal to them."""
    dmg = world.dmg
    for g, n in ends(doc)["after"].items():
        gp = dmg.positions[n] - dmg.normals[n] * dmg.widths[n] / 2
        if not _inside(world.regions[g], gp[:2]):
            return _fail(f"gripper {g}'s target node {n} at ({gp[0]:.4f}, {gp[1]:.4f}) m is outside its region")
    for g in (1, 2):
        claim = np.asarray(doc["regions"][str(g)]["polygon"], float)
        mine = world.regions[g]
        if claim.shape != mine.shape or not np.allclose(claim, mine, atol=1e-9):
            return _fail(f"the plan's region of gripper {g} {claim.round(4).tolist()} m is not the tray's {mine.round(4).tolist()} m")
    return _ok("both targets lie in their own gripper's region (the tray config's)")


def check_poses(doc: dict, world, finals: dict[int, list]) -> dict:
    """``start_and_targets``: the plan's start and target grasps are their DMG nodes' (position,
    normal, grasp point), their angles lie in the nodes' arcs, and the motion ends at the targets."""
    dmg = world.dmg
    tkey = "reached" if "gait" in doc else "targets"
    for key in ("start", tkey):
        for g in (1, 2):
            e = doc[key][str(g)]
            n = int(e["node"])
            gp = dmg.positions[n] - dmg.normals[n] * dmg.widths[n] / 2
            for name, mine in (("position", dmg.positions[n]), ("normal", dmg.normals[n]), ("grasp_point", gp)):
                if name in e and np.abs(np.asarray(e[name], float) - mine).max() > POSE_TOL:
                    return _fail(f"{key}.{g}.{name} {np.round(e[name], 5).tolist()} is not node {n}'s {np.round(mine, 5).tolist()}")
            if not in_arcs(dmg, np.array([n]), np.array([float(e["angle"])]))[0]:
                return _fail(f"{key}.{g}.angle {math.degrees(e['angle']):.2f} deg is outside node {n}'s arc "
                             f"{math.degrees(dmg.arc_start[n]):.1f}..{math.degrees(dmg.arc_end[n]):.1f} deg")
    for g in (1, 2):
        e = doc[tkey][str(g)]
        p, _, _, a = finals[g]
        n = int(e["node"])
        da = abs((a - float(e["angle"]) + math.pi) % TWO_PI - math.pi)
        if np.linalg.norm(p - dmg.positions[n]) > POSE_TOL or da > POSE_TOL:
            return _fail(f"the trajectory leaves gripper {g} at {np.round(p, 4).tolist()} m, angle "
                         f"{math.degrees(a) % 360:.2f} deg, not at its target node {n} ({np.round(dmg.positions[n], 4).tolist()} m, "
                         f"{math.degrees(float(e['angle'])) % 360:.2f} deg)")
    return _ok("start and target grasps are their DMG nodes', angles inside the nodes' arcs; the trajectory ends at the targets")


def check_world_copies(doc: dict, world) -> dict:
    """``world_claims``: the plan's copies of the world (tray mass, COM, mesh hash, masses, COM,
    f_com, objects) equal the world's."""
    tray = world.tray
    t = doc["tray"]
    pairs = [("tray.mass_kg", t["mass_kg"], tray.config.mass), ("mass.tray_kg", doc["mass"]["tray_kg"], tray.config.mass),
             ("mass.objects_kg", doc["mass"]["objects_kg"], world.mass_objects),
             ("mass.total_kg", doc["mass"]["total_kg"], world.mass_total)]
    for name, claim, mine in pairs:
        if not close(claim, mine):
            return _fail(f"{name} is {claim:.6g}, the world's is {mine:.6g}")
    for name, claim, mine in (("tray.com", t["com"], tray.com), ("com", doc["com"], world.com), ("f_com_N", doc["f_com_N"], world.f_com)):
        if not np.all(close(claim, mine)):
            return _fail(f"{name} {np.round(claim, 6).tolist()} is not the world's {np.round(mine, 6).tolist()}")
    if t["mesh_sha256"] != tray.mesh.sha256:
        return _fail(f"the plan was made on mesh {t['mesh_sha256'][:12]}, the tray's mesh is {tray.mesh.sha256[:12]}")
    if world.sources.get("objects") != UNVERIFIED:
        mine = list(world.objects)
        claim = [Box.from_spec(o.get("geometry"), str(o.get("name")), "the plan") for o in doc["objects"]]
        missing = [b.name for b in mine if not any(b.same_as(c) for c in claim)]
        extra = [c.name for c in claim if not any(c.same_as(b) for b in mine)]
        if missing or extra:
            return _fail(f"the plan's objects differ from the world's: missing {missing}, not in the world {extra}")
    return _ok("the plan's tray, masses, COM, f_com and objects are the world's")


def check_order_claims(doc: dict, collision_ok: bool) -> dict:
    """``claims``: ``order`` is the order the paths run in, ``collision_free`` what the motion
    check found, and the chosen alternative says ``feasible``."""
    runs = doc["gait"]["runs"] if "gait" in doc else doc["paths"]
    first = []
    for r in runs:
        if int(r["gripper"]) not in first:
            first.append(int(r["gripper"]))
    order = doc["gait"]["order"] if "gait" in doc else doc["order"]
    order = [int(x) for x in order]
    if first and order[:len(first)] != first:
        return _fail(f"order {order} is not the order the paths run in {first}")
    if bool(doc["collision_free"]) != bool(collision_ok):
        return _fail(f"collision_free says {doc['collision_free']}, the motion check found "
                     f"{'no collision' if collision_ok else 'a collision'}")
    if "alternatives" in doc:
        mine = [a for a in doc["alternatives"] if [int(x) for x in a["order"]] == order
                and [p["nodes"] for p in a["paths"]] == [p["nodes"] for p in doc["paths"]]]
        if not mine:
            return _fail(f"no alternative of Algorithm 1 has the plan's order {order} and paths")
        if not all(a["feasible"] for a in mine):
            return _fail(f"the alternative with order {order} says feasible: false")
        if any(bool(a["collision_free"]) != bool(doc["collision_free"]) for a in mine):
            return _fail(f"the alternative with order {order} says collision_free: {mine[0]['collision_free']}")
    return _ok(f"order {order}, collision_free {doc['collision_free']} and feasible agree with what was checked")


def check_capacity_claim(doc: dict, world) -> dict:
    """Part of ``claims``: a plan says ``beyond_capacity`` exactly when the world's load weighs more than
    the two arms' force limits together (the grasp forces sum to the weight, WB eq. 1)."""
    weight = float(np.linalg.norm(world.f_com))
    beyond = weight > 2.0 * world.limits[0] * (1.0 + 1e-9)
    claimed = bool(doc.get("beyond_capacity"))
    if claimed != beyond:
        return _fail(f"the plan {'says' if claimed else 'does not say'} the load is beyond the arms' capacity; "
                     f"the world's load weighs {weight:.2f} N against 2 x {world.limits[0]:.2f} N")
    return _ok("")


def check_paths_cover(doc: dict) -> dict:
    """Part of ``trajectory_complete``: each gripper with a path of more than one node moves."""
    moved = {int(s["gripper"]) for s in doc["trajectory"]["samples"][1:]}
    for g, nodes in gripper_paths(doc).items():
        if len(set(nodes)) > 1 and g not in moved:
            return _fail(f"gripper {g} has a path of {len(nodes)} nodes but no trajectory sample moves it")
    return _ok("")
