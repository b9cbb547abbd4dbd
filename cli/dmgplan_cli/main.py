"""Entry point: ``dmgplan COMMAND``. Each command lives in its own module under ``commands``.

Commands are registered lazily: ``dmgplan --help`` lists them from :data:`COMMANDS` (name ->
module, one-line help) without importing any, and ``dmgplan CMD`` imports only ``CMD``'s module,
so that a command pays only for the libraries it uses (``tests/test_imports.py`` checks which
heavy modules each command loads; ``tests/test_cli_lazy.py`` that the table matches the commands).
"""

from __future__ import annotations

import importlib
import sys

import dmgplan

# command name -> (module under dmgplan_cli.commands with a ``register(app)``, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "build": ("build", "Build the Dexterous Manipulation Graph of a tray and write it as DMG JSON (docs/dmg.md)."),
    "info": ("info", "Summarise a DMG: nodes, edges, components (normals, node counts), arcs per node, resolution, "
                     "build time, tray identity."),
    "path": ("path", "Shortest in-hand path of one gripper between two DMG nodes (Dijkstra), around box obstacles."),
    "import-dmg": ("import_dmg", "Import a DMG written by the authors' C++ code (their text format) as dmgplan DMG JSON."),
    "balance": ("balance", "Plan the slides that balance the wrenches of the two arms (WB Problem 1 + Algorithm 1)."),
    "estimate": ("estimate", "Estimate the centre of mass of tray + objects from a force-torque log (JSON on stdout)."),
    "simulate": ("simulate", "Write a synthetic force-torque log (CSV) for a COM and mass at given grasps."),
    "gait": ("gait", "Plan a gait: single-gripper slides that keep both arms within their limits at every pose "
                     "(MG pruning rule)."),
    "place": ("place", "Where to put a box on the tray while the grippers hold it still (no sliding)."),
    "show": ("show", "Draw a DMG or a plan as a 150 dpi PNG (needs matplotlib: pip install 'dmgplan\\[viz]')."),
    "export": ("export", "Export a plan's gripper poses in the robot base frame, or a DMG for a 3D viewer."),
    "joints": ("joints", "Joint trajectories of both arms of a robot (the bundled YuMi or a URDF) for a plan: IK of "
                         "every gripper pose, one arm at a time."),
    "verify": ("verify", "Re-check a plan or gait independently of the planner: walks on DMG edges, targets in their "
                         "regions, samples on their paths, no gripper body overlapping an object or the other gripper "
                         "at any instant (re-sampled at 1 mm / 1 deg, FCL), the motion limits and the wrench profile."),
    "validate": ("validate", "Validate dmgplan JSON files against the shipped JSON Schemas (dmgplan/schemas/)."),
}

# kept for callers that list the modules
COMMAND_MODULES = [mod for mod, _ in COMMANDS.values()]


def load_command(name: str):
    """The click command ``name``, built from its module (imported now); None when unknown."""
    import typer

    if name not in COMMANDS:
        return None
    module = importlib.import_module(f"dmgplan_cli.commands.{COMMANDS[name][0]}")
    sub = typer.Typer(add_completion=False, pretty_exceptions_enable=False,
                      context_settings={"help_option_names": ["-h", "--help"]})
    module.register(sub)
    group = typer.main.get_group(sub)
    return group.commands[name]


def _make_app():
    """The typer application (built on first use: ``dmgplan --version`` does not import typer)."""
    import typer
    from typer.core import TyperGroup

    class LazyGroup(TyperGroup):
        """A click group whose commands are imported on first use (see :data:`COMMANDS`)."""

        def list_commands(self, ctx) -> list[str]:
            return list(COMMANDS)

        def get_command(self, ctx, cmd_name: str):
            if cmd_name not in self.commands:
                cmd = load_command(cmd_name)
                if cmd is None:
                    return None
                self.commands[cmd_name] = cmd
            return self.commands[cmd_name]

        def format_commands(self, ctx, formatter) -> None:
            """The command list of ``--help`` from :data:`COMMANDS`, without importing the commands."""
            rows = [(name, help_) for name, (_, help_) in COMMANDS.items()]
            limit = formatter.width - 6 - max(len(n) for n, _ in rows)
            rows = [(n, h if len(h) <= limit else h[: max(limit - 3, 10)].rsplit(" ", 1)[0] + "...") for n, h in rows]
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    app = typer.Typer(
        name="dmgplan",
        cls=LazyGroup,
        help="Plan bimanual in-hand sliding on a tray: DMG build, wrench balancing, COM estimation, gaits.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        context_settings={"help_option_names": ["-h", "--help"]},
    )

    def _version(value: bool) -> None:
        if value:
            typer.echo(f"dmgplan {dmgplan.__version__}")
            raise typer.Exit()

    @app.callback()
    def main(
        version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                     help="Print the version and exit."),
    ) -> None:
        """dmgplan: bimanual in-hand sliding planner."""

    return app


def __getattr__(name: str):
    """``app`` (the typer application) is made on first access."""
    if name == "app":
        app = globals()["app"] = _make_app()
        return app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def run() -> None:
    """Console-script entry point."""
    if sys.argv[1:] == ["--version"]:  # answered before the CLI framework is imported
        sys.stdout.write(f"dmgplan {dmgplan.__version__}\n")
        return
    from dmgplan_cli.main import app

    app()
