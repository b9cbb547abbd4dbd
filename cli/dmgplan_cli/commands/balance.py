"""``dmgplan balance``: balanced target grasps, ordered in-hand paths, timed plan JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer

from dmgplan.errors import InputError

from .. import options as opt
from ..common import emit_json, emit_text, err, handle_errors, setup_logging
from ..multivalue import numbers_command, parse_numbers


def _covariance(text: str | None, no_robust: bool):
    from dmgplan.balance.robust import as_covariance

    if text is None:
        return None
    if no_robust:
        raise InputError("--no-robust and --com-cov contradict each other; give one")
    v = parse_numbers(text, "--com-cov", (3,), "SXX SXY SYY (m^2)")
    try:
        return as_covariance(v)
    except InputError as exc:
        raise InputError(f"--com-cov: {exc}") from None


def _uncertainty_summary(plan: dict) -> str:
    out = ""
    r = plan.get("robust")
    if r:
        s, t, m = r["start"], r["targets"], r["mean_only_targets"]
        out += (f"; expected |tau_e| rms {s['torque_error_rms_Nm']:.4f} -> {t['torque_error_rms_Nm']:.4f} N m "
                f"(95 % {t['bound']} {t['torque_error_bound_Nm']:.4f}; mean-only targets {m['torque_error_rms_Nm']:.4f})")
    tol = plan.get("tolerance")
    if tol:
        out += ("; the start grasps are within the tolerances: zero sliding" if tol["zero_sliding"]
                else f"; least sliding within tolerances: cost {tol['sliding_cost_m'] * 1000:.0f} mm")
    rb = plan.get("robot")
    if rb:
        base = rb["planner_pair"]
        was = f"margin {base['joint_margin']:.3f}" if base["reachable"] else "unreachable"
        out += (f"; {rb['name']} reaches the whole motion, joint-limit margin {rb['joint_margin']['value']:.3f} rad "
                f"(the planner's own pair: {was}; cost {rb['choice']['J_gap']:.3g} above the optimum)")
    return out


def _summary(plan: dict) -> str:
    b, a = plan["balance"]["before"], plan["balance"]["after"]
    t = plan["targets"]
    paths = ", ".join(f"gripper {p['gripper']} {p['length_m'] * 1000:.0f} mm" for p in plan["paths"])
    viol = len(plan["limit_violations"])
    return (
        f"dmgplan: targets g1->node {t['1']['node']}, g2->node {t['2']['node']}; order {plan['order']}: {paths}; "
        f"|tau_e| {b['torque_error_Nm']:.4f} -> {a['torque_error_Nm']:.4f} N m, |f_e| {b['force_error_N']:.3f} -> "
        f"{a['force_error_N']:.3f} N; {plan['trajectory']['duration_s']:.1f} s"
        + ("" if plan["collision_free"] else "; WARNING: a path crosses an obstacle (penalised edges)")
        + (f"; {viol} poses exceed an arm limit" if viol else "")
        + _uncertainty_summary(plan)
    )


def register(app: typer.Typer) -> None:
    """Add the ``balance`` command to ``app``."""

    @app.command("balance", cls=numbers_command({"--com": 3, "--com-mm": 3, "--object-box": 6, "--region1": 4,
                                                  "--region2": 4, "--start": 2, "--com-cov": 3, "--tray-pose": 7}))
    @handle_errors
    def balance(
        tray: str | None = typer.Argument(None, help="Tray config (YAML), bundled name or mesh; default the paper tray."),
        com: str | None = typer.Option(None, "--com", metavar="X Y [Z]",
                                       help="COM of tray + objects (m, tray frame); Z defaults to the tray's mid-plane."),
        com_mm: str | None = typer.Option(None, "--com-mm", metavar="X Y [Z]", help="The same in millimetres."),
        com_file: Path | None = typer.Option(None, "--com-file", help="CSV of COMs (header x,y[,z][,mass][,id], m): one plan per line (JSONL)."),
        ft_log: Path | None = typer.Option(None, "--ft-log", help="Estimate the COM from a force-torque log (CSV) or ROS bag first (see 'dmgplan estimate')."),
        topics: tuple[str, str] | None = typer.Option(
            None, "--topics", metavar="T1 T2", help="With a bag --ft-log: WrenchStamped topics of gripper 1 and 2."),
        com_cov: str | None = typer.Option(None, "--com-cov", metavar="SXX SXY SYY",
                                           help="COM covariance in the tray's x-y plane (m^2): targets minimise the expected cost."),
        no_robust: bool = typer.Option(False, "--no-robust", help="With --ft-log: plan for the estimate's mean only (ignore its covariance)."),
        torque_tol: float | None = typer.Option(None, "--torque-tolerance", help="Least sliding to a pair with torque error <= T (N m) instead of the optimum."),
        force_tol: float | None = typer.Option(None, "--force-tolerance", help="With --torque-tolerance or alone: force error <= F (N)."),
        mass: float | None = typer.Option(None, "--mass", help="Objects' mass (kg) added to the tray's own (default: the objects' masses, else 0)."),
        mode: str = typer.Option("torque", "--mode", help="Weights preset: torque (alpha=0, beta=100), force (alpha=10, beta=0) or both."),
        alpha: float | None = typer.Option(None, "--alpha", help="Force-balance weight (WB eq. 10)."),
        beta: float | None = typer.Option(None, "--beta", help="Torque-balance weight (WB eq. 10)."),
        gamma: float | None = typer.Option(None, "--gamma", help="Separation penalty weight (default 1000)."),
        dmin: float | None = typer.Option(None, "--dmin", help="Minimum gripper distance d_min (m, default 0.15)."),
        penalty: str = typer.Option("continuous", "--penalty", help="Separation penalty: continuous or paper (WB eq. 11 as printed)."),
        solver: str = typer.Option("grid", "--solver", help="grid (default), slsqp or grid+slsqp."),
        start: str | None = typer.Option(None, "--start", metavar="N1 N2", help="Start node ids of gripper 1 and 2 (default: the tray's start grasps)."),
        region1: str | None = typer.Option(None, "--region1", metavar="XMIN YMIN XMAX YMAX", help="Region g1 of gripper 1 (m)."),
        region2: str | None = typer.Option(None, "--region2", metavar="XMIN YMIN XMAX YMAX", help="Region g2 of gripper 2 (m)."),
        dmg_file: Path | None = typer.Option(None, "--dmg", help="Use this DMG JSON instead of building (or the cache)."),
        step: float | None = typer.Option(None, "--step", help="DMG step (mm) when building; default the tray's."),
        angle_step: float | None = typer.Option(None, "--angle-step", help="DMG angle step (deg) when building."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Do not read or write the DMG cache."),
        obj: list[Path] = typer.Option([], "--object", help="Object YAML on the tray (obstacle + mass); repeatable."),
        object_box: list[str] = typer.Option([], "--object-box", metavar="CX CY CZ SX SY SZ", help="A box obstacle on the tray (m); repeatable."),
        object_mass: list[float] = typer.Option([], "--object-mass", help="Mass (kg) of each --object-box, in order."),
        compare: str = typer.Option("cost", "--compare", help="Algorithm 1 comparison: cost (total length) or size (the paper's node count)."),
        angle_rule: str = typer.Option("clearance", "--angle-rule", help="Target angle: clearance (farthest from the edge) or middle."),
        penalty_factor: float = typer.Option(1000.0, "--penalty-factor", help="Cost factor of edges whose slide hits an obstacle."),
        block: bool = typer.Option(False, "--block", help="Block such edges instead of penalising them."),
        vmax: float = typer.Option(0.02, "--vmax", help="Max sliding speed (m/s)."),
        amax: float = typer.Option(0.05, "--amax", help="Max sliding acceleration (m/s^2)."),
        wmax: float = typer.Option(0.5, "--wmax", help="Max rotation speed (rad/s)."),
        strict: bool = typer.Option(False, "--strict", help="Exit 1 when the plan exceeds an arm's force or torque limit."),
        all_solvers: bool = typer.Option(False, "--all-solvers", help="Also run grid, slsqp and grid+slsqp and report each (J, errors, iterations, time)."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes for --com-file (sharing one loaded DMG)."),
        scheduler: str | None = typer.Option(None, "--scheduler", metavar="tcp://HOST:PORT",
                                             help="With --com-file: plan the rows on this Dask cluster (the dask extra) instead of --jobs."),
        shard: str | None = typer.Option(None, "--shard", metavar="K/N", help="With --com-file: plan only the K-th of N slices of the rows."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Write the plan (JSON) or plans (JSONL) here; default stdout."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr."),
        robot: str | None = typer.Option(None, "--robot", help="Choose target angles and pairs whose whole motion this "
                                                               "robot reaches (yumi; docs/robot.md)."),
        tray_pose: str | None = typer.Option(None, "--tray-pose", metavar="X Y Z QX QY QZ QW",
                                             help="With --robot: the tray in the robot base frame (default the robot's)."),
    ) -> None:
        """Plan the slides that balance the wrenches of the two arms (WB Problem 1 + Algorithm 1).

        Prints the plan as JSON (schema dmgplan.plan/1, docs/plan.md) on stdout or to --out; a short summary on
        stderr. Exit codes: 0 ok, 1 infeasible (unreachable target; limits exceeded with --strict), 2 bad input.
        Example: dmgplan balance --com 0.05 0.02 --mass 0.25
        """
        setup_logging(quiet)
        from dmgplan.balance.weights import BalanceWeights
        from dmgplan.model.tray import Tray
        from dmgplan.planning.options import PlanOptions
        from dmgplan.planning.planner import Planner
        from dmgplan.planning.trajectory import MotionLimits

        sources = [s for s in (com, com_mm, com_file, ft_log) if s is not None]
        if len(sources) > 1 or not (sources or obj or object_box):
            # no COM source is fine with objects: the COM is then combined from the tray's and theirs
            raise InputError("give exactly one of --com X Y [Z], --com-mm X Y [Z], --com-file FILE or --ft-log FILE "
                             "(or objects with a mass, --object FILE, to compute the COM)")
        opt.choice(mode, "--mode", opt.MODES)
        if shard is not None and com_file is None:
            raise InputError("--shard works with --com-file")
        if (robot is not None or tray_pose is not None) and (com_file is not None or ft_log is not None or robot is None):
            raise InputError("--robot (with --tray-pose) plans one COM given by --com or --com-mm")
        if scheduler is not None and com_file is None:
            raise InputError("--scheduler works with --com-file")
        shard_k_n = opt.shard(shard)
        opt.resolution(step, angle_step)
        xyz = opt.com_point(com, com_mm)  # checked before the (possibly long) DMG build
        starts = opt.node_ids(start)
        # status lines are printed after success, so that a failure prints its one error line only
        weights = BalanceWeights.preset(mode, **{k: v for k, v in (("alpha", alpha), ("beta", beta), ("gamma", gamma),
                                                                    ("d_min", dmin)) if v is not None}, penalty=penalty)
        t = Tray.load(tray)
        regions = None
        r1, r2 = opt.region(region1, "--region1"), opt.region(region2, "--region2")
        if r1 is not None or r2 is not None:
            regions = {1: r1 or t.config.regions[1], 2: r2 or t.config.regions[2]}
        dmg, note = opt.load_dmg(t, dmg_file, step, angle_step, no_cache, quiet)
        notes = [note] if note else []
        cov = _covariance(com_cov, no_robust)
        tolerances = opt.tolerances(torque_tol, force_tol)
        options = PlanOptions(mode=mode, weights=weights, solver=solver, compare=compare, angle_rule=angle_rule,
                              penalty_factor=penalty_factor, block=block, motion=MotionLimits(vmax=vmax, amax=amax, wmax=wmax),
                              strict=strict, regions=regions, all_solvers=all_solvers, com_cov=cov, tolerances=tolerances)
        planner = Planner(t, dmg, opt.objects(obj, object_box, object_mass), options, start=starts)
        if com_file is not None:
            from dmgplan.planning.batch import read_com_file, shard_rows

            rows = shard_rows(read_com_file(com_file), shard_k_n)
            opt.notes(notes, quiet)
            raise typer.Exit(_batch(planner, rows, mass, jobs, out, quiet, scheduler))
        if ft_log is not None:
            from dmgplan.estimation.readings import estimate_from_readings

            estimate, source = estimate_from_readings(ft_log, t, reading={"topics": topics, "start": starts, "dmg": dmg})
            plan = planner.plan_from_estimate(estimate, str(ft_log), mass, robust=not no_robust)
            if source is not None:
                plan["estimate"]["bag"] = source
            notes.append(f"dmgplan: estimated COM {np.round(estimate.p_com, 4).tolist()} m, objects "
                         f"{plan['mass']['objects_kg']:.3f} kg from {ft_log}")
        elif robot is not None:
            plan = _robot_plan(planner, xyz, mass, robot, tray_pose)
        else:
            plan = planner.plan(xyz, mass)
        emit_json(plan, out)
        opt.notes(notes + [_summary(plan)], quiet)


def _robot_plan(planner, xyz, mass, robot: str, tray_pose: str | None) -> dict:
    """``--robot``: the reachability-aware plan (dmgplan.robot.reach)."""
    from dmgplan.robot.joints import JointsOptions, RobotSpec
    from dmgplan.robot.reach import reachable_plan

    pose = parse_numbers(tray_pose, "--tray-pose", (7,), "X Y Z QX QY QZ QW (m, unit quaternion scalar last)")
    return reachable_plan(planner, xyz, mass, RobotSpec(robot=robot), JointsOptions(tray_pose=pose))


def _batch(planner, rows: list, mass, jobs: int, out: Path | None, quiet: bool, scheduler: str | None = None) -> int:
    """Plan every row of a COM file as a JSON line (here, or on the Dask cluster at ``scheduler``);
    returns the worst exit code of the rows."""
    from dmgplan.planning.batch import run_batch_lines, tune_allocator

    tune_allocator()  # this process plans the rows itself with --jobs 1 (the workers tune their own)
    client = None
    if scheduler is not None:
        from dmgplan.planning.cluster import connect

        client = connect(scheduler)
    try:
        results = list(run_batch_lines(planner, rows, mass, jobs, client))
    finally:
        if client is not None:
            client.close()
    lines, worst, errors = [], 0, 0
    for code, line in results:
        worst = max(worst, code)
        if code:
            errors += 1
            if not quiet:
                rec = json.loads(line)
                err(f"dmgplan: error: row {rec['row']}: {rec['error']}")
        lines.append(line)
    emit_text("".join(lines), out)
    opt.notes([f"dmgplan: {len(lines)} rows planned, {errors} errors"], quiet)
    return worst
