"""``dmgplan joints PLAN``: joint trajectories of both arms of a robot (the bundled YuMi or a URDF)."""

from __future__ import annotations

from pathlib import Path

import typer

from dmgplan.errors import InputError

from .. import params as P
from ..common import emit_json, emit_text, err, handle_errors, later, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers

SUFFIX_FORMAT = {".json": "json", ".csv": "csv", ".mcap": "mcap"}
FORMATS = ("json", "csv", "bag2", "mcap")


def _format(fmt: str | None, out: Path | None) -> str:
    """--format, else from --out's suffix (a name without suffix: bag2), else json."""
    if fmt is None:
        if out is None or str(out) == "-":
            return "json"
        return SUFFIX_FORMAT.get(out.suffix.lower(), "bag2" if not out.suffix else "json")
    if fmt.lower() not in FORMATS:
        raise InputError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    return fmt.lower()


def _arms(values: tuple[str, str] | None) -> tuple[str, str] | None:
    """``("1=right", "2=left")`` -> ``("right", "left")``; None stays None (the tray config's, else 1=right 2=left)."""
    if values is None:
        return None
    got: dict[str, str] = {}
    for v in values:
        k, _, arm = v.partition("=")
        if k not in ("1", "2") or arm not in ("right", "left"):
            raise InputError(f"--arms expects 1=ARM 2=ARM with ARM right or left, got {' '.join(values)!r}")
        got[k] = arm
    if set(got) != {"1", "2"} or got["1"] == got["2"]:
        raise InputError(f"--arms gives each gripper its own arm (1=right 2=left or 1=left 2=right), got {' '.join(values)!r}")
    return (got["1"], got["2"])


def _summary(res, fmt: str, out: Path | None) -> str:
    s = res.stats
    dest = f" -> {out}" if out is not None and str(out) != "-" else ""
    m = s["joint_margin"]
    return (f"dmgplan: {res.robot.name}: {len(res)} samples, {res.t[-1]:.2f} s; FK error {s['position_error_m'] * 1e3:.4f} mm, "
            f"{s['angle_error_rad'] * 57.29577951308232:.4f} deg; joint-limit margin {m['value']:.3f} ({m['joint']}); "
            f"peak joint speed {100 * s['peak_speed_ratio']:.1f} % of its limit; IK {s['ik_time_s']:.2f} s "
            f"({1e3 * s['ik_per_sample_time_s']:.2f} ms per sample) ({fmt}){dest}")


def _assumed(doc: dict, robot, urdf, tray_pose, arms, tcps) -> list[str]:
    """The defaults this run assumed (robot, tray pose, arms, grasp frames), one sentence each."""
    said = []
    if robot is None and urdf is None:
        said.append("robot: yumi (bundled; none given)")
    p = doc["tray_pose"]
    from_config = p.get("source") == "tray config"  # the config's robot block: said by placement_note, not assumed
    if tray_pose is None and not from_config:
        pos, quat = ([round(v, 4) for v in p[k]] for k in ("position", "quaternion"))
        said.append(f"tray pose: position {pos} m, quaternion {quat} (x y z w) in the robot base frame (none given)")
    if urdf is None and arms is None and not (from_config and p.get("arms")):
        said.append("arms: gripper 1 on the right arm, gripper 2 on the left (none given)")
    frame = "the bundled gripper's" if urdf is None else "the end-effector frame"
    missing = [str(k) for k, tcp in enumerate(tcps, start=1) if tcp is None]
    if missing:
        said.append(f"grasp frame of gripper {' and '.join(missing)}: {frame} (none given)")
    return said


def register(app: typer.Typer) -> None:
    """Add the ``joints`` command to ``app``."""

    @app.command("joints", cls=numbers_command({"--tray-pose": 7, "--tcp1": 6, "--tcp2": 6}))
    @handle_errors
    def joints(
        plan_file: Path = typer.Argument(..., metavar="PLAN", help="A plan JSON (dmgplan balance)."),
        robot: str | None = typer.Option(None, "--robot", help="A bundled robot: yumi (the default without --urdf)."),
        urdf: Path | None = typer.Option(None, "--urdf", help="A URDF file with two arms (needs --ee1 and --ee2)."),
        ee1: str | None = typer.Option(None, "--ee1", help="End-effector frame of gripper 1 (yumi: yumi_link_7_r)."),
        ee2: str | None = typer.Option(None, "--ee2", help="End-effector frame of gripper 2 (yumi: yumi_link_7_l)."),
        tray_pose: str | None = typer.Option(
            None, "--tray-pose", metavar="X Y Z QX QY QZ QW",
            help="The tray in the robot base frame (m, unit quaternion scalar last); yumi default: the tray config's robot "
                 "placement, else 0.4 0 0.1 0 0 0.7071 0.7071."),
        tcp1: str | None = typer.Option(None, "--tcp1", metavar="X Y Z R P Y",
                                        help="Gripper 1's grasp frame in its end-effector frame (m, rad, URDF angles)."),
        tcp2: str | None = typer.Option(None, "--tcp2", metavar="X Y Z R P Y", help="The same for gripper 2."),
        arms: tuple[str, str] | None = typer.Option(None, "--arms", metavar="1=ARM 2=ARM",
                                                    help="yumi: the arm of each gripper (default the tray config's, else 1=right 2=left)."),
        accel: float = typer.Option(2.0, "--accel", help="Joint acceleration limit (rad/s^2) of every joint."),
        out: Path | None = typer.Option(None, "--out", "-o", help="File to write (default stdout; bags need --out)."),
        fmt: str | None = typer.Option(None, "--format", "-f", help="json, csv, bag2 or mcap (default from --out's suffix)."),
        quiet: P.Quiet = False,
    ) -> None:
        """Joint trajectories of both arms of a robot (the bundled YuMi or a URDF) for a plan: IK of every gripper pose, one arm at a time.

        The plan's poses are re-sampled at 1 mm / 1 deg and solved by damped least squares (pinocchio), warm-started
        along the path, within the URDF's joint limits; the timing keeps the plan's and slows it down where a joint
        would exceed its velocity limit or --accel. Every sample's forward kinematics reproduces the plan's pose within
        0.5 mm and 0.5 deg, or nothing is written (exit 1).

        Example: dmgplan joints plan.json --out joints.json

        Example: dmgplan joints plan.json --tray-pose 0.4 0 0.1 0 0 0.7071 0.7071 --format bag2 --out joints_bag
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.core.jsonio import read_json
        from dmgplan.io.documents import plan_view
        from dmgplan.robot.formats import joints_csv, write_joints_bag
        from dmgplan.robot.joints import JointsOptions, RobotSpec, plan_joints, tool_from_text

        fmt = _format(fmt, out)
        if fmt in ("bag2", "mcap") and (out is None or str(out) == "-"):
            raise InputError(f"a {fmt} bag is a folder: give --out FOLDER")
        if urdf is not None and robot is not None:
            raise InputError("give either --robot or --urdf, not both")
        if urdf is not None and (ee1 is None or ee2 is None):
            raise InputError("--urdf needs both end-effector frames: --ee1 FRAME --ee2 FRAME")
        if urdf is not None and arms is not None:
            raise InputError("--arms names YuMi's arms; with --urdf the grippers go with --ee1 and --ee2")
        if accel <= 0:
            raise InputError(f"--accel must be > 0 rad/s^2, got {accel}")
        raw = read_json(plan_file)
        plan = plan_view(raw, str(plan_file))
        pose = parse_numbers(tray_pose, "--tray-pose", (7,), "X Y Z QX QY QZ QW (m, unit quaternion scalar last)")
        tools = tuple(tool_from_text(parse_numbers(t, f"--tcp{k}", (6,), "X Y Z R P Y (m, rad)"))
                      for k, t in ((1, tcp1), (2, tcp2)))
        ee = (ee1, ee2) if ee1 is not None and ee2 is not None else None
        spec = RobotSpec(robot=None if urdf is not None else (robot or "yumi"), urdf=str(urdf) if urdf else None,
                         ee=ee, tools=tools, arms=_arms(arms))
        res = plan_joints(plan, spec, JointsOptions(tray_pose=pose, accel_limit=accel), source=str(plan_file))
        doc = res.to_dict()
        said = _assumed(doc, robot, urdf, tray_pose, arms, (tcp1, tcp2))
        if said:
            doc["assumed"] = said
            if not quiet:
                later("dmgplan: joints: assumed " + "; ".join(said))
        tray_said = ((raw.get("tray") or {}) if isinstance(raw, dict) else {}).get("assumed")
        if tray_said:
            doc["plan"]["assumed"] = list(tray_said)  # what the plan's tray rests on (said when it was planned)
        if fmt == "json":
            emit_json(doc, out, indent=None if out is None else 1)
        elif fmt == "csv":
            emit_text(joints_csv(doc), out)
        else:
            write_joints_bag(out, doc, "mcap" if fmt == "mcap" else "sqlite3")
        if not quiet:
            note = res.placement_note()
            if note:
                err(f"dmgplan: assumed {note}")
            err(_summary(res, fmt, out))
