"""``dmgplan place``: where to put a box on the held tray (grid of placements, schema dmgplan.place/1)."""

from __future__ import annotations

from typing import Annotated

import typer

from .. import options as opt
from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers

PANEL_BOX = "The box to place"


def register(app: typer.Typer) -> None:
    """Add the ``place`` command to ``app``."""

    @app.command("place", cls=numbers_command(P.numbers("--start", "--object-box", size=3)))
    @handle_errors
    def place(
        tray: P.TrayArg = None,
        tray_opt: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        size: Annotated[str, typer.Option("--size", metavar="SX SY SZ", help="The box to place (m), axis-aligned.",
                                          rich_help_panel=PANEL_BOX)] = ...,
        mass: Annotated[float, typer.Option("--mass", metavar="KG", help="Its mass (kg).", rich_help_panel=PANEL_BOX)] = ...,
        grid_step: Annotated[str, typer.Option(
            "--grid-step", metavar="MM", help="Grid step of the box's centre: mm, or with a unit (5mm, 0.005m).",
            rich_help_panel=PANEL_BOX)] = "5",
        start: Annotated[str | None, typer.Option(
            "--start", metavar="N1 N2", help="Nodes the grippers hold (default: the tray's start grasps).",
            rich_help_panel=P.COM_PANEL)] = None,
        dmg_file: P.DmgFile = None,
        step: P.Step = None,
        angle_step: P.AngleStep = None,
        no_cache: P.NoCache = False,
        obj: P.Objects = [],  # noqa: B006 - typer's declaration, never mutated
        object_box: P.ObjectBox = [],  # noqa: B006
        object_mass: P.ObjectMass = [],  # noqa: B006
        out: P.Out = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Where to put a box on the tray while the grippers hold it still (no sliding).

        Every centre on a grid over the tray's top face is checked: footprint on the face, clear of both grippers'
        bodies and the objects already there, both arms within their payload and torque limits. Prints JSON (schema
        dmgplan.place/1, docs/plan.md): the best placement (least torque error, ties to the most margin), every feasible
        placement, the grid and the zero-torque line. 'dmgplan show' draws it as a heat map.
        Exit codes: 0 ok, 1 no feasible placement (the message names the binding constraint), 2 bad input.
        --step and --angle-step are the DMG's (as in every command); --grid-step the grid's.

        Example: dmgplan place --size 0.06 0.06 0.08 --mass 0.3 --grid-step 10 --out place.json
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.planning.place import PlaceProblem
        from dmgplan.planning.place import place as run_place

        sz = parse_numbers(size, "--size", (3,), "SX SY SZ (m)")
        grid_mm = opt.length_mm(grid_step, "--grid-step")
        opt.mass_kg(mass, "--mass", positive=True)
        opt.resolution(step, angle_step)
        starts = opt.node_ids(start)
        t = opt.load_tray(opt.tray_ref(tray, tray_opt), units, scale, quiet, dmg_file=dmg_file)
        objects = opt.objects(obj, object_box, object_mass, 0.0, quiet)
        dmg, dmg_note = opt.load_dmg(t, dmg_file, step, angle_step, no_cache, quiet)
        problem = PlaceProblem.create(t, dmg, sz, mass, objects, starts, grid_mm / 1000)
        doc = run_place(problem)
        emit_json(doc, out)
        if not quiet:
            if dmg_note:
                err(dmg_note)
            b = doc["best"]
            c = doc["counts"]
            err(f"dmgplan: {c['ok']} of {sum(c.values())} placements feasible; best centre "
                f"({b['center'][0] * 1000:.0f}, {b['center'][1] * 1000:.0f}) mm: |tau_e| {b['torque_error_Nm']:.4f} N m, "
                f"forces {b['force_N'][0]:.3f} / {b['force_N'][1]:.3f} N, margin {b['margin'] * 100:.0f}% of the limits; "
                f"computed in {doc['compute_time_s']:.2f} s")
