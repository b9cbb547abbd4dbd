"""``dmgplan place``: where to put a box on the held tray (grid of placements, schema dmgplan.place/1)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from dmgplan.errors import InputError

from .. import options as opt
from ..common import emit_json, err, handle_errors, setup_logging
from ..multivalue import numbers_command, parse_numbers


def register(app: typer.Typer) -> None:
    """Add the ``place`` command to ``app``."""

    @app.command("place", cls=numbers_command({"--size": 3, "--start": 2, "--object-box": 6}))
    @handle_errors
    def place(
        tray: str | None = typer.Argument(None, help="Tray config (YAML), bundled name or mesh; default the paper tray."),
        size: str = typer.Option(..., "--size", metavar="SX SY SZ", help="The box to place (m), axis-aligned."),
        mass: float = typer.Option(..., "--mass", help="Its mass (kg)."),
        start: str | None = typer.Option(None, "--start", metavar="N1 N2", help="Nodes the grippers hold (default: the tray's start grasps)."),
        dmg_file: Path | None = typer.Option(None, "--dmg", help="Use this DMG JSON instead of building (or the cache)."),
        step: float = typer.Option(5.0, "--step", help="Grid step (mm) of the box's centre."),
        dmg_step: float | None = typer.Option(None, "--dmg-step", help="DMG step (mm) when building; default the tray's."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Do not read or write the DMG cache."),
        obj: list[Path] = typer.Option([], "--object", help="Object YAML already on the tray (obstacle + mass); repeatable."),
        object_box: list[str] = typer.Option([], "--object-box", metavar="CX CY CZ SX SY SZ", help="A box already on the tray (m); repeatable."),
        object_mass: list[float] = typer.Option([], "--object-mass", help="Mass (kg) of each --object-box, in order."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Write the JSON here; default stdout."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr."),
    ) -> None:
        """Where to put a box on the tray while the grippers hold it still (no sliding).

        Every centre on a grid over the tray's top face is checked: footprint on the face, clear of both grippers'
        bodies and the objects already there, both arms within their payload and torque limits. Prints JSON (schema
        dmgplan.place/1, docs/plan.md): the best placement (least torque error, ties to the most margin), every feasible
        placement, the grid and the zero-torque line. 'dmgplan show' draws it as a heat map.
        Exit codes: 0 ok, 1 no feasible placement (the message names the binding constraint), 2 bad input.
        Example: dmgplan place --size 0.06 0.06 0.08 --mass 0.3
        """
        setup_logging(quiet)
        from dmgplan.planning.place import PlaceProblem
        from dmgplan.planning.place import place as run_place

        sz = parse_numbers(size, "--size", (3,), "SX SY SZ (m)")
        if not (math.isfinite(step) and step > 0):
            raise InputError(f"--step must be a positive length in mm, got {step:g}")
        if not (math.isfinite(mass) and mass > 0):
            raise InputError(f"--mass must be a positive number (kg), got {mass:g}")
        opt.positive(dmg_step, "--dmg-step", "length in mm")
        starts = opt.node_ids(start)
        t = opt.tray_for(tray, dmg_file)
        objects = opt.objects(obj, object_box, object_mass)
        dmg, _ = opt.load_dmg(t, dmg_file, dmg_step, None, no_cache, quiet)
        problem = PlaceProblem.create(t, dmg, sz, mass, objects, starts, step / 1000)
        doc = run_place(problem)
        emit_json(doc, out)
        if not quiet:
            b = doc["best"]
            c = doc["counts"]
            err(f"dmgplan: {c['ok']} of {sum(c.values())} placements feasible; best centre "
                f"({b['center'][0] * 1000:.0f}, {b['center'][1] * 1000:.0f}) mm: |tau_e| {b['torque_error_Nm']:.4f} N m, "
                f"forces {b['force_N'][0]:.3f} / {b['force_N'][1]:.3f} N, margin {b['margin']:.2f}; "
                f"{doc['compute_time_s']:.2f} s")
