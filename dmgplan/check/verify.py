"""``dmgplan verify``: a plan or gait checked against the world, re-derived, never read back.

Order of work:

1. well-formedness (:mod:`dmgplan.check.document`): schema, NaN / infinity, references -> bad
   input (exit 2), the JSON path of the first bad value named;
2. the DMG: its identity must be the plan's, and it must be made for the tray's mesh and gripper;
3. the world (:mod:`dmgplan.check.world`): the tray config's values, the user's objects, COM and
   mass (else the plan's, reported as unverified);
4. the checks, each ``{"ok", "detail"}``: walks on DMG edges, targets in the tray's regions, start
   and targets at their nodes, the motion re-sampled on its paths, inside the node arcs, its
   contacts on the surface, no gripper box touching the tray, an object or the other gripper
   (own kernel, :mod:`dmgplan.check.sat`), complete and timed within the limits, the wrench
   profile / limit flags / balance recomputed, and the plan's claims compared.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dmgplan.check import claims as cl
from dmgplan.check import collide, timing
from dmgplan.check import wrench as wr
from dmgplan.check.document import check_document, check_references
from dmgplan.check.motion import final_poses, in_arcs, resample
from dmgplan.check.world import World
from dmgplan.core import schemas
from dmgplan.errors import InputError

SCHEMA = schemas.VERIFY

CHECKS = ("paths_walk_dmg", "targets_in_regions", "start_and_targets", "trajectory_complete", "samples_on_paths",
          "angles_in_arcs", "contacts_on_surface", "motion_collision_free", "timing", "wrench_profile", "limit_flags",
          "balance_claims", "world_claims", "claims")
"""Every check of a report, in order."""


def _skip(why: str) -> dict:
    return {"ok": False, "detail": f"not checked: {why}"}


def _arcs(motion, dmg) -> dict:
    at_a, at_b = motion.frac <= 1e-9, motion.frac >= 1 - 1e-9  # at a node: its arc; along an edge: both
    ok = (in_arcs(dmg, motion.node_a, motion.A) | at_b) & (in_arcs(dmg, motion.node_b, motion.A) | at_a)
    if not ok.all():
        k = int(np.argmin(ok))
        n = int(motion.node_a[k] if motion.frac[k] < 0.5 else motion.node_b[k])
        return {"ok": False, "detail": f"gripper {int(motion.gripper[k])} at {np.round(motion.P[k], 4).tolist()} m "
                                       f"(sample {int(motion.sample[k])}) has angle {math.degrees(motion.A[k]) % 360:.1f} deg, "
                                       f"outside node {n}'s arc {math.degrees(dmg.arc_start[n]) % 360:.1f}.."
                                       f"{math.degrees(dmg.arc_end[n]) % 360:.1f} deg"}
    return {"ok": True, "detail": f"{len(ok)} re-sampled angles inside their nodes' arcs"}


def _widths_by_sample(motion) -> dict[int, float]:
    """The pinch width at each trajectory sample (the last re-sampled pose leading to it)."""
    out = {}
    for k in range(len(motion.sample)):
        if motion.sample[k] >= 0:
            out[int(motion.sample[k])] = float(motion.W[k])
    return out


def _motion_checks(doc: dict, world) -> dict[str, dict]:
    checks: dict[str, dict] = {}
    start = timing.check_start(doc, world.dmg)
    cover = cl.check_paths_cover(doc)
    checks["trajectory_complete"] = start if not start["ok"] else (
        cover if not cover["ok"] else {"ok": True, "detail": start["detail"] + "; every gripper with a path moves"})
    motion, why = resample(doc, world.dmg)
    if motion is None:
        checks["samples_on_paths"] = {"ok": False, "detail": why}
        for k in ("angles_in_arcs", "motion_collision_free", "wrench_profile", "limit_flags"):
            checks[k] = _skip("the motion leaves its paths")
        s = doc["trajectory"]["samples"]  # the samples themselves, at least
        checks["contacts_on_surface"] = collide.points_on_surface(
            np.array([x["position"] for x in s], float), [x["gripper"] for x in s], range(len(s)), world)
        checks["timing"] = timing.check_timing(doc, world.dmg, world.motion)
        return checks
    checks["samples_on_paths"] = {"ok": True, "detail": f"{len(motion.P)} re-sampled contacts within 0.5 mm of their "
                                                        "paths, in path order"}
    checks["angles_in_arcs"] = _arcs(motion, world.dmg)
    checks["contacts_on_surface"] = collide.on_surface(motion, world)
    checks["motion_collision_free"] = collide.collisions(motion, world)
    checks["timing"] = timing.check_timing(doc, world.dmg, world.motion)
    p1, p2 = wr.sample_states(doc, world.dmg, _widths_by_sample(motion))
    checks["wrench_profile"] = wr.check_profile(doc, world, p1, p2)
    checks["limit_flags"] = wr.check_limits(doc, world, p1, p2)
    return checks


def verify_plan(doc: Any, dmg, tray, world: World | None = None, source: str = "plan",
                validated: bool = False) -> dict[str, Any]:
    """Check a plan or gait against the world; returns the ``dmgplan.verify/1`` report.

    Parameters
    ----------
    doc : dict
        The plan or gait document.
    dmg : dmgplan.dmg.graph.DMG
        The DMG the plan was made on (its identity must be the plan's).
    tray : dmgplan.model.tray.Tray
        The tray: every value of its config is the world's.
    world : World, optional
        Objects, COM, mass, motion limits given by the user; default none given (the plan's are
        used and reported as unverified).
    source : str
        Name of the document in messages.
    validated : bool
        The caller already ran :func:`dmgplan.check.document.check_document` on ``doc``.

    Raises
    ------
    InputError
        A malformed document (JSON path named), or a DMG other than the plan's.
    """
    kind = check_document(doc, source) if not validated else ("gait" if doc["schema"] == schemas.GAIT else "plan")
    check_references(doc, dmg.n_nodes, source)
    ident = doc["dmg"]["identity"]
    if ident != dmg.identity():
        raise InputError(f"{source}: the plan was made on DMG {ident}, the DMG given is {dmg.identity()}; "
                         "give the DMG the plan was made on")
    base = world or World(tray, dmg)
    world_r = World(tray, dmg, base.objects, base.com, base.mass, base.motion, base.regions, base.sources,
                    base.limits).resolved(doc)
    try:
        checks = {"paths_walk_dmg": cl.check_walks(doc, dmg), "targets_in_regions": cl.check_regions(doc, world_r),
                  "start_and_targets": cl.check_poses(doc, world_r, final_poses(doc, dmg))}
        checks.update(_motion_checks(doc, world_r))
        checks["balance_claims"] = wr.check_balance(doc, world_r, cl.ends(doc))
        checks["world_claims"] = cl.check_world_copies(doc, world_r)
        checks["claims"] = cl.check_order_claims(doc, checks["motion_collision_free"]["ok"])
        if checks["claims"]["ok"] and kind == "plan" and not cl.check_capacity_claim(doc, world_r)["ok"]:
            checks["claims"] = cl.check_capacity_claim(doc, world_r)
    except (KeyError, TypeError, ValueError, IndexError) as exc:  # a shape the schema allows but a check cannot read
        raise InputError(f"{source}: malformed {kind} document ({type(exc).__name__}: {exc})") from None
    checks = {k: checks[k] for k in CHECKS}
    return {"schema": SCHEMA, "ok": all(c["ok"] for c in checks.values()), "kind": kind, "dmg_identity": dmg.identity(),
            "claims_collision_free": bool(doc["collision_free"]), "inputs": world_r.to_dict(), "checks": checks}
