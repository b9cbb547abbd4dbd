"""Shared option declarations: every flag used by two or more commands is declared here, once.

A command declares a shared flag by its alias (``com: params.Com = None``); a flag whose help
differs by command takes a factory (``out: params.out("the plan (JSON)") = None``). Options are
grouped in help panels (``rich_help_panel``) by what they are about: :data:`TRAY_PANEL`,
:data:`COM_PANEL`, :data:`DMG_PANEL`, :data:`OBJECTS_PANEL`, :data:`OUTPUT_PANEL`; a command adds
its own flags to those panels or to its own. Old spellings stay accepted as hidden aliases
(:data:`dmgplan_cli.multivalue.ALIASES`: ``--obstacle-box`` for ``--object-box``, ``--dmg-step``
for ``--step``), rewritten before parsing so that help shows one spelling.

:data:`NUMBER_COUNTS` says how many numbers each multi-number flag takes
(:mod:`dmgplan_cli.multivalue`); :func:`numbers` gives a command's table from its flags.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

TRAY_PANEL = "Tray"
COM_PANEL = "Centre of mass and load"
DMG_PANEL = "DMG (built, cached or given)"
OBJECTS_PANEL = "Objects on the tray"
OUTPUT_PANEL = "Output"

NUMBER_COUNTS = {"--com": 3, "--com-mm": 3, "--start": 2, "--object-box": 6,
                 "--sensor-frame": 4, "--sensor-offset": 4}
"""Multi-number flags shared by several commands -> how many numbers each takes at most."""


def numbers(*flags: str, **extra: int) -> dict[str, int]:
    """The :func:`dmgplan_cli.multivalue.numbers_command` table of ``flags`` (shared) plus ``extra``
    (``{"--size": 3}`` written ``size=3``; underscores become dashes)."""
    table = {f: NUMBER_COUNTS[f] for f in flags}
    table.update({f"--{k.replace('_', '-')}": v for k, v in extra.items()})
    return table


# ------------------------------------------------------------------------------------------ tray
TRAY_HELP = ("Tray config (YAML), bundled tray name (paper_tray, paper_tray_tall, pybullet_tray, l_plate) or a "
             "mesh file (STL, OBJ, PLY, OFF); default the paper tray.")

TrayArg = Annotated[str | None, typer.Argument(metavar="[TRAY]", help=TRAY_HELP + " The same as --tray.",
                                               show_default=False)]
"""The positional tray of ``build``, ``balance``, ``gait`` and ``place``."""


def tray(help_: str = TRAY_HELP):
    """``--tray T`` (every command that takes a tray)."""
    return Annotated[str | None, typer.Option("--tray", "-t", metavar="TRAY", help=help_, rich_help_panel=TRAY_PANEL)]


Tray = tray()
Units = Annotated[str | None, typer.Option(
    "--units", "-u", help="Unit of the tray mesh's coordinates: mm, m, cm or in (overrides the config's).",
    rich_help_panel=TRAY_PANEL)]
Scale = Annotated[float | None, typer.Option(
    "--scale", help="Extra scale factor of the tray mesh, applied after its unit (e.g. a URDF's 0.5).",
    rich_help_panel=TRAY_PANEL)]
Gripper = Annotated[str | None, typer.Option(
    "--gripper", "-g", help="Gripper YAML or bundled name (default: the config's, else yumi).", rich_help_panel=TRAY_PANEL)]

# ------------------------------------------------------------------------------------------ COM and load
Com = Annotated[str | None, typer.Option(
    "--com", metavar="X Y [Z]", help="COM of tray + objects (m, tray frame); Z defaults to the tray's mid-plane.",
    rich_help_panel=COM_PANEL)]
ComMm = Annotated[str | None, typer.Option("--com-mm", metavar="X Y [Z]", help="The same in millimetres.",
                                           rich_help_panel=COM_PANEL)]


def mass(help_: str = "Objects' mass (kg) added to the tray's own (default: the objects' masses, else 0)."):
    """``--mass KG``."""
    return Annotated[float | None, typer.Option("--mass", metavar="KG", help=help_, rich_help_panel=COM_PANEL)]


Mass = mass()
Start = Annotated[str | None, typer.Option(
    "--start", metavar="N1 N2", help="Start node ids of gripper 1 and 2 (default: the tray's start grasps).",
    rich_help_panel=COM_PANEL)]
Mode = Annotated[str, typer.Option(
    "--mode", help="Balance weights preset: torque (alpha=0, beta=100), force (alpha=10, beta=0) or both.",
    rich_help_panel=COM_PANEL)]
TorqueTolerance = Annotated[float | None, typer.Option(
    "--torque-tolerance", metavar="NM", help="Least sliding to a pair with torque error <= T (N m) instead of the optimum.",
    rich_help_panel=COM_PANEL)]
ForceTolerance = Annotated[float | None, typer.Option(
    "--force-tolerance", metavar="N", help="With --torque-tolerance or alone: force error <= F (N).",
    rich_help_panel=COM_PANEL)]

# ------------------------------------------------------------------------------------------ DMG
DmgFile = Annotated[Path | None, typer.Option("--dmg", help="Use this DMG JSON instead of building (or the cache).",
                                              rich_help_panel=DMG_PANEL)]
Step = Annotated[str | None, typer.Option(
    "--step", metavar="MM",
    help="DMG step when building: mm, or with a unit (5mm, 0.005m); default the tray's, else 5 mm.",
    rich_help_panel=DMG_PANEL)]
AngleStep = Annotated[str | None, typer.Option(
    "--angle-step", metavar="DEG",
    help="DMG angle step when building: degrees, or with a unit (5deg, 0.087rad); must divide 360; default 5 deg.",
    rich_help_panel=DMG_PANEL)]
NoCache = Annotated[bool, typer.Option("--no-cache", help="Do not read or write the DMG cache.", rich_help_panel=DMG_PANEL)]

# ------------------------------------------------------------------------------------------ objects
Objects = Annotated[list[Path], typer.Option(
    "--object", help="Object YAML on the tray (obstacle + mass); repeatable.", rich_help_panel=OBJECTS_PANEL)]
ObjectBox = Annotated[list[str], typer.Option(
    "--object-box", metavar="CX CY CZ SX SY SZ",
    help="A box on the tray: centre and full size, m, tray frame; repeatable (box1, box2, ...).",
    rich_help_panel=OBJECTS_PANEL)]
ObjectMass = Annotated[list[float], typer.Option(
    "--object-mass", metavar="KG", help="Mass (kg) of each --object-box, in order (a box without one is 0 kg).",
    rich_help_panel=OBJECTS_PANEL)]
PenaltyFactor = Annotated[float, typer.Option(
    "--penalty-factor", help="Cost multiplier (>= 1) of an edge whose slide hits an obstacle.", rich_help_panel=OBJECTS_PANEL)]
Block = Annotated[bool, typer.Option(
    "--block", help="Block edges whose slide hits an obstacle instead of penalising them.", rich_help_panel=OBJECTS_PANEL)]

# ------------------------------------------------------------------------------------------ sensors (logs, bags)
SENSORS_PANEL = "Sensors (ROS bags)"
Topics = Annotated[tuple[str, str] | None, typer.Option(
    "--topics", metavar="T1 T2", help="Bag: WrenchStamped topics of gripper 1 and 2 (default: the bag's two).",
    rich_help_panel=SENSORS_PANEL)]
SensorFrame = Annotated[list[str], typer.Option(
    "--sensor-frame", metavar="ARM R P Y",
    help="Bag: the sensor frame of an arm in the tray frame, roll pitch yaw in degrees; repeatable.",
    rich_help_panel=SENSORS_PANEL)]
SensorOffset = Annotated[list[str], typer.Option(
    "--sensor-offset", metavar="ARM X Y Z",
    help="Bag: sensor origin minus grasp point of an arm (tray frame, m); repeatable.", rich_help_panel=SENSORS_PANEL)]

# ------------------------------------------------------------------------------------------ output
Seed = Annotated[int | None, typer.Option("--seed", help="Random seed; the same seed gives the same output.")]


def out(what: str = "the JSON", default: str = "stdout"):
    """``--out/-o FILE``: a regular file is written atomically, a link's target, a pipe or a terminal
    through; ``-`` is stdout."""
    return Annotated[Path | None, typer.Option(
        "--out", "-o", metavar="FILE",
        help=f"Write {what} here ('-': stdout; default {default}). A pipe, terminal or link target is written through.",
        rich_help_panel=OUTPUT_PANEL)]


Out = out()


def fmt(help_: str):
    """``--format/-f``."""
    return Annotated[str | None, typer.Option("--format", "-f", help=help_, rich_help_panel=OUTPUT_PANEL)]


Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="No summary on stderr; warnings and errors only.",
                                     rich_help_panel=OUTPUT_PANEL)]
