"""``dmgplan balance``: balanced target grasps, ordered in-hand paths, timed plan JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import numpy as np
import typer

from dmgplan.errors import InputError

from .. import options as opt
from .. import params as P
from ..common import emit_json, emit_text, err, handle_errors, progress_callback, quiet_level, setup_logging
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


def stopped_search(plan: dict) -> bool:
    """Whether the plan kept a colliding motion because the motion search hit a limit (time or pairs)."""
    ms = plan.get("motion_search")
    return bool(ms) and not ms["exhaustive"] and not plan["collision_free"]


def _stopped_at(ms: dict) -> str:
    """``its time limit after N pairs (T s`` / ``its pair limit after N pairs (`` for a stopped search."""
    if ms.get("stopped_by") == "pairs":
        return f"its pair limit after {ms['pairs_checked']} pairs ("
    return f"its time limit after {ms['pairs_checked']} pairs ({ms['time_s']:.1f} s, "


def stopped_warning(plan: dict) -> str:
    """The one-line warning for :func:`stopped_search`."""
    ms = plan["motion_search"]
    flag = "--search-pair-limit" if ms.get("stopped_by") == "pairs" else "--search-time-limit"
    what = "a pair" if "cost_above_optimum" in ms else "a qualifying pair"
    return (f"dmgplan: warning: the plan is not collision-free (it slides through an object) and the search for "
            f"{what} with a safe motion stopped at {_stopped_at(ms)}not exhaustive); raise {flag} to search further")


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
    ms = plan.get("motion_search")
    if ms and stopped_search(plan):
        out += f"; no pair with a collision-free motion found: the search stopped at {_stopped_at(ms)}not exhaustive)"
    elif ms and "cost_above_optimum" in ms:
        out += (f"; the motion to {tuple(ms['blocked_nodes'])} was blocked: the cheapest pair with a safe motion "
                f"(J {ms['cost_above_optimum']:.2g} above the optimum, {ms['pairs_checked']} pairs checked)")
    elif ms:
        out += (f"; the motion to {tuple(ms['blocked_nodes'])} was blocked: the least-sliding qualifying pair with a "
                f"safe motion ({ms['sliding_above_least'] * 1000:.0f} mm more, {ms['pairs_checked']} pairs checked)")
    for mv in plan["collision_check"].get("moved_turns", ()):
        out += f"; gripper {mv['gripper']}'s turn at node {mv['from_node']} done at node {mv['to_node']}"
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
    n_poses = len(plan["wrench_profile"]["t"])
    over = plan.get("beyond_capacity")
    return (
        f"dmgplan: targets g1->node {t['1']['node']}, g2->node {t['2']['node']}; order {plan['order']}: {paths}; "
        f"|tau_e| {b['torque_error_Nm']:.4f} -> {a['torque_error_Nm']:.4f} N m, |f_e| {b['force_error_N']:.3f} -> "
        f"{a['force_error_N']:.3f} N; plan duration {plan['trajectory']['duration_s']:.1f} s"
        + ("" if plan["collision_free"] else "; WARNING: a path crosses an obstacle (penalised edges)")
        + (f"; WARNING: {viol}{f' of {n_poses}' if n_poses else ''} poses exceed an arm limit" if viol else "")
        + ("; WARNING: not a plan to execute: the load is beyond what the two arms can carry (said above)" if over else "")
        + _uncertainty_summary(plan)
    )


PANEL_BALANCE = "Balance (WB Problem 1)"
PANEL_PLAN = "Algorithm 1 and motion"
PANEL_BATCH = "Batches (--com-file)"
PANEL_ROBOT = "Robot (reachability)"


def register(app: typer.Typer) -> None:
    """Add the ``balance`` command to ``app``."""

    @app.command("balance", cls=numbers_command(P.numbers("--com", "--com-mm", "--object-box", "--start",
                                                          region1=4, region2=4, com_cov=3, tray_pose=7)))
    @handle_errors
    def balance(
        tray: P.TrayArg = None,
        tray_opt: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        gripper: P.Gripper = None,
        com: P.Com = None,
        com_mm: P.ComMm = None,
        com_file: Annotated[Path | None, typer.Option(
            "--com-file", help="CSV of COMs (header x,y[,z][,mass][,id], m): one plan per line (JSONL).",
            rich_help_panel=P.COM_PANEL)] = None,
        ft_log: Annotated[Path | None, typer.Option(
            "--ft-log", help="Estimate the COM from a force-torque log (CSV) or ROS bag first, or use an estimate JSON "
                             "(see 'dmgplan estimate').",
            rich_help_panel=P.COM_PANEL)] = None,
        topics: P.Topics = None,
        com_cov: Annotated[str | None, typer.Option(
            "--com-cov", metavar="SXX SXY SYY",
            help="COM covariance in the tray's x-y plane (m^2): targets minimise the expected cost.",
            rich_help_panel=P.COM_PANEL)] = None,
        no_robust: Annotated[bool, typer.Option(
            "--no-robust", help="With --ft-log: plan for the estimate's mean only (ignore its covariance).",
            rich_help_panel=P.COM_PANEL)] = False,
        mass: P.Mass = None,
        start: P.Start = None,
        torque_tol: P.TorqueTolerance = None,
        force_tol: P.ForceTolerance = None,
        torque_slack: Annotated[float, typer.Option(
            "--torque-slack", metavar="N_M", help="Tie-break: least sliding among pairs whose torque error is within "
                                                  "this (N m) of the optimum pair's.", rich_help_panel=PANEL_BALANCE)] = 0.001,
        force_slack: Annotated[float, typer.Option(
            "--force-slack", metavar="N", help="Tie-break: ... and whose force error is within this (N) of the "
                                               "optimum pair's.", rich_help_panel=PANEL_BALANCE)] = 0.05,
        search_time_limit: Annotated[float | None, typer.Option(
            "--search-time-limit", metavar="S", help="Stop the target searches (safe-motion search, tolerance mode) "
                                                     "after S seconds and say they were not exhaustive. Default: "
                                                     "5 s for the search that starts when the motion is blocked or "
                                                     "only slides over penalised edges, in either mode (the best "
                                                     "sliding plan seen is kept if the limit hits), none for "
                                                     "tolerance mode's least-sliding proof.",
            rich_help_panel=PANEL_BALANCE)] = None,
        search_pair_limit: Annotated[int | None, typer.Option(
            "--search-pair-limit", metavar="N",
            help="Bound the search that starts when the motion is blocked or only slides over penalised edges (either "
                 "mode) by N pairs' "
                 "motion checks (the first included) instead of 5 s, so the plan is the same on every run. "
                 "Default: none, or 50 with DMGPLAN_DETERMINISTIC=1.",
            rich_help_panel=PANEL_BALANCE)] = None,
        mode: P.Mode = "torque",
        alpha: Annotated[float | None, typer.Option("--alpha", help="Force-balance weight (WB eq. 10).",
                                                    rich_help_panel=PANEL_BALANCE)] = None,
        beta: Annotated[float | None, typer.Option("--beta", help="Torque-balance weight (WB eq. 10).",
                                                   rich_help_panel=PANEL_BALANCE)] = None,
        gamma: Annotated[float | None, typer.Option("--gamma", help="Separation penalty weight (default 1000).",
                                                    rich_help_panel=PANEL_BALANCE)] = None,
        dmin: Annotated[float | None, typer.Option("--dmin", help="Minimum gripper distance d_min (m, default 0.15).",
                                                   rich_help_panel=PANEL_BALANCE)] = None,
        penalty: Annotated[str, typer.Option(
            "--penalty", help="Separation penalty: continuous or paper (WB eq. 11 as printed).",
            rich_help_panel=PANEL_BALANCE)] = "continuous",
        solver: Annotated[str, typer.Option("--solver", help="grid (default), slsqp or grid+slsqp.",
                                            rich_help_panel=PANEL_BALANCE)] = "grid",
        all_solvers: Annotated[bool, typer.Option(
            "--all-solvers", help="Also run grid, slsqp and grid+slsqp and report each (J, errors, iterations, time).",
            rich_help_panel=PANEL_BALANCE)] = False,
        region1: Annotated[str | None, typer.Option("--region1", metavar="XMIN YMIN XMAX YMAX",
                                                    help="Region g1 of gripper 1 (m).", rich_help_panel=P.TRAY_PANEL)] = None,
        region2: Annotated[str | None, typer.Option("--region2", metavar="XMIN YMIN XMAX YMAX",
                                                    help="Region g2 of gripper 2 (m).", rich_help_panel=P.TRAY_PANEL)] = None,
        dmg_file: P.DmgFile = None,
        step: P.Step = None,
        angle_step: P.AngleStep = None,
        no_cache: P.NoCache = False,
        obj: P.Objects = [],  # noqa: B006 - typer's declaration, never mutated
        object_box: P.ObjectBox = [],  # noqa: B006
        object_mass: P.ObjectMass = [],  # noqa: B006
        penalty_factor: P.PenaltyFactor = 1000.0,
        block: P.Block = False,
        compare: Annotated[str, typer.Option(
            "--compare", help="Algorithm 1 comparison: cost (total length) or size (the paper's node count).",
            rich_help_panel=PANEL_PLAN)] = "cost",
        angle_rule: Annotated[str, typer.Option(
            "--angle-rule", help="Target angle: clearance (farthest from the edge) or middle.",
            rich_help_panel=PANEL_PLAN)] = "clearance",
        vmax: Annotated[float, typer.Option("--vmax", help="Max sliding speed (m/s).", rich_help_panel=PANEL_PLAN)] = 0.02,
        amax: Annotated[float, typer.Option("--amax", help="Max sliding acceleration (m/s^2).",
                                            rich_help_panel=PANEL_PLAN)] = 0.05,
        wmax: Annotated[float, typer.Option("--wmax", help="Max rotation speed (rad/s).", rich_help_panel=PANEL_PLAN)] = 0.5,
        strict: Annotated[bool, typer.Option(
            "--strict", help="Exit 1 when the plan exceeds an arm's force or torque limit (or no grasp pair can carry the load).",
            rich_help_panel=PANEL_PLAN)] = False,
        jobs: Annotated[int, typer.Option("--jobs", "-j", help="Worker processes for --com-file (sharing one loaded DMG).",
                                          rich_help_panel=PANEL_BATCH)] = 1,
        scheduler: Annotated[str | None, typer.Option(
            "--scheduler", metavar="tcp://HOST:PORT",
            help="With --com-file: plan the rows on this Dask cluster (the dask extra) instead of --jobs.",
            rich_help_panel=PANEL_BATCH)] = None,
        shard: Annotated[str | None, typer.Option(
            "--shard", metavar="K/N", help="With --com-file: plan only the K-th of N slices of the rows.",
            rich_help_panel=PANEL_BATCH)] = None,
        out: P.out("the plan (JSON) or plans (JSONL)") = None,
        quiet: P.Quiet = False,
        robot: Annotated[str | None, typer.Option(
            "--robot", help="Choose target angles and pairs whose whole motion this robot reaches (yumi; docs/robot.md).",
            rich_help_panel=PANEL_ROBOT)] = None,
        tray_pose: Annotated[str | None, typer.Option(
            "--tray-pose", metavar="X Y Z QX QY QZ QW",
            help="With --robot: the tray in the robot base frame (m, unit quaternion scalar last; default the robot's).",
            rich_help_panel=PANEL_ROBOT)] = None,
    ) -> None:
        """Plan the slides that balance the wrenches of the two arms (WB Problem 1 + Algorithm 1).

        Prints the plan as JSON (schema dmgplan.plan/1, docs/plan.md) on stdout or to --out; a short summary on
        stderr. Exit codes: 0 ok, 1 infeasible (unreachable target; limits exceeded with --strict), 2 bad input.

        Example: dmgplan balance --com 0.05 0.02 --mass 0.25 --out plan.json
        """
        run(Args(**locals()))


class Args(SimpleNamespace):
    """The parsed ``balance`` line: one attribute per parameter of the command (its Python name)."""


def _check(a: Args) -> None:
    """Refuse contradicting or malformed options before the (possibly long) DMG build."""
    sources = [s for s in (a.com, a.com_mm, a.com_file, a.ft_log) if s is not None]
    if len(sources) > 1 or not (sources or a.obj or a.object_box):
        # no COM source is fine with objects: the COM is then combined from the tray's and theirs
        raise InputError("give exactly one of --com X Y [Z], --com-mm X Y [Z], --com-file FILE or --ft-log FILE "
                         "(or objects with a mass, --object FILE, to compute the COM)")
    opt.choice(a.mode, "--mode", opt.MODES)
    for flag, value in (("--shard", a.shard), ("--scheduler", a.scheduler)):
        if value is not None and a.com_file is None:
            raise InputError(f"{flag} works with --com-file")
    if a.robot is not None:
        opt.choice(a.robot, "--robot", ("yumi",))  # before the rows of a batch each fail on it
    if a.tray_pose is not None and a.robot is None:
        raise InputError("--robot yumi is needed for --tray-pose (the tray in the robot base frame)")
    opt.mass_kg(a.mass)
    opt.resolution(a.step, a.angle_step)


def _plan_options(a: Args, t):
    """:class:`dmgplan.planning.options.PlanOptions` of the line, for tray ``t``."""
    from dmgplan.balance.weights import BalanceWeights
    from dmgplan.planning.options import PlanOptions
    from dmgplan.planning.trajectory import MotionLimits

    given = (("alpha", a.alpha), ("beta", a.beta), ("gamma", a.gamma), ("d_min", a.dmin))
    weights = BalanceWeights.preset(a.mode, **{k: v for k, v in given if v is not None}, penalty=a.penalty)
    regions = None
    r1, r2 = opt.region(a.region1, "--region1"), opt.region(a.region2, "--region2")
    if r1 is not None or r2 is not None:
        regions = {1: r1 or t.config.regions[1], 2: r2 or t.config.regions[2]}
    from dmgplan.balance.tiebreak import TieSlack

    if a.search_time_limit is not None and not (math.isfinite(a.search_time_limit) and a.search_time_limit >= 0):
        raise InputError(f"--search-time-limit must be a number of seconds >= 0, got {a.search_time_limit}")
    if a.search_pair_limit is not None and a.search_pair_limit < 1:
        raise InputError(f"--search-pair-limit must be a number of pairs >= 1, got {a.search_pair_limit}")
    from dmgplan.core.jsonio import deterministic_env
    from dmgplan.planning.search import PENALISED_SEARCH_PAIR_LIMIT

    # resolved here, so that a cluster's workers get it whatever their own environment says
    pairs = a.search_pair_limit or (PENALISED_SEARCH_PAIR_LIMIT if deterministic_env() else None)
    return PlanOptions(tie_tol=TieSlack(a.torque_slack, a.force_slack), search_time_limit=a.search_time_limit,
                       search_pair_limit=pairs,
                       mode=a.mode, weights=weights, solver=a.solver, compare=a.compare, angle_rule=a.angle_rule,
                       penalty_factor=a.penalty_factor, block=a.block,
                       motion=MotionLimits(vmax=a.vmax, amax=a.amax, wmax=a.wmax), strict=a.strict, regions=regions,
                       all_solvers=a.all_solvers, com_cov=_covariance(a.com_cov, a.no_robust),
                       tolerances=opt.tolerances(a.torque_tol, a.force_tol))


def run(a: Args) -> None:
    """What ``dmgplan balance`` does with its parsed line."""
    a.quiet = quiet_level(a.quiet)
    setup_logging(a.quiet)
    from dmgplan.planning.planner import Planner

    _check(a)
    shard_k_n = opt.shard(a.shard)
    xyz = opt.com_point(a.com, a.com_mm)  # checked before the (possibly long) DMG build
    starts = opt.node_ids(a.start)
    t = opt.load_tray(opt.tray_ref(a.tray, a.tray_opt), a.units, a.scale, a.quiet, a.gripper, a.dmg_file)
    options = _plan_options(a, t)
    # status lines are printed after success, so that a failure prints its one error line only
    dmg, note = opt.load_dmg(t, a.dmg_file, a.step, a.angle_step, a.no_cache, a.quiet)
    notes = [note] if note else []
    objects = opt.objects(a.obj, a.object_box, a.object_mass, a.mass, a.quiet)
    planner = Planner(t, dmg, objects, options, start=starts)
    if a.robot is not None:
        planner = _robot_planner(planner, a.robot, a.tray_pose)
        placed_note = planner.joints.placement.note(planner.joints.tray_pose)
        notes += [f"dmgplan: assumed {placed_note}"] if placed_note else []
    if a.com_file is not None:
        from dmgplan.planning.batch import read_com_file, shard_rows

        rows = shard_rows(read_com_file(a.com_file), shard_k_n)
        opt.notes(notes, a.quiet)
        raise typer.Exit(_batch(planner, rows, a.mass, a.jobs, a.out, a.quiet, a.scheduler))
    if a.ft_log is not None:
        from dmgplan.estimation.readings import ReadingOptions, estimate_from_readings
        from dmgplan.io.estimates import is_estimate_file, read_estimate

        if is_estimate_file(a.ft_log):  # an estimate written by 'dmgplan estimate'
            estimate, source = read_estimate(a.ft_log), None
        else:
            estimate, source = estimate_from_readings(a.ft_log, t,
                                                      reading=ReadingOptions(topics=a.topics, start=starts, dmg=dmg))
        plan = planner.plan_from_estimate(estimate, str(a.ft_log), a.mass, robust=not a.no_robust)
        if source is not None:
            plan = plan.with_blocks(estimate={**plan["estimate"], "bag": source})
        notes.append(f"dmgplan: estimated COM {np.round(estimate.p_com * 1000, 1).tolist()} mm, objects "
                     f"{plan['mass']['objects_kg']:.3f} kg from {a.ft_log}")
    else:
        plan = planner.plan(xyz, a.mass)
    emit_json(plan, a.out)
    opt.notes(notes + [_summary(plan)], a.quiet)
    if stopped_search(plan):
        err(stopped_warning(plan))


def _robot_planner(planner, robot: str, tray_pose: str | None):
    """``--robot``: a planner whose plans (one COM, a batch's rows, an estimate) are reachability-aware
    (dmgplan.robot.reach)."""
    from dmgplan.robot.joints import JointsOptions, RobotSpec, placed
    from dmgplan.robot.reach import ReachPlanner

    pose = parse_numbers(tray_pose, "--tray-pose", (7,), "X Y Z QX QY QZ QW (m, unit quaternion scalar last)")
    # resolved once here (a given pose wins, else the tray config's robot block, else the robot's default)
    spec, jopt = placed(RobotSpec(robot=robot), JointsOptions(tray_pose=pose), planner.tray.config.robot)
    return ReachPlanner(planner, spec, jopt)


def _batch(planner, rows: list, mass, jobs: int, out: Path | None, quiet: bool, scheduler: str | None = None) -> int:
    """Plan every row of a COM file as a JSON line (here, or on the Dask cluster at ``scheduler``);
    returns the worst exit code of the rows."""
    from dmgplan.planning.batch import run_batch_lines, tune_allocator

    tune_allocator()  # this process plans the rows itself with --jobs 1 (the workers tune their own)
    client = None
    if scheduler is not None:
        from dmgplan.planning.cluster import connect

        client = connect(scheduler)
    cb, close = progress_callback(not quiet, "planning the COM rows", "rows")
    results = []
    try:
        for r in run_batch_lines(planner, rows, mass, jobs, client):
            results.append(r)
            if cb is not None:
                cb(len(results), len(rows))
    finally:
        close()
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
