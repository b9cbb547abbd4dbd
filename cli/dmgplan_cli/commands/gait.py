"""``dmgplan gait``: a sequence of single-gripper slides keeping both arms within their limits (docs/theory.md#tray-gaits)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from dmgplan.errors import InputError

from .. import options as opt
from ..common import emit_json, err, handle_errors, setup_logging
from ..multivalue import numbers_command

GOALS = ("balanced", "targets")
SOLVERS = ("astar", "dijkstra", "sarsa")


def _summary(g: dict) -> str:
    gait, s, b = g["gait"], g["search"], g["balance"]
    runs = ", ".join(f"g{r['gripper']} {r['length_m'] * 1000:.0f} mm" for r in gait["runs"]) or "no slide"
    peak = g["wrench_profile"]["peak"]
    lim = g["limits"]
    cmp = g.get("plan_comparison") or {}
    extra = ""
    if cmp.get("feasible"):
        extra = f"; the balance plan: {cmp['limit_violations']} poses over a limit"
    return (
        f"dmgplan: gait of {gait['n_slides']} slides in {gait['n_runs']} runs ({runs}), {gait['length_m'] * 1000:.0f} mm, "
        f"{g['trajectory']['duration_s']:.1f} s; {s['solver']}{' (optimal)' if s['optimal'] else ' (approximate)'}: "
        f"{s['expanded']} states expanded in {s['time_s']:.3f} s; peak |f| {max(peak['force_N']):.2f}/{lim['force_N']:.2f} N, "
        f"|tau| {peak['torque_Nm']:.3f}/{lim['torque_Nm']:.3f} N m; |tau_e| {b['before']['torque_error_Nm']:.4f} -> "
        f"{b['after']['torque_error_Nm']:.4f} N m, |f_e| {b['before']['force_error_N']:.3f} -> {b['after']['force_error_N']:.3f} N"
        + extra
    )


def register(app: typer.Typer) -> None:
    """Add the ``gait`` command to ``app``."""

    @app.command("gait", cls=numbers_command({"--com": 3, "--com-mm": 3, "--start": 2, "--object-box": 6}))
    @handle_errors
    def gait(
        tray: str | None = typer.Argument(None, help="Tray config (YAML), bundled name or mesh; default the paper tray."),
        com: str | None = typer.Option(None, "--com", metavar="X Y [Z]",
                                       help="COM of tray + objects (m, tray frame); Z defaults to the tray's mid-plane."),
        com_mm: str | None = typer.Option(None, "--com-mm", metavar="X Y [Z]", help="The same in millimetres."),
        mass: float | None = typer.Option(None, "--mass", help="Objects' mass (kg) added to the tray's own (default 0)."),
        limit_force: float | None = typer.Option(None, "--limit-force", help="Per-arm force limit (N); default the tray config's."),
        limit_torque: float | None = typer.Option(None, "--limit-torque", help="Per-arm torque limit (N m); default the tray config's."),
        mode: str = typer.Option("torque", "--mode", help="Balance of the goal: torque (alpha=0, beta=100), force (alpha=10, beta=0) or both."),
        goal: str = typer.Option("balanced", "--goal", help="balanced: any pair within --tolerance of the Problem 1 optimum; targets: the balance plan's targets."),
        tolerance: float = typer.Option(1e-5, "--tolerance", help="Goal slack per unit weight: J <= J* + tol (alpha + beta)."),
        torque_tol: float | None = typer.Option(None, "--torque-tolerance", help="Goal: any pair with torque error <= T (N m) (replaces --goal)."),
        force_tol: float | None = typer.Option(None, "--force-tolerance", help="Goal: any pair with force error <= F (N) (with or without --torque-tolerance)."),
        dmg_file: Path | None = typer.Option(None, "--dmg", help="Use this DMG JSON instead of building (or the cache)."),
        step: float | None = typer.Option(None, "--step", help="DMG step (mm) when building; default the tray's."),
        angle_step: float | None = typer.Option(None, "--angle-step", help="DMG angle step (deg) when building."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Do not read or write the DMG cache."),
        start: str | None = typer.Option(None, "--start", metavar="N1 N2", help="Start node ids of gripper 1 and 2 (default: the tray's start grasps)."),
        solver: str = typer.Option("astar", "--solver", help="astar (exact, default), dijkstra (exact) or sarsa (approximate, learned)."),
        seed: int = typer.Option(0, "--seed", help="Random seed of --solver sarsa."),
        episodes: int = typer.Option(100, "--episodes", help="Learning episodes of --solver sarsa."),
        max_expansions: int = typer.Option(500_000, "--max-expansions", help="Search budget (states expanded)."),
        no_collisions: bool = typer.Option(False, "--no-collisions", help="Do not check the sliding gripper against the other gripper's body."),
        obj: list[Path] = typer.Option([], "--object", help="Object YAML on the tray (obstacle + mass); repeatable."),
        object_box: list[str] = typer.Option([], "--object-box", metavar="CX CY CZ SX SY SZ", help="A box obstacle on the tray (m); repeatable."),
        object_mass: list[float] = typer.Option([], "--object-mass", help="Mass (kg) of each --object-box, in order."),
        compare_plan: bool = typer.Option(False, "--compare-plan", help="Also run the balance plan and report its limit violations."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Write the gait (JSON) here; default stdout."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr."),
    ) -> None:
        """Plan a gait: single-gripper slides that keep both arms within their limits at every pose (MG pruning rule).

        Searches the product of the two grippers' DMG nodes, pruned by the Manipulation Gaits rule (every slide
        keeps both arms within their force and torque limits along its whole path; letting go is pruned unless
        one arm alone can carry the tray), for the cheapest sequence of slides ending in a balanced pair. Prints
        the gait as JSON (schema dmgplan.gait/1, docs/gaits.md) on stdout or to --out, a one-line summary on
        stderr. Exit codes: 0 ok, 1 no safe gait (the message says why), 2 bad input.
        Example: dmgplan gait --com -0.03 0.03 --mass 0.35 --mode force --goal targets
        """
        setup_logging(quiet)
        from dmgplan.gait.options import GaitOptions, SarsaOptions
        from dmgplan.gait.planner import GaitPlanner
        from dmgplan.model.gripper import Limits

        if (com is None) == (com_mm is None):
            raise InputError("give exactly one of --com X Y [Z] (m) or --com-mm X Y [Z] (mm)")
        opt.choice(mode, "--mode", opt.MODES)
        opt.choice(goal, "--goal", GOALS)
        opt.choice(solver, "--solver", SOLVERS)
        opt.positive(limit_force, "--limit-force")
        opt.positive(limit_torque, "--limit-torque")
        if not (math.isfinite(tolerance) and tolerance >= 0):
            raise InputError(f"--tolerance must be a finite number >= 0, got {tolerance}")
        if max_expansions < 1 or episodes < 1:
            raise InputError("--max-expansions and --episodes must be >= 1")
        opt.resolution(step, angle_step)
        xyz = opt.com_point(com, com_mm)
        starts = opt.node_ids(start)
        t = opt.tray_for(tray, dmg_file)
        lim = t.config.limits
        limits = Limits(force=limit_force if limit_force is not None else lim.force,
                        torque=limit_torque if limit_torque is not None else lim.torque)
        dmg, note = opt.load_dmg(t, dmg_file, step, angle_step, no_cache, quiet)
        opt.notes([note] if note else [], quiet)
        options = GaitOptions(mode=mode, goal=goal, tolerance=tolerance, solver=solver, limits=limits,
                              max_expansions=max_expansions, collisions=not no_collisions, seed=seed,
                              sarsa=SarsaOptions(episodes=episodes), compare_plan=compare_plan,
                              tolerances=opt.tolerances(torque_tol, force_tol))
        objects = opt.objects(obj, object_box, object_mass)
        result = GaitPlanner(t, dmg, objects, options, start=starts).plan(xyz, mass)
        emit_json(result, out)
        if not quiet:
            err(_summary(result))
