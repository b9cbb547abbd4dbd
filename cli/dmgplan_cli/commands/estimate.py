"""``dmgplan estimate LOG``: the COM from a force-torque log (Kalman filter, WB eq. 12-14)."""

from __future__ import annotations

import io
import math
import sys
import tempfile
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from dmgplan.core.jsonio import atomic_write
from dmgplan.errors import InputError

from .. import options as opt
from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers

VIZ_HINT = "pip install dmgplan[viz]"
PANEL_FILTER = "Kalman filter"


def _stdin_log(log: Path) -> Path:
    """``-``: the CSV log read from stdin, kept in a temporary file for the reader; else ``log``."""
    if str(log) != "-":
        return log
    import atexit
    import os

    fd, name = tempfile.mkstemp(prefix="dmgplan-stdin-", suffix=".csv")  # private, removed at exit
    atexit.register(lambda: os.path.exists(name) and os.unlink(name))
    with os.fdopen(fd, "wb") as fh:
        fh.write(sys.stdin.buffer.read() if hasattr(sys.stdin, "buffer") else sys.stdin.read().encode())
    return Path(name)


def sensor_rotations(specs: list[str]) -> dict[int, np.ndarray]:
    """``ARM ROLL PITCH YAW`` (degrees, extrinsic x-y-z as in a tray config's pose) -> {arm: R}."""
    from scipy.spatial.transform import Rotation

    out: dict[int, np.ndarray] = {}
    for s in specs:
        arm, *rpy = parse_numbers(s, "--sensor-frame", (4,), "ARM ROLL PITCH YAW (arm 1 or 2, degrees)")
        if arm not in (1.0, 2.0):
            raise InputError(f"--sensor-frame: arm must be 1 or 2, got {arm:g}")
        if int(arm) in out:
            raise InputError(f"--sensor-frame: arm {int(arm)} given twice")
        out[int(arm)] = Rotation.from_euler("xyz", rpy, degrees=True).as_matrix()
    return out


def sensor_offsets(specs: list[str]) -> dict[int, np.ndarray]:
    """``ARM X Y Z`` (sensor origin minus grasp point, tray frame, m) -> {arm: (3,)}."""
    out: dict[int, np.ndarray] = {}
    for s in specs:
        arm, *xyz = parse_numbers(s, "--sensor-offset", (4,), "ARM X Y Z (arm 1 or 2, metres)")
        if arm not in (1.0, 2.0):
            raise InputError(f"--sensor-offset: arm must be 1 or 2, got {arm:g}")
        if int(arm) in out:
            raise InputError(f"--sensor-offset: arm {int(arm)} given twice")
        out[int(arm)] = np.array(xyz)
    return out


def reading_options(tray, topics, max_skew: float, time_range: str | None, sensor_frame: list[str], sensor_offset: list[str],
                    start: str | None, dmg_file: Path | None):
    """The :class:`dmgplan.estimation.readings.ReadingOptions` of the shared options."""
    from dmgplan.estimation.readings import ReadingOptions

    if not (math.isfinite(max_skew) and max_skew >= 0):
        raise InputError(f"--max-skew must be a number of seconds >= 0, got {max_skew:g}")
    time_range = parse_numbers(time_range, "--time-range", (2,), "T0 T1 (s)")
    if time_range is not None and not time_range[0] <= time_range[1]:
        raise InputError(f"--time-range: expected T0 <= T1 (s), got {time_range[0]:g} {time_range[1]:g}")
    opts = {"topics": topics, "max_skew": max_skew, "time_range": time_range,
            "rotations": sensor_rotations(sensor_frame) or None, "offsets": sensor_offsets(sensor_offset) or None}
    if dmg_file is not None and start is None:
        raise InputError("--dmg gives the DMG of --start N1 N2; give --start too (or leave --dmg out)")
    if start is not None:
        from dmgplan.dmg.cache import load_or_build
        from dmgplan.dmg.graph import DMG

        opts["start"] = opt.node_ids(start)
        opts["dmg"] = DMG.load(dmg_file) if dmg_file is not None else load_or_build(tray)[0]
    return ReadingOptions(**opts)


def _observation_noise(text: str):
    if text.strip().lower() == "auto":
        return "auto"
    try:
        r = float(text)
    except ValueError:
        raise InputError(f"--observation-noise expects a number ((N m)^2) or 'auto', got {text!r}") from None
    if not (math.isfinite(r) and r > 0):
        raise InputError(f"--observation-noise must be > 0, got {text!r}")
    return r


def _require_matplotlib():
    try:
        import matplotlib
    except ImportError:
        raise InputError(f"--plot needs matplotlib, which is not installed: {VIZ_HINT}") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_convergence(est, path: Path, plt, truth=None) -> None:
    """Figure of the estimate of x, y, z (mm) against time with its 2-sigma band, the prior, the true COM
    when known (``truth``, m), and the innovations; PNG, SVG or PDF from ``path``'s suffix."""
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    t = est.t
    for i, (ax, name) in enumerate(zip(axes[:3], "xyz")):
        m, s = est.history[:, i] * 1e3, est.history_std[:, i] * 1e3
        lo, hi = np.percentile(m, [1, 99])
        pad = max(hi - lo, 1.0)
        ylim = (lo - pad, hi + pad)
        # the band is drawn where it is informative: clipped to the panel, so early wide sigmas do not fill it
        ax.fill_between(t, np.maximum(m - 2 * s, ylim[0]), np.minimum(m + 2 * s, ylim[1]), alpha=0.2, lw=0,
                        label="2 sigma (clipped)")
        ax.plot(t, m, lw=1.2, label="estimate")
        ax.axhline(est.prior_mean[i] * 1e3, ls=":", c="gray", lw=0.8, label="prior")
        if truth is not None and i < len(truth):
            ax.axhline(truth[i] * 1e3, ls="--", c="k", lw=0.9, label="true COM")
        ax.set_ylabel(f"{name} (mm)")
        ax.set_ylim(*ylim)
    axes[0].legend(loc="upper right", fontsize=8, ncol=4)
    axes[0].set_title(f"COM estimate from {Path(est.source).name}: rank {est.rank}")
    ax = axes[3]
    ax.plot(t, est.mahalanobis, lw=0.8, label="innovation (sigmas)")
    rej = ~est.accepted
    if rej.any():
        ax.plot(t[rej], est.mahalanobis[rej], "rx", label="rejected")
    ax.set_ylabel("|innovation| (sigma)")
    ax.set_xlabel("t (s)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fmt = {".svg": "svg", ".pdf": "pdf"}.get(Path(path).suffix.lower(), "png")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt != "png" else None)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def _source_line(src: dict | None) -> str:
    if src is None:
        return ""
    m, u, sk = src["messages"], src["unpaired"], src["skew_s"]
    return (f"dmgplan: {src['storage']} bag: {src['topics']['gripper1']} ({m['gripper1']} messages, "
            f"{u['gripper1']} unpaired) + {src['topics']['gripper2']} ({m['gripper2']}, {u['gripper2']} unpaired) "
            f"-> {src['pairs']} pairs, skew {sk['mean'] * 1e3:.3f} ms mean, {sk['max_abs'] * 1e3:.3f} ms max")


def _summary(est) -> str:
    p = np.round(est.p_com * 1e3, 1).tolist()
    ax = np.round(est.ellipse_axes * 1e3, 2).tolist()
    unobs = "" if est.unobservable_direction is None else (
        f"; unobservable direction {np.round(est.unobservable_direction, 3).tolist()} kept from the prior")
    rej = f"; {len(est.rejected)} sample(s) rejected by the gate" if len(est.rejected) else ""
    if est.load_change is not None:
        rej += f"; the load moved: samples from t = {est.load_change['t_s']:.3f} s used"
    objects = "" if est.mass_objects is None else f" (objects {est.mass_objects:.3f} kg)"
    return (f"dmgplan: COM {p} mm, 2-sigma semi-axes {ax} mm, total mass {est.mass_total:.3f} kg{objects}, "
            f"{len(est.t)} samples{unobs}{rej}")


def register(app: typer.Typer) -> None:
    """Add the ``estimate`` command to ``app``."""

    @app.command("estimate", cls=numbers_command(P.numbers("--sensor-frame", "--sensor-offset", "--start", time_range=2, truth=3)))
    @handle_errors
    def estimate(
        log: Annotated[Path, typer.Argument(
            help="Force-torque log: CSV (columns t, f1x..tau2z, p1x..p2z [, nx, ny, nz]), ROS 1 .bag file or ROS 2 bag "
                 "folder (sqlite3 or mcap; the ros extra); '-': a CSV on stdin.")],
        tray: P.Tray = None,
        units: P.Units = None,
        scale: P.Scale = None,
        prior: Annotated[tuple[float, float, float] | None, typer.Option(
            "--prior", metavar="X Y Z", help="Prior COM (m); default the tray's own COM.", rich_help_panel=PANEL_FILTER)] = None,
        prior_std: Annotated[float, typer.Option("--prior-std", help="Prior std of each coordinate (m).",
                                                 rich_help_panel=PANEL_FILTER)] = 0.1,
        noise: Annotated[str, typer.Option(
            "--noise", help="Noise preset: calibrated (R from the residuals, Q = 0 for a static load, load-change "
                            "test) or paper (R = 0.1 I, Q = 0.01 I as in the paper).",
            rich_help_panel=PANEL_FILTER)] = "calibrated",
        process_noise: Annotated[float | None, typer.Option(
            "--process-noise", help="Q, times I (m^2/s), instead of the preset's; 0 for a constant COM.",
            rich_help_panel=PANEL_FILTER)] = None,
        observation_noise: Annotated[str | None, typer.Option(
            "--observation-noise", help="R, times I ((N m)^2 per sample), or 'auto' (from the residuals), instead "
                                        "of the preset's.", rich_help_panel=PANEL_FILTER)] = None,
        gate: Annotated[float | None, typer.Option(
            "--gate", help="Reject samples whose innovation exceeds this many sigmas (off by default).",
            rich_help_panel=PANEL_FILTER)] = None,
        max_tilt: Annotated[float, typer.Option(
            "--max-tilt", metavar="DEG", help="Largest angle (deg) between f1 + f2 and the tray normal.",
            rich_help_panel=PANEL_FILTER)] = 60.0,
        sensor_frame: P.SensorFrame = [],  # noqa: B006 - typer's declaration, never mutated
        sensor_offset: P.SensorOffset = [],  # noqa: B006
        topics: P.Topics = None,
        max_skew: Annotated[float, typer.Option("--max-skew", help="Bag: largest header stamp difference of a pair (s).",
                                                rich_help_panel=P.SENSORS_PANEL)] = 0.005,
        time_range: Annotated[str | None, typer.Option(
            "--time-range", metavar="T0 T1", help="Use the samples with T0 <= t <= T1 (s; a bag's header stamps).",
            rich_help_panel=PANEL_FILTER)] = None,
        start: Annotated[str | None, typer.Option(
            "--start", metavar="N1 N2", help="Bag: grasp node ids of gripper 1 and 2 (default: the tray's start grasps).",
            rich_help_panel=P.SENSORS_PANEL)] = None,
        dmg_file: Annotated[Path | None, typer.Option(
            "--dmg", help="With --start: the DMG JSON of the node ids (default: built/cached).",
            rich_help_panel=P.SENSORS_PANEL)] = None,
        out: P.Out = None,
        plot: Annotated[Path | None, typer.Option("--plot", help="Convergence plot (PNG, SVG or PDF); needs the viz extra.",
                                                  rich_help_panel=P.OUTPUT_PANEL)] = None,
        samples: Annotated[bool, typer.Option(
            "--series", help="Include the per-sample series (time, estimate, innovation, ...) in the JSON.",
            rich_help_panel=P.OUTPUT_PANEL)] = False,
        summary_only: Annotated[bool, typer.Option(
            "--summary", hidden=True, help="Leave the per-sample series out of the JSON (the default).")] = False,
        truth: Annotated[str | None, typer.Option(
            "--truth", metavar="X Y Z", help="The true COM when known (m): drawn on --plot as a line.",
            rich_help_panel=P.OUTPUT_PANEL)] = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Estimate the centre of mass of tray + objects from a force-torque log (JSON on stdout).

        Kalman filter of WB eq. 12-14: state p_com, z = (tau1 + tau2)/2 - S(f_com)(r1' p2 + r2' p1), C = -S(f_com).
        The component along f_com is not observable and is kept from the prior. See docs/estimation.md.
        The JSON holds the estimate, its covariance and the 2-sigma ellipse; --series adds the per-sample series.

        Example: dmgplan estimate log.csv --out estimate.json

        Example: dmgplan estimate log.csv --series --plot estimate.png --out estimate.json
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        plt = _require_matplotlib() if plot is not None else None
        if plot is not None and not (plot.parent if str(plot.parent) else Path(".")).is_dir():
            raise InputError(f"cannot write the plot {plot}: folder {plot.parent} does not exist")
        from dmgplan.estimation.readings import estimate_from_readings

        if not (math.isfinite(max_tilt) and 0 < max_tilt < 90):
            raise InputError(f"--max-tilt must be between 0 and 90 degrees, got {max_tilt}")
        t = opt.load_tray(tray, units, scale, quiet)
        true_com = parse_numbers(truth, "--truth", (2, 3), "X Y [Z] (m)") if truth is not None else None
        for flag, point in (("--prior", prior), ("--truth", true_com)):
            opt.check_com(t, point, flag)
        log = _stdin_log(log)
        reading = reading_options(t, topics, max_skew, time_range, sensor_frame, sensor_offset, start, dmg_file)
        from dmgplan.estimation.noise import noise_preset

        noises = noise_preset(noise).options()
        if process_noise is not None:
            noises["process_noise"] = process_noise
        if observation_noise is not None:
            noises["observation_noise"] = _observation_noise(observation_noise)
        est, source = estimate_from_readings(
            log, t, reading=reading, prior_mean=prior, prior_std=prior_std, gate=gate, max_tilt=math.radians(max_tilt),
            **noises,
        )
        doc = est.to_dict(samples=samples and not summary_only)
        if source is not None:
            doc["source"] = source
        if t.config.assumed:
            doc["assumed"] = list(t.config.assumed)  # what the tray's mass (objects = total - tray) rests on
        emit_json(doc, out)
        if plt is not None:
            plot_convergence(est, plot, plt, true_com)
        if not quiet:
            err("\n".join(x for x in (_source_line(source), _summary(est)) if x))
