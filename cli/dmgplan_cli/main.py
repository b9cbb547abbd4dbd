"""Entry point: ``dmgplan COMMAND``. Each command lives in its own module under ``commands``."""

from __future__ import annotations

import importlib

import typer

import dmgplan

app = typer.Typer(
    name="dmgplan",
    help="Plan bimanual in-hand sliding on a tray: DMG build, wrench balancing, COM estimation, gaits.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# command modules, each with a ``register(app)`` function
COMMAND_MODULES = ["build", "info", "path", "import_dmg", "balance", "estimate", "simulate", "gait", "show", "export", "validate", "verify"]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dmgplan {dmgplan.__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """dmgplan: bimanual in-hand sliding planner."""


for _name in COMMAND_MODULES:
    try:
        _mod = importlib.import_module(f"dmgplan_cli.commands.{_name}")
    except ModuleNotFoundError as _exc:
        if _exc.name != f"dmgplan_cli.commands.{_name}":
            raise
        continue
    _mod.register(app)


def run() -> None:
    """Console-script entry point."""
    app()
