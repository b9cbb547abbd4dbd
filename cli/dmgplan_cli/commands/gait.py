"""``dmgplan gait``: a sequence of single-gripper slides keeping both arms within their limits (docs/theory.md#tray-gaits)."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Annotated

import typer

from dmgplan.errors import InputError

from .. import options as opt
from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command

GOALS = ("balanced", "targets")
SOLVERS = ("astar", "dijkstra", "sarsa")


def _count(n: int, noun: str) -> str:
    """``1 run``, ``3 runs``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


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
        f"dmgplan: gait of {_count(gait['n_slides'], 'slide')} in {_count(gait['n_runs'], 'run')} ({runs}), "
        f"{gait['length_m'] * 1000:.0f} mm, gait duration {g['trajectory']['duration_s']:.1f} s; {s['solver']}{' (optimal)' if s['optimal'] else ' (approximate)'}: "
        f"{s['expanded']} states expanded in {s['time_s']:.3f} s; peak |f| {max(peak['force_N']):.2f}/{lim['force_N']:.2f} N, "
        f"|tau| {peak['torque_Nm']:.3f}/{lim['torque_Nm']:.3f} N m; |tau_e| {b['before']['torque_error_Nm']:.4f} -> "
        f"{b['after']['torque_error_Nm']:.4f} N m, |f_e| {b['before']['force_error_N']:.3f} -> {b['after']['force_error_N']:.3f} N"
        + extra
    )


PANEL_GOAL = "Goal and limits"
PANEL_SEARCH = "Search"


def register(app: typer.Typer) -> None:
    """Add the ``gait`` command to ``app``."""

    @app.command("gait", cls=numbers_command(P.numbers("--com", "--com-mm", "--start", "--object-box")))
    @handle_errors
    def gait(
        tray: P.TrayArg = None,
        tray_opt: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        gripper: P.Gripper = None,
        com: P.Com = None,
        com_mm: P.ComMm = None,
        mass: P.mass("Objects' mass (kg) added to the tray's own (default 0).") = None,
        start: P.Start = None,
        mode: P.Mode = "torque",
        goal: Annotated[str, typer.Option(
            "--goal", help="balanced: any pair within --tolerance of the Problem 1 optimum; targets: the balance plan's targets.",
            rich_help_panel=PANEL_GOAL)] = "balanced",
        tolerance: Annotated[float, typer.Option(
            "--tolerance", help="Goal slack per unit weight: J <= J* + tol (alpha + beta).", rich_help_panel=PANEL_GOAL)] = 1e-5,
        torque_tol: P.TorqueTolerance = None,
        force_tol: P.ForceTolerance = None,
        limit_force: Annotated[float | None, typer.Option(
            "--limit-force", metavar="N", help="Per-arm force limit (N); default the tray config's.",
            rich_help_panel=PANEL_GOAL)] = None,
        limit_torque: Annotated[float | None, typer.Option(
            "--limit-torque", metavar="NM", help="Per-arm torque limit (N m); default the tray config's.",
            rich_help_panel=PANEL_GOAL)] = None,
        dmg_file: P.DmgFile = None,
        step: P.Step = None,
        angle_step: P.AngleStep = None,
        no_cache: P.NoCache = False,
        solver: Annotated[str, typer.Option(
            "--solver", help="astar (exact, default), dijkstra (exact) or sarsa (approximate, learned).",
            rich_help_panel=PANEL_SEARCH)] = "astar",
        seed: Annotated[int, typer.Option("--seed", help="Random seed of --solver sarsa.", rich_help_panel=PANEL_SEARCH)] = 0,
        episodes: Annotated[int, typer.Option("--episodes", help="Learning episodes of --solver sarsa.",
                                              rich_help_panel=PANEL_SEARCH)] = 100,
        max_expansions: Annotated[int, typer.Option("--max-expansions", help="Search budget (states expanded).",
                                                    rich_help_panel=PANEL_SEARCH)] = 500_000,
        no_collisions: Annotated[bool, typer.Option(
            "--no-collisions", help="Do not check the sliding gripper against the other gripper's body.",
            rich_help_panel=PANEL_SEARCH)] = False,
        compare_plan: Annotated[bool, typer.Option(
            "--compare-plan", help="Also run the balance plan and report its limit violations.",
            rich_help_panel=PANEL_SEARCH)] = False,
        obj: P.Objects = [],  # noqa: B006 - typer's declaration, never mutated
        object_box: P.ObjectBox = [],  # noqa: B006
        object_mass: P.ObjectMass = [],  # noqa: B006
        out: P.out("the gait (JSON)") = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Plan a gait: single-gripper slides that keep both arms within their limits at every pose (MG pruning rule).

        Searches the product of the two grippers' DMG nodes, pruned by the Manipulation Gaits rule (every slide
        keeps both arms within their force and torque limits along its whole path; letting go is pruned unless
        one arm alone can carry the tray), for the cheapest sequence of slides ending in a balanced pair. Prints
        the gait as JSON (schema dmgplan.gait/1, docs/gaits.md) on stdout or to --out, a one-line summary on
        stderr. Exit codes: 0 ok, 1 no safe gait (the message says why), 2 bad input.

        Example: dmgplan gait --com 0.04 -0.03 --mass 0.2 --step 20 --angle-step 20 --out gait.json
        """
        run(Args(**locals()))


class Args(SimpleNamespace):
    """The parsed ``gait`` line: one attribute per parameter of the command (its Python name)."""


def _check(a: Args) -> None:
    """Refuse malformed options before the DMG build."""
    if (a.com is None) == (a.com_mm is None):
        raise InputError("give exactly one of --com X Y [Z] (m) or --com-mm X Y [Z] (mm)")
    opt.choice(a.mode, "--mode", opt.MODES)
    opt.choice(a.goal, "--goal", GOALS)
    opt.choice(a.solver, "--solver", SOLVERS)
    opt.positive(a.limit_force, "--limit-force", "force in N")
    opt.positive(a.limit_torque, "--limit-torque", "torque in N m")
    opt.mass_kg(a.mass)
    if not (math.isfinite(a.tolerance) and a.tolerance >= 0):
        raise InputError(f"--tolerance must be a finite number >= 0, got {a.tolerance}")
    if a.max_expansions < 1 or a.episodes < 1:
        raise InputError("--max-expansions and --episodes must be >= 1")
    opt.resolution(a.step, a.angle_step)


def run(a: Args) -> None:
    """What ``dmgplan gait`` does with its parsed line."""
    a.quiet = quiet_level(a.quiet)
    setup_logging(a.quiet)
    from dmgplan.gait.options import GaitOptions, SarsaOptions
    from dmgplan.gait.planner import GaitPlanner
    from dmgplan.model.gripper import Limits

    _check(a)
    xyz = opt.com_point(a.com, a.com_mm)
    starts = opt.node_ids(a.start)
    t = opt.load_tray(opt.tray_ref(a.tray, a.tray_opt), a.units, a.scale, a.quiet, a.gripper, a.dmg_file)
    lim = t.config.limits
    limits = Limits(force=a.limit_force if a.limit_force is not None else lim.force,
                    torque=a.limit_torque if a.limit_torque is not None else lim.torque)
    dmg, note = opt.load_dmg(t, a.dmg_file, a.step, a.angle_step, a.no_cache, a.quiet)
    opt.notes([note] if note else [], a.quiet)
    options = GaitOptions(mode=a.mode, goal=a.goal, tolerance=a.tolerance, solver=a.solver, limits=limits,
                          max_expansions=a.max_expansions, collisions=not a.no_collisions, seed=a.seed,
                          sarsa=SarsaOptions(episodes=a.episodes), compare_plan=a.compare_plan,
                          tolerances=opt.tolerances(a.torque_tol, a.force_tol))
    objects = opt.objects(a.obj, a.object_box, a.object_mass, a.mass, a.quiet)
    result = GaitPlanner(t, dmg, objects, options, start=starts).plan(xyz, a.mass)
    emit_json(result, a.out)
    if not a.quiet:
        err(_summary(result))
