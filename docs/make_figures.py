"""Regenerate docs/tutorial.md and every figure in docs/figures from real dmgplan runs.

Usage::

    python docs/make_figures.py            # full: 5 mm / 5 deg DMG, 20 random objects (docs/)
    python docs/make_figures.py --fast     # CI: 10 mm / 10 deg DMG, 5 objects
    python docs/make_figures.py --fast --out /tmp/tut   # write somewhere else
    python docs/make_figures.py --check    # a fresh full run must give docs/tutorial.md's numbers

The tutorial's text is ``docs/tutorial.template.md``; every ``{{name}}`` in it is replaced by what
this script computes: command lines and their real output (each command is run in a scratch folder
through the ``dmgplan`` CLI, in-process), tables and numbers. A placeholder without a value, or a
value without a placeholder, is an error, so neither the numbers nor the template can rot
unnoticed. Figures go to ``<out>/figures/*.png`` (150 dpi, deterministic bytes), the tutorial to
``<out>/tutorial.md``; ``docs/frames.md`` uses ``figures/gripper_frame.png``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TEMPLATE = HERE / "tutorial.template.md"
AUTHORS_DIR = ROOT / "tests" / "data" / "dmg_tray_13_20"

# section 2: one object on the tray (kg, m)
OBJECT_MASS = 0.3
OBJECT_POS = (0.06, 0.04, 0.03)
OBJECT_SIZE = (0.06, 0.06, 0.06)
# section 3: the d_min demonstration (grippers that start close together on the long edge)
DMIN_STARTS = ((-0.04, 0.085), (0.06, 0.085))
DMIN_COM = (0.02, 0.03)
DMIN_MASS = 0.3
HALVES = ("-0.136 -0.1 0.014 0.1", "0.014 -0.1 0.164 0.1")
# section 5: cases (object kg, x, y, z m) where a force-balancing plan may exceed the torque limit on the way
GAIT_CASES = [(0.326, -0.035, 0.014, 0.03), (0.244, -0.065, -0.039, 0.03), (0.214, -0.07, 0.031, 0.03),
              (0.218, -0.073, -0.055, 0.03), (0.21, -0.075, 0.045, 0.03), (0.226, -0.106, -0.052, 0.03)]
# section 6: a tray pose in the robot base frame
TRAY_POSE = "0.45 0.0 0.2 0 0 0.258819 0.965926"


# ---------------------------------------------------------------------------- running commands
@contextlib.contextmanager
def in_folder(path: Path):
    old = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


class Runner:
    """Runs ``dmgplan`` commands in a scratch folder and records them as console blocks."""

    def __init__(self, work: Path):
        from dmgplan_cli.main import app
        from typer.testing import CliRunner

        self.app, self.cli, self.work = app, CliRunner(), work

    def commands(self) -> set[str]:
        from dmgplan_cli.main import COMMANDS  # the commands are registered lazily: the table lists them all

        return set(COMMANDS)

    def run(self, line: str, expect: int = 0, stdout_lines: int | None = 0, show: bool = True) -> tuple[str, object]:
        """Run ``dmgplan <line>``; returns (markdown console block, click result).

        ``stdout_lines``: how many stdout lines to show (None: all, 0: none). Raises when the exit code
        is not ``expect``.
        """
        args = shlex.split(line)
        with in_folder(self.work):
            res = self.cli.invoke(self.app, args)
        if res.exit_code != expect:
            raise RuntimeError(f"dmgplan {line}: exit code {res.exit_code} (expected {expect})\n"
                               f"stdout: {res.stdout[-2000:]}\nstderr: {res.stderr[-2000:]}\n{res.exception!r}")
        out = []
        if stdout_lines is None:
            out += res.stdout.rstrip("\n").splitlines()
        elif stdout_lines:
            lines = res.stdout.rstrip("\n").splitlines()
            out += lines[:stdout_lines] + ([f"... ({len(lines) - stdout_lines} more lines)"] if len(lines) > stdout_lines else [])
        out += res.stderr.rstrip("\n").splitlines()
        text = "\n".join([f"$ dmgplan {line}"] + out)
        if res.exit_code:
            text += f"\n$ echo $?\n{res.exit_code}"
        return (f"```console\n{text}\n```" if show else ""), res


def python_block(code: str, env: dict) -> str:
    """Run a Python snippet (capturing what it prints) and return it with its output as markdown."""
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(code, "<tutorial>", "exec"), env)  # noqa: S102 - our own snippet
    return f"```python\n{code.strip()}\n```\n\n```text\n{buf.getvalue().rstrip()}\n```"


def table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    """A markdown table; ``|`` inside cells (as in ``|tau_e|``) is escaped."""
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    esc = [[c.replace("|", "\\|") for c in r] for r in [header] + rows]
    return "\n".join("| " + " | ".join(r) + " |" for r in [esc[0], sep] + esc[1:])


# ---------------------------------------------------------------------------- figures
def save(fig, path: Path, sizes: dict) -> str:
    from dmgplan import viz

    viz.save_png(fig, path)
    w, h = viz.png_size(path.read_bytes())
    sizes[path.name] = (w, h, path.stat().st_size)
    return f"figures/{path.name}"


def copy_figure(src: Path, figs: Path, name: str, sizes: dict) -> str:
    from dmgplan import viz

    dst = figs / name
    shutil.copyfile(src, dst)
    w, h = viz.png_size(dst.read_bytes())
    sizes[name] = (w, h, dst.stat().st_size)
    return f"figures/{name}"


def copy_animation(src: Path, figs: Path, name: str, sizes: dict) -> tuple[str, int]:
    """Copy a GIF into the figures folder; returns its page path and frame count."""
    from PIL import Image

    dst = figs / name
    shutil.copyfile(src, dst)
    with Image.open(dst) as im:
        sizes[name] = (im.size[0], im.size[1], dst.stat().st_size)
        return f"figures/{name}", im.n_frames


def dmg_pair_figure(dmgs, titles, tray):
    from dmgplan import viz

    fig, axes = viz.new_figure(6.0 * len(dmgs), 5.4, ncols=len(dmgs))
    with viz.style():
        for ax, d, t in zip(np.atleast_1d(axes), dmgs, titles):
            viz.draw_tray(ax, tray)
            viz.draw_dmg(ax, d)
            viz.top_view(ax, t)
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, frameon=False)
    return fig


def plan_pair_figure(plans, titles, tray, circles=None):
    from matplotlib.patches import Circle

    from dmgplan import viz

    fig, axes = viz.new_figure(6.5 * len(plans), 6.6, ncols=len(plans))
    with viz.style():
        for k, (ax, p, t) in enumerate(zip(np.atleast_1d(axes), plans, titles)):
            viz.draw_plan(ax, p, tray)
            if circles:
                c, r = circles[k]
                ax.add_patch(Circle(np.asarray(c[:2]) * 1e3, r * 1e3, fill=False, ls=":", lw=1.2, color="#d62728",
                                    label=f"d_min = {r * 1e3:.0f} mm around target 1", zorder=12))
                ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
            viz.top_view(ax, t)
    return fig


def profile_pair_figure(plans, titles):
    from dmgplan import viz

    fig, axes = viz.new_figure(6.0 * len(plans), 5.6, nrows=2, ncols=len(plans), sharex="col")
    axes = np.asarray(axes).reshape(2, len(plans))
    with viz.style():
        for k, (p, t) in enumerate(zip(plans, titles)):
            viz.draw_profile(axes[:, k], p)
            axes[0, k].set_title(t)
    return fig


def error_curves_figure(curves):
    """Fig. 4 in spirit: |tau_e| and |f_e| along each plan (true COM), per mode; mean in red."""
    from dmgplan import viz

    fig, axes = viz.new_figure(11.0, 6.4, nrows=2, ncols=2, sharex=True)
    s = np.linspace(0, 1, 101)
    with viz.style():
        for j, mode in enumerate(("force", "torque")):
            for i, (key, unit) in enumerate((("tau", "N m"), ("f", "N"))):
                ax = axes[i, j]
                ys = []
                for c in curves[mode]:
                    x = c["t"] / max(c["t"][-1], 1e-9)
                    y = np.interp(s, x, c[key])
                    ys.append(y)
                    ax.plot(s, y, color="#999999", lw=0.8, alpha=0.8)
                ax.plot(s, np.mean(ys, axis=0), color="#d62728", lw=2.0, label=f"mean of {len(ys)} runs")
                ax.plot([], [], color="#999999", lw=0.8, label="one run")
                ax.set_ylabel(f"|{key}_e| ({unit})")
                ax.set_ylim(bottom=0)
                ax.legend(loc="best")
                if i == 1:
                    ax.set_xlabel("fraction of the plan's duration")
            w = "alpha = 10, beta = 0" if mode == "force" else "alpha = 0, beta = 100"
            axes[0, j].set_title(f"{mode} balancing ({w}): errors with the true COM")
    return fig


def gripper_frame_figure(tray, theta_deg: float = 150.0):
    """The gripper frame convention: top view on the paper tray's left edge, and a side section."""
    from matplotlib.patches import Arc, FancyArrowPatch, Polygon, Rectangle

    from dmgplan import viz
    from dmgplan.geometry.frames import gripper_rotation

    theta = math.radians(theta_deg)
    c = np.array([-0.121, -0.005, 0.005])
    n = np.array([0.0, 0.0, 1.0])
    R = gripper_rotation(n, theta)
    width = 0.005
    fig, (ax, bx) = viz.new_figure(12.0, 6.4, ncols=2)
    with viz.style():
        viz.draw_tray(ax, tray)
        for k, poly in enumerate(viz.gripper_footprint(tray, c, n, theta, width)):
            ax.add_patch(Polygon(poly * 1e3, closed=True, fc="#1f77b4", alpha=0.12, ec="#1f77b4", lw=0.9,
                                 label="gripper boxes (yumi model)" if k == 0 else None))
        p = c[:2] * 1e3
        L = 28.0
        for vec, col, name in ((R[:, 0], "#d62728", "x (towards the palm)"), (R[:, 1], "#2ca02c", "y = z x x")):
            ax.add_patch(FancyArrowPatch(p, p + L * vec[:2], arrowstyle="-|>", mutation_scale=14, color=col, lw=2,
                                         zorder=8, label=name))
        ax.plot(*p, marker="o", ms=11, mfc="white", mec="#1f77b4", mew=1.8, zorder=9, ls="none",
                label="z = outward normal n (out of the page)")
        ax.plot(*p, marker=".", ms=5, color="#1f77b4", zorder=10, ls="none")
        ax.add_patch(FancyArrowPatch(p, p + (L, 0), arrowstyle="-|>", mutation_scale=12, color="#555555", lw=1.2,
                                     ls="--", zorder=7, label="t1 = tray +x (reference tangent)"))
        ax.add_patch(Arc(p, 30, 30, theta1=0, theta2=theta_deg, color="#555555", lw=1.2, zorder=7))
        mid = math.radians(theta_deg / 2)
        ax.annotate(f"theta = {theta_deg:g} deg", p + 17 * np.array([math.cos(mid), math.sin(mid)]),
                    xytext=(6, 6), textcoords="offset points", fontsize=9)
        viz.top_view(ax, "top view (top face, n = +z): x = cos(theta) t1 + sin(theta) (n x t1)")
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(-200, -40)
        ax.set_ylim(-70, 60)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
        # side section in the gripper's x-z plane
        # distance from the contact to the tray's left edge along the gripper's x axis
        edge = (tray.mesh.bounds[0][0] - c[0]) / R[0, 0] * 1e3
        bx.add_patch(Rectangle((-60, -width * 1e3), 60 + edge, width * 1e3, fc="#d9d9d9", ec="#404040", lw=1.0,
                               label=f"tray (5 mm plate); its edge is {edge:.1f} mm from the contact along x"))
        for name, bc, bs in tray.config.gripper.boxes_at(width):
            bx.add_patch(Rectangle(((bc[0] - bs[0] / 2) * 1e3, (bc[2] - bs[2] / 2) * 1e3), bs[0] * 1e3, bs[2] * 1e3,
                                   fc="#1f77b4", alpha=0.15, ec="#1f77b4", lw=0.9))
            below = bc[2] < 0 and name.startswith("finger")
            bx.annotate(name, (bc[0] * 1e3, (bc[2] + (-1 if below else 1) * bs[2] / 2) * 1e3),
                        xytext=(0, -3 if below else 3), textcoords="offset points", ha="center",
                        va="top" if below else "bottom", fontsize=8)
        for vec, col, name in (((1, 0), "#d62728", "x (towards the palm)"), ((0, 1), "#1f77b4", "z = n")):
            bx.add_patch(FancyArrowPatch((0, 0), (25 * vec[0], 25 * vec[1]), arrowstyle="-|>", mutation_scale=14,
                                         color=col, lw=2, zorder=8, label=name))
        bx.plot(0, 0, "o", color="black", ms=5, zorder=9, label="origin: finger 1's contact point")
        bx.plot(0, -width * 1e3, "o", mfc="white", mec="black", ms=5, zorder=9, label="finger 2's contact (width below)")
        bx.set_aspect("equal", adjustable="box")
        bx.set_xlabel("gripper x (mm)")
        bx.set_ylabel("gripper z (mm)")
        bx.set_title("side section in the gripper's x-z plane (y points into the page)")
        bx.set_xlim(-60, 135)
        bx.set_ylim(-45, 50)
        bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    return fig


# ---------------------------------------------------------------------------- numbers
def rim_stats(dmg, tray):
    """Distance of the grasp points from the plate's rim and whether each arc points out over the nearest edge."""
    from dmgplan.geometry.arcs import arc_contains

    (x0, y0, _), (x1, y1, _) = tray.mesh.bounds
    p = dmg.grasp_points
    d = np.stack([p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]], axis=1)
    nearest = d.argmin(axis=1)
    out_dirs = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]], float)[nearest]
    from dmgplan.geometry.frames import angle_of_direction

    th = angle_of_direction(dmg.normals, out_dirs)
    step = dmg.meta.get("resolution", {}).get("angle_step_rad") or 0.0
    ok = arc_contains(dmg.arc_start, dmg.arc_end, th, tol=step / 2 + 1e-9)
    return float(d.min(axis=1).max()), float(ok.mean())


def true_errors(P1, P2, com, mass_total, gravity):
    from dmgplan.mechanics.wrench import grasp_wrenches

    f = mass_total * np.asarray(gravity, float)
    w = grasp_wrenches(np.atleast_2d(P1), np.atleast_2d(P2), np.asarray(com, float), f)
    return np.asarray(w.torque_error), np.asarray(w.force_error)


def f3(x, d=3):
    return f"{x:.{d}f}"


# ---------------------------------------------------------------------------- the tutorial
def build_tutorial(out: Path, fast: bool) -> dict:
    from dmgplan import viz
    from dmgplan.balance.problem import combined_com
    from dmgplan.core.jsonio import read_json
    from dmgplan.dmg.authors import load_authors_dmg
    from dmgplan.dmg.graph import DMG
    from dmgplan.estimation.com import estimate_from_log
    from dmgplan.estimation.simulate import SensorModel, simulate_tray_log
    from dmgplan.io.export import plan_poses
    from dmgplan.model.tray import Tray

    t_start = time.perf_counter()
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    sizes: dict[str, tuple[int, int, int]] = {}
    V: dict[str, str] = {}
    tray = Tray.load()
    g_vec = tray.config.gravity
    n_objects = 5 if fast else 20
    res_opt = " --step 10 --angle-step 10" if fast else ""
    V["mode_note"] = (f"fast mode (`--fast`: a 10 mm / 10 deg DMG, {n_objects} random objects)" if fast
                      else f"full mode (the default 5 mm / 5 deg DMG, {n_objects} random objects)")
    V["dmg_res"] = "10 mm / 10 deg" if fast else "5 mm / 5 deg"
    import platform

    V["timings_note"] = (f"{MEASURED_ON} {platform.machine()} ({os.cpu_count()} CPUs, Python {platform.python_version()}), "
                         f"{time.strftime('%Y-%m-%d', time.gmtime())}; they vary from machine to machine.")

    with tempfile.TemporaryDirectory(prefix="dmgplan-tutorial-") as tmp:
        work = Path(tmp)
        old_cache = os.environ.get("DMGPLAN_CACHE")
        os.environ["DMGPLAN_CACHE"] = str(work / "cache")
        try:
            R = Runner(work)
            shutil.copytree(AUTHORS_DIR, work / "tests" / "data" / "dmg_tray_13_20")  # the path from the repository

            # ---------------------------------------------------------------- 1. the DMG
            V["cmd_build"], _ = R.run(f"build{res_opt} --out paper_tray.dmg.json")
            V["cmd_info"], _ = R.run("info paper_tray.dmg.json", stdout_lines=None)
            V["cmd_show_dmg"], _ = R.run("show paper_tray.dmg.json --out dmg.png")
            V["fig_dmg"] = copy_figure(work / "dmg.png", figs, "tutorial_dmg.png", sizes)
            V["cmd_import"], _ = R.run("import-dmg tests/data/dmg_tray_13_20 --out authors.dmg.json")
            V["cmd_build20"], _ = R.run("build --step 20 --angle-step 20 --out paper_tray_20.dmg.json")
            ours = DMG.load(work / "paper_tray.dmg.json")
            ours20 = DMG.load(work / "paper_tray_20.dmg.json")
            authors = load_authors_dmg(work / "tests" / "data" / "dmg_tray_13_20")
            rows = []
            for name, d in (("authors' (13 mm supervoxels, 20 deg)", authors), ("dmgplan 20 mm / 20 deg", ours20),
                            (f"dmgplan {V['dmg_res']}", ours)):
                far, out_frac = rim_stats(d, tray)
                med = float(np.median(d.lengths)) if d.n_edges else float("nan")
                rows.append([name, str(d.n_nodes), str(d.n_edges), str(d.n_components()), f"{med * 1e3:.1f}",
                             f"{far * 1e3:.1f}", f"{100 * out_frac:.0f} %"])
            V["table_dmg"] = table(["DMG", "nodes", "edges", "components", "median edge (mm)",
                                    "farthest node from the rim (mm)", "arcs pointing out over the nearest edge"], rows)
            V["authors_nodes"], V["ours20_nodes"] = str(authors.n_nodes), str(ours20.n_nodes)
            V["fig_dmg_compare"] = save(dmg_pair_figure(
                [authors, ours20], [viz.dmg_title(authors, "authors' DMG"), viz.dmg_title(ours20, "dmgplan")], tray),
                figs / "tutorial_dmg_compare.png", sizes)

            # ---------------------------------------------------------------- 2. an object, a log, the COM
            centre, size = ", ".join(map(str, OBJECT_POS)), ", ".join(map(str, OBJECT_SIZE))
            (work / "cup.yaml").write_text(
                f"name: cup\nmass: {OBJECT_MASS}\nunits: m\nbox: {{center: [{centre}], size: [{size}]}}\n")
            V["cup_yaml"] = "```yaml\n" + (work / "cup.yaml").read_text().rstrip() + "\n```"
            env = {}
            V["py_com"] = python_block(
                "from dmgplan.balance.problem import combined_com\n"
                "from dmgplan.model.tray import Tray\n\n"
                "tray = Tray.load()                      # the bundled paper tray\n"
                f"com = combined_com(tray.com, tray.config.mass, [{OBJECT_MASS}], [{list(OBJECT_POS)}])\n"
                "print('tray alone:', tray.config.mass, 'kg, COM', tray.com.round(4).tolist(), 'm')\n"
                "print('tray + cup COM:', com.round(5).tolist(), 'm')\n", env)
            com = combined_com(tray.com, tray.config.mass, [OBJECT_MASS], [list(OBJECT_POS)])
            cs = " ".join(f"{v:.5f}" for v in com)
            V["cmd_simulate"], _ = R.run(f"simulate --com {cs} --mass {OBJECT_MASS} --samples 200 --noise-force 0.05 "
                                          "--noise-torque 0.005 --seed 1 --out log.csv")
            head = (work / "log.csv").read_text().splitlines()[:4]
            V["log_head"] = "```text\n" + "\n".join(ln if len(ln) < 150 else ln[:147] + "..." for ln in head) + "\n```"
            V["cmd_estimate"], _ = R.run("estimate log.csv --summary --out estimate.json --plot estimate.png")
            V["fig_estimate"] = copy_figure(work / "estimate.png", figs, "tutorial_estimate.png", sizes)
            est = read_json(work / "estimate.json")
            e = np.asarray(est["p_com"]) - com
            V["table_estimate"] = table(
                ["", "x (mm)", "y (mm)", "z (mm)", "objects' mass (kg)"],
                [["true (tray + cup)"] + [f"{v * 1e3:.2f}" for v in com] + [f"{OBJECT_MASS:.3f}"],
                 ["estimate"] + [f"{v * 1e3:.2f}" for v in est["p_com"]] + [f"{est['mass']['objects_kg']:.3f}"],
                 ["error"] + [f"{v * 1e3:+.2f}" for v in e] + [f"{est['mass']['objects_kg'] - OBJECT_MASS:+.3f}"]])
            V["est_err_xy_mm"] = f"{np.linalg.norm(e[:2]) * 1e3:.2f}"
            V["est_rank"] = str(est["rank"])

            # ---------------------------------------------------------------- 3. force vs torque balancing
            base = "balance --dmg paper_tray.dmg.json --ft-log log.csv --no-robust --object cup.yaml"
            V["cmd_force"], _ = R.run(f"{base} --mode force --out force.json")
            V["cmd_torque"], _ = R.run(f"{base} --mode torque --out torque.json")
            V["cmd_show_plan"], _ = R.run("show torque.json --out torque.png")
            V["fig_plan"] = copy_figure(work / "torque.png", figs, "tutorial_plan_torque.png", sizes)
            pf, pt = read_json(work / "force.json"), read_json(work / "torque.json")
            m_tot = tray.config.mass + OBJECT_MASS
            rows = []
            for name, p in (("force (alpha = 10, beta = 0)", pf), ("torque (alpha = 0, beta = 100)", pt)):
                P1, P2 = (np.asarray(p["targets"][g]["grasp_point"]) for g in "12")
                S1, S2 = (np.asarray(p["start"][g]["grasp_point"]) for g in "12")
                te0, fe0 = true_errors(S1, S2, com, m_tot, g_vec)
                te1, fe1 = true_errors(P1, P2, com, m_tot, g_vec)
                paths = ", ".join(f"g{q['gripper']} {q['length_m'] * 1e3:.0f} mm" for q in p["paths"])
                rows.append([name, f"{p['targets']['1']['node']}, {p['targets']['2']['node']}",
                             f"{np.linalg.norm(P2 - P1) * 1e3:.0f}", f"{te0[0]:.3f} -> {te1[0]:.3f}",
                             f"{fe0[0]:.2f} -> {fe1[0]:.2f}", paths, f"{p['trajectory']['duration_s']:.1f}",
                             f"{max(p['wrench_profile']['torque_Nm']):.3f}"])
            V["table_modes"] = table(["mode", "target nodes (g1, g2)", "|p_r| (mm)", "|tau_e| (N m)", "|f_e| (N)",
                                      "paths", "duration (s)", "peak torque (N m)"], rows)
            V["fig_modes"] = save(plan_pair_figure([pf, pt], [viz.plan_title(pf), viz.plan_title(pt)], tray),
                                  figs / "tutorial_modes.png", sizes)
            # d_min at work
            n1, n2 = (ours.nearest_node(list(s)) for s in DMIN_STARTS)
            dm = (f"balance --dmg paper_tray.dmg.json --com {DMIN_COM[0]} {DMIN_COM[1]} --mass {DMIN_MASS} --mode force "
                  f"--region1 {HALVES[0]} --region2 {HALVES[1]} --start {n1} {n2}")
            V["cmd_dmin_on"], _ = R.run(f"{dm} --out dmin_on.json")
            V["cmd_dmin_off"], _ = R.run(f"{dm} --gamma 0 --out dmin_off.json")
            pon, poff = read_json(work / "dmin_on.json"), read_json(work / "dmin_off.json")
            s1, s2 = (np.asarray(pon["start"][g]["grasp_point"]) for g in "12")
            V["dmin_start_mm"] = f"{np.linalg.norm(s2 - s1) * 1e3:.0f}"
            rows, circles = [], []
            for name, p in (("gamma = 1000 (the paper)", pon), ("gamma = 0 (no penalty)", poff)):
                P1, P2 = (np.asarray(p["targets"][g]["grasp_point"]) for g in "12")
                circles.append((P1, p["weights"]["d_min"]))
                b = p["balance"]["after"]
                rows.append([name, f"{np.linalg.norm(P2 - P1) * 1e3:.0f}", f"{b['force_error_N']:.3f}",
                             f"{b['torque_error_Nm']:.3f}", f"{b['J']:.2g}"])
            V["table_dmin"] = table(["separation penalty", "|p_r| at the targets (mm)", "|f_e| (N)", "|tau_e| (N m)",
                                     "J"], rows)
            V["dmin_on_mm"] = f"{np.linalg.norm(np.subtract(pon['targets']['2']['grasp_point'], pon['targets']['1']['grasp_point'])) * 1e3:.0f}"
            V["dmin_off_mm"] = f"{np.linalg.norm(np.subtract(poff['targets']['2']['grasp_point'], poff['targets']['1']['grasp_point'])) * 1e3:.0f}"
            V["fig_dmin"] = save(plan_pair_figure([pon, poff], ["force balancing, gamma = 1000, d_min = 150 mm",
                                                               "force balancing, gamma = 0"], tray, circles),
                                 figs / "tutorial_dmin.png", sizes)

            # ---------------------------------------------------------------- 4. wrench profile, Fig. 4
            V["cmd_profile"], _ = R.run("show torque.json --profile --out wrench.png")
            V["fig_profile"] = copy_figure(work / "wrench.png", figs, "tutorial_wrench.png", sizes)
            V["cmd_animate"], _ = R.run("show torque.json --out torque.gif --fps 10")
            V["fig_animation"], n_frames = copy_animation(work / "torque.gif", figs, "tutorial_plan.gif", sizes)
            V["anim_frames"] = str(n_frames)
            rng = np.random.default_rng(2024)
            objs = []
            lines = ["id,x,y,z,mass"]
            for i in range(n_objects):
                m = float(rng.uniform(0.2, 0.35))
                pos = np.array([rng.uniform(-0.06, 0.10), rng.choice([-1.0, 1.0]) * rng.uniform(0.04, 0.08), 0.03])
                true_com = combined_com(tray.com, tray.config.mass, [m], [pos])
                log = simulate_tray_log(tray, true_com, m, 200, sensor=SensorModel(noise_force=0.05, noise_torque=0.005),
                                        seed=100 + i)
                est_i = estimate_from_log(log, tray)
                objs.append({"m": m, "pos": pos, "com": true_com, "est": est_i.p_com, "m_est": est_i.mass_objects})
                lines.append(f"obj{i + 1},{est_i.p_com[0]:.6f},{est_i.p_com[1]:.6f},{est_i.p_com[2]:.6f},"
                             f"{max(est_i.mass_objects, 0.0):.4f}")
            (work / "estimated_coms.csv").write_text("\n".join(lines) + "\n")
            V["coms_head"] = "```text\n" + "\n".join(lines[:4]) + "\n...\n```"
            V["cmd_batch_torque"], _ = R.run("balance --dmg paper_tray.dmg.json --com-file estimated_coms.csv "
                                             "--mode torque --out torque.jsonl")
            V["cmd_batch_force"], _ = R.run("balance --dmg paper_tray.dmg.json --com-file estimated_coms.csv "
                                            "--mode force --out force.jsonl")
            batch = {mode: [json.loads(ln) for ln in (work / f"{mode}.jsonl").read_text().splitlines()]
                     for mode in ("torque", "force")}
            rows = []
            acc = {k: [] for k in ("te0", "tt", "ft0", "ft1", "tf", "ff", "dur", "err")}
            curves = {"force": [], "torque": []}
            for i, o in enumerate(objs):
                m_t = tray.config.mass + o["m"]
                cells = []
                for mode in ("torque", "force"):
                    p = batch[mode][i]
                    if "exit_code" in p:
                        raise RuntimeError(f"batch row {i + 1} ({mode}): {p['error']}")
                    P1, P2 = (np.asarray(p["targets"][g]["grasp_point"]) for g in "12")
                    S1, S2 = (np.asarray(p["start"][g]["grasp_point"]) for g in "12")
                    te0, fe0 = true_errors(S1, S2, o["com"], m_t, g_vec)
                    te1, fe1 = true_errors(P1, P2, o["com"], m_t, g_vec)
                    tab = plan_poses(p)
                    # contact points, not pinch mid-points: a shift along gravity changes no error
                    tt, ff = true_errors(tab.positions[:, 0], tab.positions[:, 1], o["com"], m_t, g_vec)
                    curves[mode].append({"t": tab.t, "tau": tt, "f": ff})
                    cells.append((te0[0], te1[0], fe0[0], fe1[0], p["trajectory"]["duration_s"]))
                (a0, a1, b0, b1, dur), (_, c1, _, d1, _) = cells
                err = np.linalg.norm((o["est"] - o["com"])[:2]) * 1e3
                for k, v in zip(acc, (a0, a1, b0, b1, c1, d1, dur, err)):
                    acc[k].append(v)
                rows.append([str(i + 1), f"{o['m']:.3f}", f"({o['pos'][0] * 1e3:.0f}, {o['pos'][1] * 1e3:.0f})",
                             f"{err:.2f}", f3(a0), f3(a1), f"{b0:.2f} -> {b1:.2f}", f"{dur:.1f}", f3(c1), f"{d1:.2f}"])
            mean = {k: float(np.mean(v)) for k, v in acc.items()}
            rows.append(["**mean**", "", "", f"{mean['err']:.2f}", f"**{f3(mean['te0'])}**", f"**{f3(mean['tt'])}**",
                         f"{mean['ft0']:.2f} -> {mean['ft1']:.2f}", f"{mean['dur']:.1f}", f"**{f3(mean['tf'])}**",
                         f"{mean['ff']:.2f}"])
            V["table_fig4"] = table(
                ["#", "object (kg)", "object at (mm)", "COM error (mm)", "|tau_e| start (N m)",
                 "torque mode: |tau_e| end (N m)", "torque mode: |f_e| (N)", "torque mode: duration (s)",
                 "force mode: |tau_e| end (N m)", "force mode: |f_e| end (N)"], rows)
            V["n_objects"] = str(n_objects)
            V["fig4_te0"], V["fig4_tt"], V["fig4_tf"] = f3(mean["te0"]), f3(mean["tt"]), f3(mean["tf"])
            V["fig4_ft0"], V["fig4_ft1"] = f"{mean['ft0']:.2f}", f"{mean['ft1']:.2f}"
            V["fig4_tt_max"] = f3(max(acc["tt"]))
            V["fig4_drop"] = f"{100 * (1 - mean['tt'] / mean['te0']):.0f}"
            V["fig_fig4"] = save(error_curves_figure(curves), figs / "tutorial_fig4.png", sizes)

            # ---------------------------------------------------------------- 5. a gait
            case = None
            for m, x, y, z in GAIT_CASES:
                c = combined_com(tray.com, tray.config.mass, [m], [[x, y, z]])
                line = (f"balance --dmg paper_tray.dmg.json --com {c[0]:.5f} {c[1]:.5f} {c[2]:.5f} --mass {m} "
                        "--mode force")
                _, res = R.run(f"{line} --out plain.json", show=False)
                p = read_json(work / "plain.json")
                f = np.asarray(p["wrench_profile"]["force_N"])
                tq = np.asarray(p["wrench_profile"]["torque_Nm"])
                lim = p["wrench_profile"]["limits"]
                ok = (f <= lim["force_N"]).all(axis=1) & (tq <= lim["torque_Nm"])
                if ok[0] and ok[-1] and not ok.all():
                    case = (m, x, y, z, c, line, p)
                    break
            if case is None:
                raise RuntimeError("none of GAIT_CASES gives a plan that exceeds a limit on the way only; update them")
            m, x, y, z, c, line, plain = case
            V["gait_object"] = f"{m} kg at ({x * 1e3:.0f}, {y * 1e3:.0f}, {z * 1e3:.0f}) mm"
            V["cmd_plain_strict"], _ = R.run(f"{line} --strict --out plain.json", expect=1)
            V["cmd_plain"], _ = R.run(f"{line} --out plain.json")
            V["plain_viol"] = str(len(plain["limit_violations"]))
            V["plain_peak"] = f3(plain["wrench_profile"]["peak"]["torque_Nm"])
            gait_line = line.replace("balance ", "gait ", 1)
            if "gait" in R.commands():
                V["cmd_gait"], _ = R.run(f"{gait_line} --out gait.json")
                g = read_json(work / "gait.json")
                V["gait_section"] = (
                    f"The gait keeps both arms within their limits all along: {len(g.get('limit_violations', []))} "
                    f"poses over a limit, peak torque {g['wrench_profile']['peak']['torque_Nm']:.3f} N m, in "
                    f"{g['trajectory']['duration_s']:.1f} s.")
                fig_gait = save(profile_pair_figure([plain, g], ["the plain balance plan", "the gait"]),
                                figs / "tutorial_gait.png", sizes)
                V["gait_figure"] = f"![the plain plan and the gait]({fig_gait})"
            else:
                V["cmd_gait"] = ("```console\n$ dmgplan " + gait_line + " --out gait.json\n```")
                V["gait_section"] = ("**Not generated:** this dmgplan has no `gait` command yet, so "
                                     "`docs/make_figures.py` skipped the gait run; the plain plan's profile is "
                                     "shown alone. Re-run the script once `dmgplan gait` exists.")
                fig_gait = save(profile_pair_figure([plain], ["the plain balance plan (force balancing)"]),
                                figs / "tutorial_gait.png", sizes)
                V["gait_figure"] = f"![the plain plan's wrench profile]({fig_gait})"
                print("make_figures: 'dmgplan gait' is not available: section 5 skipped the gait run", file=sys.stderr)

            # ---------------------------------------------------------------- 7. beyond the paper
            sys.path.insert(0, str(HERE))
            from tutorial_beyond import beyond_sections

            V.update(beyond_sections(R, work, figs, sizes, save, plan_pair_figure, tray))

            # ---------------------------------------------------------------- 6. robot frame
            V["tray_pose"] = TRAY_POSE
            V["cmd_export"], _ = R.run(f"export torque.json --format csv --tray-pose {TRAY_POSE} --out poses.csv")
            head = (work / "poses.csv").read_text().splitlines()
            V["poses_head"] = "```text\n" + "\n".join(head[:7]) + f"\n... ({len(head) - 7} more lines)\n```"
            V["cmd_export_yaml"], _ = R.run(f"export torque.json --tray-pose {TRAY_POSE} --out poses.yaml")
            yhead = (work / "poses.yaml").read_text().splitlines()
            V["poses_yaml_head"] = "```yaml\n" + "\n".join(yhead[:24]) + "\n...\n```"
            V["cmd_glb"], _ = R.run("export paper_tray.dmg.json --format glb --out paper_tray.glb")
            save(gripper_frame_figure(tray), figs / "gripper_frame.png", sizes)
            V["fig_frame"] = "figures/gripper_frame.png"
        finally:
            if old_cache is None:
                os.environ.pop("DMGPLAN_CACHE", None)
            else:
                os.environ["DMGPLAN_CACHE"] = old_cache

    text = fill(TEMPLATE.read_text(), V)
    from dmgplan.core.jsonio import atomic_write

    atomic_write(out / "tutorial.md", text)
    return {"sizes": sizes, "seconds": time.perf_counter() - t_start, "values": V}


def fill(template: str, values: dict[str, str]) -> str:
    """Replace every ``{{name}}``; unknown names and unused values are errors."""
    names = re.findall(r"\{\{\s*([a-z0-9_]+)\s*\}\}", template)
    missing = sorted(set(names) - set(values))
    unused = sorted(set(values) - set(names))
    if missing or unused:
        raise RuntimeError(f"tutorial template: placeholders without a value {missing}, values without a placeholder {unused}")
    text = re.sub(r"\{\{\s*([a-z0-9_]+)\s*\}\}", lambda mt: values[mt.group(1)], template)
    return ("<!-- Generated by docs/make_figures.py from docs/tutorial.template.md: edit the template, then run "
            "`python docs/make_figures.py`. -->\n\n" + text)


TIMING = re.compile(r"(?:\bin|\btook|\bmedian|\bmean|time|expanded in|^build)\s+~?\d[\d.,]*\s*(?:s|ms)\b"
                    r"|\b\d[\d.,]*\s*ms\b|\"[a-z_]*time_s\": [\d.e-]+|\b\d[\d.,]* s \(measured[^)]*\)|\bIK \d[\d.]* s\b"
                    r"|\b\d+ KiB(?=; open with: rerun)")
"""Timings: a number of seconds after "in", "took", "median", "time", ``info``'s "build", ``joints``' "IK", any
milliseconds, a JSON ``*time_s`` value; and a rerun recording's size (it holds wall-clock stamps). They vary from run to run and machine to machine; the benchmarks regenerate them."""


MEASURED_ON = "Timings on this page were measured on"
"""The page's line naming the machine and the date of its timings (not compared)."""


def masked(text: str) -> list[str]:
    """The lines of a generated page with every timing (:data:`TIMING`) replaced by ``<time>``, and the line
    naming the machine and date of the timings left as its first words."""
    return [MEASURED_ON if MEASURED_ON in line else TIMING.sub("<time>", line).rstrip() for line in text.splitlines()]


def drift(committed: str, fresh: str) -> list[str]:
    """The lines (other than timings) where a committed page differs from a fresh run's, as a short diff."""
    import difflib

    a, b = masked(committed), masked(fresh)
    return [d for d in difflib.unified_diff(a, b, "committed", "fresh run", n=0, lineterm="")
            if not d.startswith(("---", "+++", "@@"))]


def check(fast: bool = False) -> int:
    """Regenerate the tutorial in a scratch folder and compare it with docs/tutorial.md (timings aside)."""
    with tempfile.TemporaryDirectory(prefix="dmgplan-tutorial-check-") as tmp:
        build_tutorial(Path(tmp), fast)
        diff = drift((HERE / "tutorial.md").read_text(), (Path(tmp) / "tutorial.md").read_text())
    if diff:
        print("make_figures: docs/tutorial.md differs from a fresh run (timings aside); run "
              "`python docs/make_figures.py` and commit the result:\n" + "\n".join(diff[:80]))
        return 1
    print("make_figures: docs/tutorial.md matches a fresh run (timings aside)")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="coarse DMG (10 mm / 10 deg) and 5 objects, for CI")
    ap.add_argument("--out", type=Path, default=HERE, help="folder for tutorial.md and figures/ (default docs/)")
    ap.add_argument("--check", action="store_true",
                    help="compare docs/tutorial.md with a fresh full run (timings aside); exit 1 on a difference")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "cli"))
    if args.check:
        return check(args.fast)
    args.out.mkdir(parents=True, exist_ok=True)
    info = build_tutorial(args.out.resolve(), args.fast)
    for name, (w, h, b) in sorted(info["sizes"].items()):
        print(f"  {name}: {w} x {h} px, {b / 1024:.0f} KiB")
    print(f"make_figures: wrote {args.out / 'tutorial.md'} and {len(info['sizes'])} figures in {info['seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
