"""``dmgplan validate FILE...``: check DMG / plan / gait / estimate JSON (or JSON lines) files."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from .. import params as P
from ..common import err, error_line, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command


def register(app: typer.Typer) -> None:
    """Add the ``validate`` command to ``app``."""

    @app.command("validate", cls=numbers_command())
    @handle_errors
    def validate(
        files: list[Path] = typer.Argument(..., metavar="FILE...",
                                           help="JSON documents written by dmgplan (or by hand), or JSON lines files; "
                                                "'-': one read from stdin."),
        quiet: P.Quiet = False,
    ) -> None:
        """Validate dmgplan JSON files against the shipped JSON Schemas (dmgplan/schemas/).

        The kind of each document comes from its "schema" key (dmgplan.dmg/1, dmgplan.plan/1, dmgplan.gait/1,
        dmgplan.estimate/1, ...); a DMG also gets the consistency checks of loading (edges name existing nodes,
        normals are unit vectors, ...). A JSON lines file (a batch's plans.jsonl) is checked line by line.
        Every file given is checked: one "ok" line per valid file on stderr, one error line per invalid one
        (naming the file, the line and the JSON path of its first problem); exit 0 when all are valid, else 2.

        Example: dmgplan validate plan.json plans.jsonl
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.errors import DmgplanError
        from dmgplan.io.validate import validate_file, validate_text

        worst = 0
        for f in files:
            try:
                r = validate_text(sys.stdin.read(), "stdin") if str(f) == "-" else validate_file(f)
            except DmgplanError as exc:
                err(error_line(exc))
                worst = max(worst, exc.exit_code)
                continue
            if not quiet:
                err(f"dmgplan: {r.summary()}")
        if worst:
            if len(files) > 1 and not quiet:
                err(f"dmgplan: {len(files)} files checked, some invalid")
            raise typer.Exit(worst)
