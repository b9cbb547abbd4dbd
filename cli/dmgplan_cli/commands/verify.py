"""``dmgplan verify PLAN``: a plan or gait checked against the world, independently of the planner."""

from __future__ import annotations

from pathlib import Path

import typer

from .. import options as opt
from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers


def _objects(files: list[Path], boxes: list[str], objects_file: Path | None):
    """The world's objects (dmgplan.check.world.Box), or None when none are given."""
    from dmgplan.check.world import Box
    from dmgplan.core.jsonio import read_json
    from dmgplan.errors import InputError

    if not files and not boxes and objects_file is None:
        return None
    from dmgplan.model.objects import load_object

    out = []
    for f in files:
        o = load_object(f)
        out.append(Box.from_spec(o.to_dict()["geometry"], o.name, str(f)))
    for i, b in enumerate(boxes):
        v = parse_numbers(b, "--object-box", (6,), "CX CY CZ SX SY SZ (m)")
        out.append(Box.from_spec({"type": "box", "center": list(v[:3]), "size": list(v[3:])}, f"box{i + 1}", "--object-box"))
    if objects_file is not None:
        data = read_json(objects_file)
        items = data.get("objects") if isinstance(data, dict) else data
        if not isinstance(items, list):
            raise InputError(f"--objects {objects_file}: expected a JSON list of objects (or a plan's 'objects' block)")
        for i, ob in enumerate(items):
            if not isinstance(ob, dict):
                raise InputError(f"--objects {objects_file}: $[{i}]: expected an object with a 'geometry'")
            out.append(Box.from_spec(ob.get("geometry", ob), str(ob.get("name", f"object {i + 1}")), f"--objects {objects_file}"))
    return out


def _named_tray(rec: dict):
    """The tray a DMG's or plan's ``tray`` record names, or None (:func:`dmgplan.io.documents.find_tray`)."""
    from dmgplan.io.documents import find_tray

    found = find_tray(rec)
    return None if found is None else found[0]


def _tray_and_dmg(doc: dict, tray: str | None, dmg_file: Path | None, units: str | None = None,
                  scale: float | None = None):
    """(tray, dmg, sources): the tray is --tray, else the one the DMG names, else the plan's."""
    from dmgplan.dmg.graph import DMG
    from dmgplan.errors import InputError

    dmg = DMG.load(dmg_file) if dmg_file is not None else None
    if tray is not None:
        t, where = opt.load_tray(tray, units, scale, quiet=True), f"--tray {tray}"
    elif dmg is not None:
        rec = dmg.meta.get("tray") if isinstance(dmg.meta.get("tray"), dict) else {}
        t, where = _named_tray(rec), "the one the DMG names"
    else:
        t, where = _named_tray(doc["tray"]), "the plan's tray name (reported)"
    if t is None:
        raise InputError("cannot find the tray the DMG or the plan names; give it with --tray")
    if dmg is None:
        from dmgplan.dmg.cache import load_or_build

        res = doc["dmg"]
        dmg, _ = load_or_build(t, res["step_m"], res["angle_step_rad"])
        dsrc = "the tray's, from the cache or built at the plan's resolution"
        if res["identity"] != dmg.identity():
            raise InputError(f"the plan was made on DMG {res['identity']}; the DMG of its tray at its resolution "
                             f"(cached or built) is {dmg.identity()}: give the plan's DMG with --dmg FILE")
    else:
        dsrc = f"--dmg {dmg_file}"
    _check_match(t, dmg)
    return t, dmg, {"tray": f"{t.name}: {where}", "dmg": dsrc}


def _check_match(tray, dmg) -> None:
    try:
        from dmgplan.dmg.identity import check_dmg_matches
    except ImportError:  # pragma: no cover - the identity module ships with the checker
        return
    check_dmg_matches(tray, dmg)


def _joints(plan_doc: dict, joints: Path, report: dict, tray, pose: tuple | None) -> None:
    """``--joints J``: the joint-space checks (:func:`dmgplan.check.joints.check_joints`) merged into ``report``.

    The tray pose checked against is the user's (``--tray-pose``); else, for a document that says its
    pose came from the tray config's robot block, that block of the tray verify loaded (the user's or
    the plan's config, not the document's copy), or the robot's default pose for a document placed by
    it; else (a pose given to ``joints``) the document's own, reported as unverified."""
    from dmgplan.check.joints import check_joints
    from dmgplan.core.schemas import JOINTS
    from dmgplan.errors import InputError

    doc = opt.read_document(joints)
    if not isinstance(doc, dict) or doc.get("schema") != JOINTS:
        raise InputError(f"--joints {joints}: not a joints document ({JOINTS}, written by 'dmgplan joints')")
    claimed = (doc.get("tray_pose") or {}).get("source")
    placement = getattr(tray.config, "robot", None) if tray is not None else None
    if pose is not None:
        against, said = pose, "given (--tray-pose)"
    elif claimed == "tray config" and placement is not None and placement.tray_pose is not None:
        against, said = placement.tray_pose, f"the tray config's robot block ({tray.config.source})"
    elif claimed == "default":
        import hashlib

        from dmgplan.robot import yumi

        bundled = (doc.get("robot") or {}).get("sha256") == hashlib.sha256(yumi.urdf_path().read_bytes()).hexdigest()
        against = yumi.DEFAULT_TRAY_POSE if bundled else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        said = "the robot's default (yumi)" if bundled else "the identity (a URDF's default)"
    else:
        against, said = None, "from the joints document, unverified"
    res = check_joints(plan_doc, doc, tray_pose=against)
    for c in res.checks:
        if c["name"] == "plan" and not c["ok"]:
            raise InputError(f"--joints {joints}: {c['detail']}")
        report["checks"][f"joints: {c['name']}"] = {"ok": bool(c["ok"]), "detail": str(c["detail"])}
    if claimed == "tray config" and pose is None and against is None:
        report["checks"]["joints: tray_pose"] = {
            "ok": False, "detail": "the document says its tray pose came from the tray config's robot block, but the "
                                   "tray config checked against places no tray (give --tray-pose)"}
    report["ok"] = report["ok"] and all(c["ok"] for c in report["checks"].values())
    report["inputs"]["joints"] = f"given ({joints})"
    report["inputs"]["tray_pose"] = said


def _optimal(doc: dict, t, dmg, com, mass) -> dict:
    """Problem 1 re-solved on the world (the planner's grid solver, a comparison only): the optimum's
    nodes and cost, the cost at the plan's targets and the distance of each target from the optimum."""
    import numpy as np

    from dmgplan.balance.problem import BalanceProblem
    from dmgplan.balance.solvers import solve_grid
    from dmgplan.balance.weights import BalanceWeights

    w = doc["weights"]
    weights = BalanceWeights.preset(w["mode"], alpha=w["alpha"], beta=w["beta"], gamma=w["gamma"], d_min=w["d_min"],
                                    penalty=w["penalty"])
    c = np.asarray(doc["com"] if com is None else com, float)
    total = t.config.mass + float(doc["mass"]["objects_kg"] if mass is None else mass)
    start = {g: int(doc["start"][str(g)]["node"]) for g in (1, 2)}
    prob = BalanceProblem.create(dmg, t, c, mass_total=total, weights=weights, start=start)
    res = solve_grid(dmg, prob.candidates[1], prob.candidates[2], prob.p_com, prob.f_com, weights)
    tk = "reached" if "gait" in doc else "targets"
    mine = {g: int(doc[tk][str(g)]["node"]) for g in (1, 2)}
    best = {1: int(res.node1), 2: int(res.node2)}
    gp = dmg.grasp_points
    return {"nodes": [best[1], best[2]], "J": float(res.J), "plan_J": prob.evaluate(mine[1], mine[2])["J"],
            "distance_m": {str(g): float(np.linalg.norm(gp[mine[g]] - gp[best[g]])) for g in (1, 2)},
            "note": "a comparison only (Problem 1 re-solved by the planner's grid solver); it does not change ok"}


def register(app: typer.Typer) -> None:
    """Add the ``verify`` command to ``app``."""

    @app.command("verify", cls=numbers_command({"--com": 3, "--object-box": 6, "--region1": 4, "--region2": 4,
                                                 "--tray-pose": 7}))
    @handle_errors
    def verify(
        plan: Path = typer.Argument(..., metavar="PLAN", help="A plan (balance) or gait JSON; '-': read it from stdin."),
        tray: P.tray("Tray config, bundled name or mesh (default: the DMG's tray, else the plan's tray name).") = None,
        units: P.Units = None,
        scale: P.Scale = None,
        dmg_file: Path | None = typer.Option(None, "--dmg", help="The DMG JSON the plan was made on (default: the tray's, cache or built)."),
        object_box: P.ObjectBox = [],  # noqa: B006 - typer's declaration, never mutated
        obj: P.Objects = [],  # noqa: B006
        objects_file: Path | None = typer.Option(None, "--objects", help="JSON list of objects (a plan's 'objects' form); [] = none."),
        com: P.Com = None,
        mass: float | None = typer.Option(None, "--mass", help="Objects' mass (kg) added to the tray's own, as for balance."),
        region1: str | None = typer.Option(None, "--region1", metavar="XMIN YMIN XMAX YMAX", help="Region of gripper 1 (m), as for balance."),
        region2: str | None = typer.Option(None, "--region2", metavar="XMIN YMIN XMAX YMAX", help="Region of gripper 2 (m), as for balance."),
        vmax: float | None = typer.Option(None, "--vmax", help="Max sliding speed (m/s; default 0.02)."),
        amax: float | None = typer.Option(None, "--amax", help="Max sliding acceleration (m/s^2; default 0.05)."),
        wmax: float | None = typer.Option(None, "--wmax", help="Max rotation speed (rad/s; default 0.5)."),
        alpha_max: float | None = typer.Option(None, "--alpha-max", help="Max angular acceleration (rad/s^2; default 1)."),
        limit_force: float | None = typer.Option(None, "--limit-force", help="Per-arm force limit (N), as for gait; default the tray config's."),
        limit_torque: float | None = typer.Option(None, "--limit-torque", help="Per-arm torque limit (N m), as for gait; default the tray config's."),
        joints: Path | None = typer.Option(None, "--joints", help="Also check this joint trajectory of the robot."),
        tray_pose: str | None = typer.Option(
            None, "--tray-pose", metavar="X Y Z QX QY QZ QW",
            help="With --joints: the tray in the robot base frame to check against (m, quaternion scalar last; default "
                 "the tray config's robot block when the document was placed by it, else the document's)."),
        optimal: bool = typer.Option(False, "--optimal", help="Also re-solve Problem 1 on the world and report how far the targets are from its optimum."),
        out: P.out("the report (JSON)") = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Check a plan or gait against the world, independently of the planner.

        Schema and finite values first, then walks on DMG edges, targets in the tray's regions, the motion re-sampled (1 mm, 1 deg) on its paths, in
        the node arcs, on the surface, no gripper box touching the tray, an object or the other gripper, timing within
        the motion limits, the wrench profile recomputed from the world's COM and mass, and the plan's claims.

        The world is the tray config (mesh, gripper, regions, limits, tray mass, gravity) plus the objects, COM and
        mass given here; those not given are taken from the plan and reported as unverified.
        Exit codes: 0 every check holds, 1 a check fails, 2 bad input (malformed plan, another DMG or tray).

        Example: dmgplan verify plan.json

        Example: dmgplan verify plan.json --com 0.05 0.02 --mass 0.25
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.check.verify import verify_plan
        from dmgplan.check.world import DEFAULT_MOTION, World
        from dmgplan.errors import InputError

        doc = opt.read_document(plan)
        if not isinstance(doc, dict):
            raise InputError(f"{plan}: expected a plan or gait JSON object")
        xyz = opt.com_point(com, None)
        opt.mass_kg(mass)
        given = {"vmax_m_s": vmax, "amax_m_s2": amax, "wmax_rad_s": wmax, "alpha_max_rad_s2": alpha_max}
        for flag, v in zip(("--vmax", "--amax", "--wmax", "--alpha-max"), given.values()):
            opt.positive(v, flag)
        motion = None if all(v is None for v in given.values()) else {k: (DEFAULT_MOTION[k] if v is None else v) for k, v in given.items()}
        from dmgplan.check.document import check_document

        check_document(doc, str(plan))  # before loading any tray or DMG the document names
        if tray is None and (units is not None or scale is not None):
            tray = (doc.get("tray") or {}).get("config")  # the plan's tray, read with these units
        t, dmg, sources = _tray_and_dmg(doc, tray, dmg_file, units, scale)
        opt.check_com(t, xyz)
        opt.say_assumed(t, quiet)
        regions = None
        r1, r2 = opt.region(region1, "--region1"), opt.region(region2, "--region2")
        if r1 is not None or r2 is not None:
            regions = {1: (r1 or t.config.regions[1]).polygon, 2: (r2 or t.config.regions[2]).polygon}
            sources["regions"] = "given"
        opt.positive(limit_force, "--limit-force")
        opt.positive(limit_torque, "--limit-torque")
        limits = None
        if limit_force is not None or limit_torque is not None:
            lim = t.config.limits
            limits = (lim.force if limit_force is None else limit_force, lim.torque if limit_torque is None else limit_torque)
        world = World(t, dmg, _objects(obj, object_box, objects_file), xyz, mass, motion, regions, sources, limits)
        report = verify_plan(doc, dmg, t, world, source=str(plan), validated=True)
        pose = parse_numbers(tray_pose, "--tray-pose", (7,), "X Y Z QX QY QZ QW (m, unit quaternion scalar last)")
        if pose is not None and joints is None:
            raise InputError("--tray-pose is the tray's pose for the joints document: give --joints")
        if t.config.assumed:
            report["assumed"] = list(t.config.assumed)  # what the world's tray rests on
        if joints is not None:
            _joints(doc, joints, report, t, pose)
        if optimal:
            report["optimal"] = _optimal(doc, t, dmg, xyz, mass)
        emit_json(report, out)
        if not quiet:
            bad = [k for k, c in report["checks"].items() if not c["ok"]]
            unver = {k: v for k, v in report["inputs"].items() if "unverified" in v}
            by = {v: [k for k in unver if unver[k] == v] for v in unver.values()}
            note = f" ({'; '.join(', '.join(ks) + ': ' + v for v, ks in by.items())})" if unver else ""
            err(("dmgplan: verified: every check holds" + note) if not bad else
                "dmgplan: verify FAILED: " + "; ".join(f"{k}: {report['checks'][k]['detail']}" for k in bad))
        if not report["ok"]:
            raise typer.Exit(1)
