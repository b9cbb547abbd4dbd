"""``dmgplan verify PLAN``: an independent re-check of a plan or gait."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from .. import options as opt
from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command


def register(app: typer.Typer) -> None:
    """Add the ``verify`` command to ``app``."""

    @app.command("verify", cls=numbers_command())
    @handle_errors
    def verify(
        plan: Path = typer.Argument(..., metavar="PLAN", help="A plan (balance) or gait JSON; '-': read it from stdin."),
        dmg_file: Annotated[Path | None, typer.Option(
            "--dmg", help="The DMG JSON the plan was made on (default: the cache, or built).",
            rich_help_panel=P.DMG_PANEL)] = None,
        tray: P.tray("Tray config, bundled name or mesh (default: the one the plan names).") = None,
        units: P.Units = None,
        scale: P.Scale = None,
        out: P.out("the report (JSON)") = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Re-check a plan or gait independently of the planner: walks on DMG edges, targets in their regions,
        samples on their paths, no gripper body overlapping an object or the other gripper at any instant
        (re-sampled at 1 mm / 1 deg, FCL), the motion limits and the wrench profile.

        Prints the report (schema dmgplan.verify/1: ok and one entry per check) on stdout or to --out.
        Exit codes: 0 every check holds, 1 a check fails, 2 bad input (e.g. another DMG than the plan's).

        Example: dmgplan verify plan.json --dmg paper_tray.dmg.json
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.dmg.cache import load_or_build
        from dmgplan.dmg.graph import DMG
        from dmgplan.errors import InputError
        from dmgplan.io.verify import verify_plan

        doc = opt.read_document(plan)
        if not isinstance(doc, dict):
            raise InputError(f"{plan}: expected a plan or gait JSON object")
        t = opt.tray_for_document(doc, tray, units, scale, quiet)
        if t is None:
            raise InputError(f"{plan}: cannot find the plan's tray; give it with --tray")
        if dmg_file is not None:
            dmg = DMG.load(dmg_file)
        else:
            res = doc.get("dmg") or {}
            dmg, _ = load_or_build(t, res.get("step_m"), res.get("angle_step_rad") or math.radians(5.0))
            ident = res.get("identity")
            if ident is not None and ident != dmg.identity():
                raise InputError(f"the plan was made on DMG {ident}; the DMG of its tray at its resolution (cached or "
                                 f"built) is {dmg.identity()}: give the plan's DMG with --dmg FILE")
        report = verify_plan(doc, dmg, t)
        emit_json(report, out)
        if not quiet:
            bad = [k for k, c in report["checks"].items() if not c["ok"]]
            err("dmgplan: verified: every check holds" if not bad else
                "dmgplan: verify FAILED: " + "; ".join(f"{k}: {report['checks'][k]['detail']}" for k in bad))
        if not report["ok"]:
            raise typer.Exit(1)
