"""``dmgplan verify PLAN``: an independent re-check of a plan or gait."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from ..common import emit_json, err, handle_errors, setup_logging


def register(app: typer.Typer) -> None:
    """Add the ``verify`` command to ``app``."""

    @app.command("verify")
    @handle_errors
    def verify(
        plan: Path = typer.Argument(..., metavar="PLAN", help="A plan (balance) or gait JSON."),
        dmg_file: Path | None = typer.Option(None, "--dmg", help="The DMG JSON the plan was made on (default: the cache, or built)."),
        tray: str | None = typer.Option(None, "--tray", help="Tray config or mesh (default: the one the plan names)."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Write the report (JSON) here; default stdout."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr."),
    ) -> None:
        """Re-check a plan or gait independently of the planner: walks on DMG edges, targets in their regions,
        samples on their paths, no gripper body overlapping an object or the other gripper at any instant
        (re-sampled at 1 mm / 1 deg, FCL), the motion limits and the wrench profile.

        Prints the report (schema dmgplan.verify/1: ok and one entry per check) on stdout or to --out.
        Exit codes: 0 every check holds, 1 a check fails, 2 bad input (e.g. another DMG than the plan's).
        Example: dmgplan verify plan.json --dmg paper.dmg.json
        """
        setup_logging(quiet)
        from dmgplan.core.jsonio import read_json
        from dmgplan.dmg.cache import load_or_build
        from dmgplan.dmg.graph import DMG
        from dmgplan.errors import InputError
        from dmgplan.io.documents import load_tray_for
        from dmgplan.io.verify import verify_plan

        doc = read_json(plan)
        if not isinstance(doc, dict):
            raise InputError(f"{plan}: expected a plan or gait JSON object")
        t = load_tray_for(doc.get("tray"), tray)
        if t is None:
            raise InputError(f"{plan}: cannot find the plan's tray; give it with --tray")
        if dmg_file is not None:
            dmg = DMG.load(dmg_file)
        else:
            res = doc.get("dmg") or {}
            dmg, _ = load_or_build(t, res.get("step_m"), res.get("angle_step_rad") or math.radians(5.0))
        report = verify_plan(doc, dmg, t)
        emit_json(report, out)
        if not quiet:
            bad = [k for k, c in report["checks"].items() if not c["ok"]]
            err("dmgplan: verified: every check holds" if not bad else
                "dmgplan: verify FAILED: " + "; ".join(f"{k}: {report['checks'][k]['detail']}" for k in bad))
        if not report["ok"]:
            raise typer.Exit(1)
