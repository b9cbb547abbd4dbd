"""``dmgplan simulate``: a synthetic force-torque log (CSV or ROS bag) that follows the wrench model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from dmgplan.errors import InputError
from dmgplan.estimation.ftlog import format_log

from .. import options as opt
from .. import params as P
from ..common import emit_text, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers


def _slides(specs: list[str], n_samples: int):
    from dmgplan.estimation.simulate import evenly_spaced_slides

    moves = []
    for s in specs:
        g, x, y, z = parse_numbers(s, "--slide", (4,), "GRIPPER X Y Z (gripper 1 or 2, target in m)")
        if g not in (1.0, 2.0):
            raise InputError(f"--slide: gripper must be 1 or 2, got {g:g}")
        moves.append((int(g), (x, y, z)))
    return evenly_spaced_slides(moves, n_samples) if moves else []


def _check_format(fmt: str, out: Path | None, sensor_options: bool) -> None:
    """``--format`` is csv or a bag kind; a bag needs ``--out`` (a .bag file for bag1); sensor options need a bag."""
    from dmgplan.estimation.bags import FORMATS

    if fmt != "csv" and fmt not in FORMATS:
        raise InputError(f"--format must be csv, {', '.join(FORMATS)}; got {fmt!r}")
    if fmt != "csv" and (out is None or str(out) == "-"):
        raise InputError(f"--format {fmt} writes a bag {'file' if fmt == 'bag1' else 'folder'}: give --out")
    if fmt == "csv" and sensor_options:
        raise InputError("--sensor-frame, --sensor-offset and --topics are for bags (--format bag1, bag2 or mcap); "
                         "a CSV log holds tray-frame wrenches about the grasp points")
    if fmt == "bag1" and out is not None and out.suffix != ".bag":
        raise InputError(f"--out {out}: a ROS 1 bag is a file ending in .bag")


def register(app: typer.Typer) -> None:
    """Add the ``simulate`` command to ``app``."""

    @app.command("simulate", cls=numbers_command(P.numbers("--com", "--sensor-frame", "--sensor-offset", slide=4)))
    @handle_errors
    def simulate(
        com: P.Com = None,
        mass: P.mass("Mass of the objects on the tray (kg), added to the tray's own (default 0).") = None,
        samples: int = typer.Option(200, "--samples", "-n", help="Number of samples."),
        rate: float = typer.Option(100.0, "--rate", help="Sampling rate (Hz)."),
        noise_force: float = typer.Option(0.0, "--noise-force", help="Std of the Gaussian noise per force component (N)."),
        noise_torque: float = typer.Option(0.0, "--noise-torque", help="Std of the noise per torque component (N m)."),
        bias1: tuple[float, float, float, float, float, float] | None = typer.Option(
            None, "--bias1", metavar="FX FY FZ TX TY TZ", help="Constant bias of sensor 1 (N, N m)."),
        bias2: tuple[float, float, float, float, float, float] | None = typer.Option(
            None, "--bias2", metavar="FX FY FZ TX TY TZ", help="Constant bias of sensor 2 (N, N m)."),
        p1: tuple[float, float, float] | None = typer.Option(None, "--p1", metavar="X Y Z", help="Grasp of gripper 1 (m); default the tray's start."),
        p2: tuple[float, float, float] | None = typer.Option(None, "--p2", metavar="X Y Z", help="Grasp of gripper 2 (m); default the tray's start."),
        slide: list[str] = typer.Option(
            [], "--slide", metavar="G X Y Z",
            help="Gripper G slides to (X, Y, Z) m during the log; repeatable (slides one after another)."),
        seed: P.Seed = None,
        tray: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        fmt: P.fmt("csv, or a ROS bag: bag1 (ROS 1 .bag), bag2 (ROS 2, sqlite3), mcap (ROS 2); default csv.") = None,
        topics: P.Topics = None,
        sensor_frame: P.SensorFrame = [],  # noqa: B006 - typer's declaration, never mutated
        sensor_offset: P.SensorOffset = [],  # noqa: B006
        out: P.out("the CSV (a bag: its file or folder, required)") = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Write a synthetic force-torque log (CSV) for a COM and mass at given grasps.

        Forces and torques are the wrench the tray exerts on each gripper (docs/estimation.md), from the wrench model
        (WB eq. 1-9), plus Gaussian noise and an optional constant bias.

        Example: dmgplan simulate --com 0.04 -0.03 --mass 0.3 --samples 200 --noise-force 0.05 --noise-torque 0.005 --seed 1 --out log.csv
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.estimation.bags import FORMATS
        from dmgplan.estimation.simulate import SensorModel, TrayMotion, simulate_tray_log

        fmt = fmt or "csv"
        _check_format(fmt, out, bool(sensor_frame or sensor_offset or topics))
        if com is None:
            raise InputError("give the COM: --com X Y [Z] (m, tray frame)")
        xyz = parse_numbers(com, "--com", (2, 3), "X Y [Z] (m)")
        mass = opt.mass_kg(mass) or 0.0
        t = opt.load_tray(tray, units, scale, quiet)
        bias = None
        if bias1 is not None or bias2 is not None:
            bias = np.array([bias1 or (0.0,) * 6, bias2 or (0.0,) * 6])
        log = simulate_tray_log(
            t, xyz, mass, samples, p1=p1, p2=p2, sensor=SensorModel(rate, noise_force, noise_torque, bias),
            motion=TrayMotion(slides=_slides(slide, samples)), seed=seed,
        )
        truth = np.array(xyz if len(xyz) == 3 else (*xyz, t.mid_plane_z))
        comments = [
            f"dmgplan simulate: tray {t.name}; com {truth.tolist()} m; objects' mass {mass} kg "
            f"(total {t.config.mass + mass:.6g} kg); seed {seed}",
            f"noise: force {noise_force} N, torque {noise_torque} N m; rate {rate} Hz; "
            "wrench = the tray on each gripper, tray frame",
            *([f"assumed: {'; '.join(t.config.assumed)}"] if t.config.assumed else []),
        ]
        if fmt == "csv":
            emit_text(format_log(log, comments), out)
        else:
            from dmgplan.estimation.bags import DEFAULT_TOPICS, require_rosbags, write_bag

            from .estimate import sensor_offsets, sensor_rotations

            require_rosbags()
            write_bag(out, log, FORMATS[fmt], topics=topics or DEFAULT_TOPICS, rotations=sensor_rotations(sensor_frame),
                      offsets=sensor_offsets(sensor_offset))
        if not quiet:
            dest = f" -> {out}" if out is not None and str(out) != "-" else ""
            err(f"dmgplan: simulated {len(log)} samples, COM {np.round(truth * 1000, 1).tolist()} mm, "
                f"total mass {t.config.mass + mass:.4g} kg{dest}")
