"""Benchmark of ``dmgplan show PLAN --out plan.gif`` on the tutorial's plan, printed as markdown.

Makes the tutorial's torque-balancing plan the way docs/make_figures.py does (paper tray at the
resolution of ``--step``, a 0.3 kg cup, the COM estimated from a simulated log), then times:

- rendering the frames (``dmgplan.viz.animate.render_frames``) and encoding the GIF, in process;
- ``dmgplan show torque.json --out torque.gif --fps 10`` (the tutorial's command) as a subprocess, end
  to end, and with the default 20 fps; an MP4 too when ffmpeg is on the PATH.

Usage::

    python benchmarks/bench_animate.py [--step 5] [--repeat 3]

The DMG comes from ``$DMGPLAN_CACHE`` (built on the first run). Timings depend on the machine's load
(printed).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _tutorial_constants():
    spec = importlib.util.spec_from_file_location("make_figures", HERE.parent / "docs" / "make_figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cli() -> list[str]:
    exe = shutil.which("dmgplan")
    return [exe] if exe else [sys.executable, "-m", "dmgplan_cli.main"]


def make_plan(work: Path, step: float) -> Path:
    """The tutorial's torque.json (section 3), through the CLI."""
    from dmgplan.balance.problem import combined_com
    from dmgplan.model.tray import Tray

    mf = _tutorial_constants()
    tray = Tray.load()
    centre, size = ", ".join(map(str, mf.OBJECT_POS)), ", ".join(map(str, mf.OBJECT_SIZE))
    (work / "cup.yaml").write_text(f"name: cup\nmass: {mf.OBJECT_MASS}\nunits: m\nbox: {{center: [{centre}], size: [{size}]}}\n")
    com = combined_com(tray.com, tray.config.mass, [mf.OBJECT_MASS], [list(mf.OBJECT_POS)])
    cmds = [
        ["build", "--step", f"{step:g}", "--angle-step", f"{step:g}", "--out", "dmg.json", "--quiet"],
        ["simulate", "--com", *(f"{v:.5f}" for v in com), "--mass", str(mf.OBJECT_MASS), "--samples", "200",
         "--noise-force", "0.05", "--noise-torque", "0.005", "--seed", "1", "--out", "log.csv", "-q"],
        ["balance", "--dmg", "dmg.json", "--ft-log", "log.csv", "--object", "cup.yaml", "--mode", "torque",
         "--out", "torque.json", "-q"],
    ]
    for c in cmds:
        subprocess.run(_cli() + c, cwd=work, check=True, capture_output=True, text=True)
    return work / "torque.json"


def _timed(fn, n: int) -> tuple[float, float]:
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=5.0, help="DMG step (mm) and angle step (deg); the tutorial's is 5")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    from dmgplan.core.jsonio import read_json
    from dmgplan.io.documents import load_tray_for
    from dmgplan.viz import animate

    print(f"# Animations (load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs)\n")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        plan_file = make_plan(work, args.step)
        plan = read_json(plan_file)
        tray = load_tray_for(plan.get("tray"))
        dur = plan["trajectory"]["duration_s"]
        print(f"plan: {dur:.2f} s of motion, {len(plan['trajectory']['samples'])} trajectory samples\n")
        print("| what | frames | size (px) | file (KiB) | best (s) | median (s) |\n|---|---|---|---|---|---|")
        for fps in (10.0, 20.0):
            frames, times = animate.render_frames(plan, tray, fps=fps)
            h, w = frames[0].shape[:2]
            best, med = _timed(lambda fps=fps: animate.render_frames(plan, tray, fps=fps), args.repeat)
            print(f"| render_frames, {fps:g} fps | {len(frames)} | {w} x {h} | | {best:.2f} | {med:.2f} |")
            step = float(times[1] - times[0])
            gif = animate.gif_bytes(frames, step)
            best, med = _timed(lambda frames=frames, step=step: animate.gif_bytes(frames, step), args.repeat)
            print(f"| gif_bytes, {fps:g} fps | {len(frames)} | | {len(gif) / 1024:.0f} | {best:.2f} | {med:.2f} |")
        outs = [("torque.gif", "10"), ("torque20.gif", "20")] + ([("torque.mp4", "10")] if shutil.which("ffmpeg") else [])
        for name, fps in outs:
            cmd = _cli() + ["show", "torque.json", "--out", name, "--fps", fps, "-q"]
            best, med = _timed(lambda cmd=cmd: subprocess.run(cmd, cwd=work, check=True, capture_output=True), args.repeat)
            size = (work / name).stat().st_size / 1024
            tag = " (the tutorial's)" if name == "torque.gif" else ""
            print(f"| `dmgplan show torque.json --out {name} --fps {fps}`{tag}, end to end | | | {size:.0f} | "
                  f"{best:.2f} | {med:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
