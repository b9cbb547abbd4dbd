"""Entry point: ``dmgplan COMMAND``. Each command lives in its own module under ``commands``.

Commands are registered lazily: ``dmgplan --help`` lists them from :data:`COMMANDS` (name ->
module, one-line help) without importing any, and ``dmgplan CMD`` imports only ``CMD``'s module,
so that a command pays only for the libraries it uses (``tests/test_imports.py`` checks which
heavy modules each command loads, and that the table matches the commands).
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
    "show": ("show", "Draw any document dmgplan writes as a 150 dpi PNG, an SVG or a PDF (needs matplotlib: pip install "
                     "'dmgplan\\[viz]')."),
    "export": ("export", "Export a plan's gripper poses in the robot base frame, or a DMG for a 3D viewer."),
    "joints": ("joints", "Joint trajectories of both arms of a robot (the bundled YuMi or a URDF) for a plan: IK of "
                         "every gripper pose, one arm at a time."),
    "verify": ("verify", "Check a plan or gait against the world, independently of the planner: schema and finite values "
                         "first, then walks on DMG edges, targets in the tray's regions, the motion re-sampled (1 mm, 1 "
                         "deg) on its paths, in the node arcs, on the surface, no gripper box touching the tray, an "
                         "object or the other gripper, timing within the motion limits, the wrench profile recomputed "
                         "from the world's COM and mass, and the plan's claims."),
    "validate": ("validate", "Validate dmgplan JSON files against the shipped JSON Schemas (dmgplan/schemas/)."),
}

# every command's module, in the order of COMMANDS
COMMAND_MODULES = [mod for mod, _ in COMMANDS.values()]


def reflow(text: str | None) -> str | None:
    """A docstring's help as paragraphs: the lines of a paragraph joined (a terminal of any width
    wraps them whole, never mid-sentence), blank lines kept between paragraphs."""
    if not text:
        return text
    paragraphs = [" ".join(line.strip() for line in p.strip().splitlines()) for p in text.strip().split("\n\n")]
    return "\n\n".join(p for p in paragraphs if p)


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
    cmd = group.commands[name]
    cmd.help = reflow(cmd.help)
    return cmd


def suggestion(name: str) -> str:
    """`` Did you mean 'balance'?`` for a mistyped command name, or ''."""
    import difflib

    close = difflib.get_close_matches(name, list(COMMANDS), n=1, cutoff=0.6)
    return f" Did you mean '{close[0]}'?" if close else ""


def _lazy_group():
    """A click group class whose commands are imported on first use (see :data:`COMMANDS`)."""
    from typer.core import TyperGroup

    from dmgplan_cli.common import reset_verbosity

    class LazyGroup(TyperGroup):
        """A click group whose commands are imported on first use (see :data:`COMMANDS`)."""

        def list_commands(self, ctx) -> list[str]:
            return list(COMMANDS)

        def parse_args(self, ctx, args):
            reset_verbosity()  # the level of this line only, not one left by an earlier call in this process
            return super().parse_args(ctx, args)

        def get_command(self, ctx, cmd_name: str):
            if cmd_name not in self.commands:
                cmd = load_command(cmd_name)
                if cmd is None:
                    return None
                self.commands[cmd_name] = cmd
            return self.commands[cmd_name]

        def resolve_command(self, ctx, args):
            try:
                from typer._click import exceptions as click  # the click that typer runs on
            except ImportError:  # a typer on the standalone click
                from click import exceptions as click

            name = args[0] if args else ""
            if name and not name.startswith("-") and self.get_command(ctx, name) is None:
                raise click.UsageError(f"No such command '{name}'.{suggestion(name)}", ctx)
            return super().resolve_command(ctx, args)

        def format_commands(self, ctx, formatter) -> None:
            """The command list of ``--help`` from :data:`COMMANDS`, without importing the commands."""
            rows = [(name, help_) for name, (_, help_) in COMMANDS.items()]
            limit = formatter.width - 6 - max(len(n) for n, _ in rows)
            rows = [(n, h if len(h) <= limit else h[: max(limit - 3, 10)].rsplit(" ", 1)[0] + "...") for n, h in rows]
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    return LazyGroup


def _add_main_options(app) -> None:
    """``--version``, ``-v/--verbose`` and ``--log-level`` on the application itself."""
    import typer

    from dmgplan_cli.common import set_verbosity

    def _version(value: bool) -> None:
        if value:
            typer.echo(f"dmgplan {dmgplan.__version__}")
            raise typer.Exit()

    def _verbose(value: int) -> None:
        if value:
            set_verbosity("debug")

    def _level(value: str | None) -> None:
        if value is not None:
            set_verbosity(value)

    @app.callback()
    def main(
        version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                     help="Print the version and exit."),
        verbose: int = typer.Option(0, "--verbose", "-v", count=True, callback=_verbose, expose_value=False,
                                    help="More messages on stderr (debug); also accepted after the command."),
        log_level: str | None = typer.Option(None, "--log-level", metavar="LEVEL", callback=_level, expose_value=False,
                                             help="Messages on stderr: debug, info (default), warning or error; "
                                                  "also accepted after the command."),
    ) -> None:
        """dmgplan: bimanual in-hand sliding planner. Try 'dmgplan COMMAND --help': every command's help ends with
        examples that run as shown."""


def _make_app():
    """The typer application (built on first use: ``dmgplan --version`` does not import typer)."""
    import typer

    app = typer.Typer(
        name="dmgplan",
        cls=_lazy_group(),
        help="Plan bimanual in-hand sliding on a tray: DMG build, wrench balancing, COM estimation, gaits.",
        no_args_is_help=True,
        add_completion=True,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    _add_main_options(app)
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

    app(prog_name="dmgplan")


if __name__ == "__main__":
    run()
