"""``dmgplan validate FILE...``: check DMG / plan / gait / estimate JSON (or JSON lines) files."""

from __future__ import annotations

from pathlib import Path

import typer

from ..common import err, handle_errors, setup_logging


def register(app: typer.Typer) -> None:
    """Add the ``validate`` command to ``app``."""

    @app.command("validate")
    @handle_errors
    def validate(
        files: list[Path] = typer.Argument(..., metavar="FILE...",
                                           help="JSON documents written by dmgplan (or by hand), or JSON lines files."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No 'ok' line; only the exit code and errors."),
    ) -> None:
        """Validate dmgplan JSON files against the shipped JSON Schemas (dmgplan/schemas/).

        The kind of each document comes from its "schema" key (dmgplan.dmg/1, dmgplan.plan/1, dmgplan.gait/1,
        dmgplan.estimate/1, ...); a DMG also gets the consistency checks of loading (edges name existing nodes,
        normals are unit vectors, ...). A JSON lines file (a batch's plans.jsonl) is checked line by line.
        Prints one "ok" line per file on stderr and exits 0, or one error line naming the file, the line and
        the JSON path of the first problem and exits 2. Example: dmgplan validate plan.json plans.jsonl
        """
        setup_logging(quiet)
        from dmgplan.io.validate import validate_file

        reports = [validate_file(f) for f in files]  # the first problem stops the command
        if not quiet:
            for r in reports:
                err(f"dmgplan: {r.summary()}")
