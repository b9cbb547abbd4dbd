"""Whole-process times of the commands, beside the in-process compute and the machine's floor.

Users call ``dmgplan`` from batch scripts, one process per call, so what they pay is the whole
process: interpreter start, imports, compute, output. Each row is the median of ``--repeat``
fresh processes (default 5), with the mesh already prepared in the cache folder as after any
earlier command on the same tray (the rows "on a new machine" give each process an empty cache
folder instead), and, where it has one, the in-process compute of the same job
(median of the same count, after one warm-up), with its goal. The floor rows are what
any Python process on this machine costs (``python -c pass``, ``python -c "import numpy"``). Peak
memory (max RSS of the process) is printed for the builds. The load average is printed: on a
shared machine the timings scale with it.

Usage::

    python benchmarks/bench_process.py [--repeat 5] [--repeat-long N] [--quick] [--rows 1000]

``--quick`` leaves out the walled tray and the 1,000-row batch. Prints a markdown table (README's
performance table is this output).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _exe() -> str:
    exe = Path(sys.executable).parent / "dmgplan"
    return str(exe) if exe.is_file() else shutil.which("dmgplan") or "dmgplan"


def _run(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float]:
    """Wall time (s) and max RSS (MB) of one fresh process."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.read().decode()[-500:]}")
    return dt, usage.ru_maxrss / 1024


def _whole(cmd: list[str], n: int, cwd: Path, env: dict) -> tuple[float, float]:
    runs = [_run(cmd, cwd, env) for _ in range(n)]
    return statistics.median(t for t, _ in runs), max(m for _, m in runs)


def _whole_cold(cmd: list[str], n: int, cwd: Path, env: dict) -> float:
    """Median wall time of ``n`` fresh processes, each with an empty cache folder (the mesh file is
    read and repaired, as on a new machine)."""
    runs = []
    for i in range(n):
        cold = {**env, "DMGPLAN_CACHE": str(cwd / f"cold-cache-{i}")}
        runs.append(_run(cmd, cwd, cold)[0])
        shutil.rmtree(cwd / f"cold-cache-{i}", ignore_errors=True)
    return statistics.median(runs)


def _inproc(fn, n: int) -> float:
    fn()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--repeat-long", type=int, default=None,
                    help="fresh processes for the batch and the walled tray (default --repeat)")
    args = ap.parse_args()
    n = args.repeat
    n_long = args.repeat_long or n
    work = Path(tempfile.mkdtemp(prefix="dmgplan-bench-"))
    env = {**os.environ, "DMGPLAN_CACHE": str(work / "cache")}
    exe = _exe()
    py = sys.executable

    import numpy  # noqa: F401  (the in-process rows below run after the imports)
    from bench_balance import _write_coms
    from tables import print_table

    from dmgplan.dmg.build import build_dmg
    from dmgplan.dmg.graph import DMG
    from dmgplan.model.tray import Tray
    from dmgplan.planning.batch import read_com_file, run_batch_lines
    from dmgplan.planning.planner import Planner

    # set-up (not timed): the cached DMG and the COM file
    subprocess.run([exe, "build", "--quiet", "--out", str(work / "cached.dmg.json")], cwd=work, env=env, check=True)
    _write_coms(work / "coms.csv", args.rows)
    tray = Tray.load()
    dmg = DMG.load(work / "cached.dmg.json")
    rows_out: list[tuple[str, str, str, str, str]] = []

    def row(name, whole, inproc, goal, mem=None):
        rows_out.append((name, f"{whole:.3f} s", "" if inproc is None else f"{inproc:.3f} s", goal,
                         "" if mem is None else f"{mem:.0f} MB"))

    row("floor: `python -c pass`", _whole([py, "-c", "pass"], n, work, env)[0], None, "")
    row("floor: `python -c 'import numpy'`", _whole([py, "-c", "import numpy"], n, work, env)[0], None, "")
    row("`dmgplan --version`", _whole([exe, "--version"], n, work, env)[0], None, "< 0.15 s")
    row("`dmgplan --help`", _whole([exe, "--help"], n, work, env)[0], None, "< 0.15 s")
    planner = Planner(tray, dmg)
    row("`dmgplan balance --com 0.05 0.02 --dmg cached.dmg.json`",
        _whole([exe, "balance", "--com", "0.05", "0.02", "--dmg", "cached.dmg.json", "-q", "--out", "p.json"], n, work,
               env)[0], _inproc(lambda: planner.plan((0.05, 0.02)), n), "< 0.5 s")
    row("- the same on a new machine (empty cache: the mesh file is read and repaired)",
        _whole_cold([exe, "balance", "--com", "0.05", "0.02", "--dmg", "cached.dmg.json", "-q", "--out", "p.json"], n,
                    work, env), None, "")
    for step, goal in ((5, "< 1.0 s"), (20, "< 0.5 s")):
        a = math.radians(step)
        cmd = [exe, "build", "--step", str(step), "--angle-step", str(step), "-q", "--out", "b.dmg.json"]
        t, mem = _whole(cmd, n, work, env)
        row(f"`dmgplan build` paper tray {step} mm / {step} deg", t, _inproc(lambda s=step, a=a: build_dmg(tray, s / 1000, a), n),
            goal, mem)
        row("- the same on a new machine (empty cache)", _whole_cold(cmd, n, work, env), None, "")
    if not args.quick:
        rows = read_com_file(work / "coms.csv")
        batch_planner = Planner(tray, dmg)
        t = _whole([exe, "balance", "--com-file", "coms.csv", "--dmg", "cached.dmg.json", "--jobs", "2", "-q", "--out",
                    "b.jsonl"], n_long, work, env)[0]
        inp = _inproc(lambda: sum(1 for _ in run_batch_lines(batch_planner, rows, jobs=2)), 1)
        row(f"`balance --com-file` {args.rows:,} COMs `--jobs 2`", t, inp, "< 4 s")
        walled = Tray.load("pybullet_tray")
        t, mem = _whole([exe, "build", "pybullet_tray", "--step", "5", "--angle-step", "5", "-q", "--out",
                         "w.dmg.json"], n_long, work, env)
        row("`dmgplan build pybullet_tray` 5 mm / 5 deg (walled)", t,
            _inproc(lambda: build_dmg(walled, 0.005, math.radians(5)), 1), "< 3 s, < 250 MB", mem)

    print_table(f"Median of {n} fresh processes ({n_long} for the batch and the walled tray)",
                ["command", "whole process", "in process", "goal", "peak memory"], rows_out, align="lrrlr")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
