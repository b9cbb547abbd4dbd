"""Benchmark of ``dmgplan balance`` on the paper tray's default DMG (5 mm / 5 deg), printed as markdown.

Measures, with a warm DMG cache:

- loading the cached DMG (JSON) and setting up the :class:`dmgplan.planning.planner.Planner` (slide samples,
  obstacles), reported separately;
- ``Planner.plan`` compute time: median over 20 COMs (fixed seed), after one warm-up plan, and where
  that time goes (solver, Algorithm 1, trajectory and wrenches, the rest);
- the CLI end to end, ``dmgplan balance --com 0.05 0.02`` as a subprocess (median of 5), and the
  interpreter start + imports alone, so that the command's own compute can be read off;
- a batch of 1,000 COMs from a CSV with ``--jobs 2`` (wall time; ``--jobs 1`` too with ``--full``).

Targets: balance under 0.1 s of compute, a batch of 1,000 under 10 s on 2 cores.

Usage::

    python benchmarks/bench_balance.py [--full] [--rows 1000] [--cache DIR]

The DMG cache is ``$DMGPLAN_CACHE`` (or ``--cache``); it is built on the first run (reported).
Timings depend on the machine and on what else runs on it: the load average is printed.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _median_time(fn, n: int) -> tuple[float, float, float]:
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), max(ts)


def _children_cpu() -> float:
    """CPU time (user + sys, s) of the waited-for child processes (and theirs) so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _console_script() -> str:
    exe = Path(sys.executable).parent / "dmgplan"
    return str(exe) if exe.is_file() else shutil.which("dmgplan") or "dmgplan"


def _write_coms(path: Path, n: int, seed: int = 1) -> None:
    rng = np.random.default_rng(seed)
    lines = ["x,y,z,mass,id"]
    for i in range(n):
        lines.append(f"{rng.uniform(-0.126, 0.154):.5f},{rng.uniform(-0.09, 0.09):.5f},"
                     f"{0.0025 + rng.uniform(0.0, 0.05):.5f},{rng.uniform(0.0, 0.4):.4f},c{i}")
    path.write_text("\n".join(lines) + "\n")


class _Phases:
    """Wraps the functions Planner.plan calls, to add up the time spent in each."""

    NAMES = {"solve": "Problem 1 solver (grid)", "least_sliding_within_slack": "tie-break (least sliding)",
             "find_in_hand_paths": "Algorithm 1 (4 alternatives, FCL, Dijkstra)",
             "path_segments": "segments", "time_plan": "trajectory timing", "wrench_profile": "wrench profile"}

    def __init__(self):
        import dmgplan.planning.planner as plan_mod

        self.mod = plan_mod
        self.total = {k: 0.0 for k in self.NAMES}
        self.saved = {}

    def __enter__(self):
        for name in self.NAMES:
            if not hasattr(self.mod, name):
                continue
            fn = getattr(self.mod, name)
            self.saved[name] = fn

            def wrapped(*a, _fn=fn, _name=name, **k):
                t0 = time.perf_counter()
                try:
                    return _fn(*a, **k)
                finally:
                    self.total[_name] += time.perf_counter() - t0

            setattr(self.mod, name, wrapped)
        return self

    def __exit__(self, *exc):
        for name, fn in self.saved.items():
            setattr(self.mod, name, fn)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1000, help="COMs in the batch (default 1000)")
    ap.add_argument("--coms", type=int, default=20, help="COMs for the Planner.plan median (default 20)")
    ap.add_argument("--full", action="store_true", help="also time the batch with --jobs 1")
    ap.add_argument("--cache", type=Path, default=None, help="DMG cache folder (default $DMGPLAN_CACHE or ~/.cache/dmgplan)")
    args = ap.parse_args(argv)
    if args.cache is not None:
        os.environ["DMGPLAN_CACHE"] = str(args.cache)

    from dmgplan.dmg.cache import cache_dir, load_or_build
    from dmgplan.dmg.graph import DMG
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner

    rows_out = []
    tray = Tray.load()
    t0 = time.perf_counter()
    dmg, cached = load_or_build(tray)  # 5 mm / 5 deg: the paper tray's default
    t_first = time.perf_counter() - t0
    entry = sorted(cache_dir().glob(f"{tray.name}-*.dmg.json"), key=lambda p: p.stat().st_mtime)[-1]
    res = dmg.meta.get("resolution", {})
    dmg_desc = (f"paper tray, {res.get('step_m', 0) * 1000:g} mm / {math.degrees(res.get('angle_step_rad', 0)):g} deg: "
                f"{dmg.n_nodes} nodes, {dmg.n_edges} edges")
    if not cached:
        rows_out.append(("DMG build (first run only, then cached)", f"{t_first:.2f} s", "", "not part of the targets"))

    med, lo, hi = _median_time(lambda: DMG.load(entry), 5)
    rows_out.append(("DMG load from the cache (JSON)", f"{med * 1000:.1f} ms", f"{lo * 1000:.1f}-{hi * 1000:.1f} ms", "median of 5"))
    med, lo, hi = _median_time(lambda: Planner(tray, DMG.load(entry)), 3)
    med_load = statistics.median(_median_time(lambda: DMG.load(entry), 3)[:1])
    rows_out.append(("Planner setup (slide samples, obstacles)", f"{(med - med_load) * 1000:.1f} ms", "",
                     "Planner(tray, dmg), load excluded"))

    pl = Planner(tray, dmg)
    rng = np.random.default_rng(20240613)
    (x0, y0, _), (x1, y1, _) = tray.mesh.bounds
    coms = [(rng.uniform(x0 + 0.01, x1 - 0.01), rng.uniform(y0 + 0.01, y1 - 0.01)) for _ in range(args.coms)]
    t0 = time.perf_counter()
    pl.plan((0.05, 0.02), 0.25)
    t_cold = time.perf_counter() - t0
    times, cpu = [], []
    with _Phases() as ph:
        for c in coms:
            t0, c0 = time.perf_counter(), time.process_time()
            pl.plan(c, 0.25)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    med = statistics.median(times)
    rows_out.append((f"Planner.plan compute, median of {len(coms)} COMs", f"{med * 1000:.1f} ms",
                     f"{min(times) * 1000:.1f}-{max(times) * 1000:.1f} ms",
                     f"CPU {statistics.median(cpu) * 1000:.1f} ms; target < 100 ms: {'met' if med < 0.1 else 'NOT met'}; "
                     f"first plan (cold) {t_cold * 1000:.0f} ms"))

    exe = _console_script()
    env = dict(os.environ)
    cmd = [exe, "balance", "--com", "0.05", "0.02", "-q"]
    subprocess.run(cmd, capture_output=True, check=True, env=env)  # warm the cache and the OS file cache
    c0 = _children_cpu()
    med, lo, hi = _median_time(lambda: subprocess.run(cmd, capture_output=True, check=True, env=env), 5)
    cpu_cli = (_children_cpu() - c0) / 5
    imp = [sys.executable, "-c", "import dmgplan_cli.main, dmgplan.planning.planner, dmgplan.dmg.cache"]
    c0 = _children_cpu()
    med_imp, _, _ = _median_time(lambda: subprocess.run(imp, capture_output=True, check=True, env=env), 5)
    cpu_imp = (_children_cpu() - c0) / 5
    rows_out.append(("CLI end to end: dmgplan balance --com 0.05 0.02 (warm cache)", f"{med:.2f} s", f"{lo:.2f}-{hi:.2f} s",
                     f"CPU {cpu_cli:.2f} s; interpreter + imports alone {med_imp:.2f} s (CPU {cpu_imp:.2f} s), so the "
                     f"command itself ~{max(med - med_imp, 0):.2f} s (CPU {max(cpu_cli - cpu_imp, 0):.2f} s)"))

    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "coms.csv"
        _write_coms(csv, args.rows)
        for jobs in ((2, 1) if args.full else (2,)):
            out = Path(tmp) / f"plans{jobs}.jsonl"
            bcmd = [exe, "balance", "--com-file", str(csv), "--jobs", str(jobs), "-q", "--out", str(out)]
            t0, c0 = time.perf_counter(), _children_cpu()
            p = subprocess.run(bcmd, capture_output=True, env=env)
            wall = time.perf_counter() - t0
            cpu_b = _children_cpu() - c0
            n = out.read_text().count("\n") if out.exists() else 0
            note = f"{n} JSON lines, exit {p.returncode}; CPU {cpu_b:.1f} s in all (~{cpu_b / jobs:.1f} s of wall on {jobs} idle cores)"
            if jobs == 2:
                note += f"; target < 10 s: {'met' if wall < 10 else 'NOT met'}"
            rows_out.append((f"batch of {args.rows} COMs, --jobs {jobs} (wall, CLI end to end)", f"{wall:.2f} s",
                             f"{wall / max(args.rows, 1) * 1000:.1f} ms/row", note))

    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"## dmgplan balance benchmark\n\nDMG: {dmg_desc} (cache {entry.name}). Machine: {os.cpu_count()} CPUs, "
          f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}; Python {sys.version.split()[0]}.\n")
    print("| measurement | median | range | notes |")
    print("|---|---|---|---|")
    for r in rows_out:
        print("| " + " | ".join(r) + " |")
    total = sum(times)
    print(f"\n### Where Planner.plan spends its time ({len(coms)} COMs, {total * 1000:.0f} ms in all)\n")
    print("| phase | ms per plan | share |")
    print("|---|---|---|")
    inner = 0.0
    for name, label in _Phases.NAMES.items():
        v = ph.total.get(name, 0.0)
        inner += v
        if v:
            print(f"| {label} | {v / len(coms) * 1000:.1f} | {v / total:.0%} |")
    print(f"| rest (COM checks, angles, JSON dict) | {(total - inner) / len(coms) * 1000:.1f} | {(total - inner) / total:.0%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
