"""The 1,000-COM batch in detail: whole process and in process, CPU beside wall time.

On a shared 2-core machine the wall time of ``dmgplan balance --com-file rows.csv --jobs 2`` follows
the load, so this prints the CPU time (user + sys, the workers included) and the page faults next
to it, and the load average. Rows:

- whole process, one plan on a cached 2 mm DMG (``balance --com 0.05 0.02``, the paper tray's 2 mm
  / 5 deg DMG built once), and the batch with ``--jobs 1`` and ``--jobs 2`` (median of ``--repeat``
  fresh processes, after one warm-up run of each version);
- the same with ``--compare DIR``: a checkout of another version (e.g. ``git worktree add /tmp/main
  main``) run from its source tree, alternating with this one, and a byte comparison of the two
  outputs (``DMGPLAN_DETERMINISTIC=1``);
- in process: the first pass over the rows (cold caches) and a second pass (warm), per row;
- the worker start-up of ``--jobs 2``: forking the pool and a first trivial result.

The rows file and the DMG are made as in ``bench_process.py`` (``bench_balance._write_coms``, the
default ``dmgplan build``). Compiled bytecode goes to a private folder (``PYTHONPYCACHEPREFIX``), so
that both versions start as after any first run even where ``PYTHONDONTWRITEBYTECODE`` is set, and
the other checkout is never written to.

Usage::

    python benchmarks/bench_batch.py [--rows 1000] [--repeat 3] [--compare DIR]
"""

from __future__ import annotations

import argparse
import filecmp
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

RUN_CLI = "import sys; from dmgplan_cli.main import run; sys.argv[0] = 'dmgplan'; run()"


def _process(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float, int]:
    """Wall time (s), CPU time (user + sys, s, children included) and minor page faults of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.decode()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, after.ru_minflt - before.ru_minflt


def _env(source: Path | None, base: dict) -> dict:
    env = dict(base)
    if source is not None:  # another checkout, run from its source tree
        env["PYTHONPATH"] = os.pathsep.join([str(source), str(source / "cli")])
    return env


def _timed(args, work: Path, env: dict, versions: list, argv: list[str], out: str) -> list[tuple]:
    """Rows (wall, CPU, faults medians) of one command for each version, run alternately (one
    warm-up run each, not counted), and whether their outputs are the same bytes."""
    runs: dict[str, list] = {name: [] for name, _ in versions}
    for i in range(args.repeat + 1):
        for name, src in versions:  # alternating, so both see the same load
            cmd = [sys.executable, "-c", RUN_CLI, *argv, "-q", "--out", f"{name}-{out}"]
            r = _process(cmd, work, _env(src, env))
            if i:
                runs[name].append(r)
    rows = []
    label = f"`{' '.join(argv[:4])}` (2 mm)" if argv[1] == "--com" else f"`--jobs {argv[-1]}`"
    for name, _ in versions:
        wall = statistics.median(r[0] for r in runs[name])
        cpu = statistics.median(r[1] for r in runs[name])
        faults = statistics.median(r[2] for r in runs[name])
        rows.append((f"whole process, {label} ({name})", f"{wall:.2f} s", f"{cpu:.2f} s", f"{faults:,.0f}",
                     f"load {os.getloadavg()[0]:.2f}"))
    if len(versions) > 1:
        same = filecmp.cmp(work / f"this-{out}", work / f"compare-{out}", shallow=False)
        rows.append((f"output of {label}: this vs compare", "byte-identical" if same else "DIFFERENT", "", "", ""))
    return rows


def _whole_rows(args, work: Path, env: dict) -> list[tuple]:
    versions = [("this", None)] + ([("compare", Path(args.compare).resolve())] if args.compare else [])
    out = _timed(args, work, env, versions, ["balance", "--com", "0.05", "0.02", "--dmg", "fine.dmg.json"], "plan.json")
    for jobs in (1, 2):
        out += _timed(args, work, env, versions, ["balance", "--com-file", "coms.csv", "--dmg", "cached.dmg.json",
                                                  "--jobs", str(jobs)], f"{jobs}.jsonl")
    return out


def _in_process_rows(args, work: Path) -> list[tuple]:
    from dmgplan.dmg.graph import DMG
    from dmgplan.model.tray import Tray
    from dmgplan.planning.batch import read_com_file, run_batch_lines, tune_allocator
    from dmgplan.planning.planner import Planner

    tune_allocator()
    tray, dmg = Tray.load(), DMG.load(work / "cached.dmg.json")
    rows = read_com_file(work / "coms.csv")
    planner = Planner(tray, dmg)
    out = []
    for name in ("first pass (cold caches)", "second pass (warm)"):
        t0, c0 = time.perf_counter(), time.process_time()
        n = sum(1 for _ in run_batch_lines(planner, rows, jobs=1))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        out.append((f"in process, `jobs=1`, {name}", f"{wall:.2f} s", f"{cpu:.2f} s", "",
                    f"{cpu / n * 1000:.2f} ms CPU per row; load {os.getloadavg()[0]:.2f}"))
    import multiprocessing

    t0 = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(2) as pool:
        pool.map(abs, [1, 2])
    out.append(("`--jobs 2` worker start-up (fork 2 workers, first result, join)", f"{(time.perf_counter() - t0) * 1000:.0f} ms",
                "", "", "the workers share the loaded planner copy-on-write: nothing is pickled but rows and lines"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--compare", default=None, help="another checkout's root, run from source (A/B)")
    args = ap.parse_args()
    from bench_balance import _write_coms
    from tables import print_table

    work = Path(tempfile.mkdtemp(prefix="dmgplan-bench-batch-"))
    env = {**os.environ, "DMGPLAN_CACHE": str(work / "cache"), "DMGPLAN_DETERMINISTIC": "1",
           "PYTHONPYCACHEPREFIX": str(work / "pycache")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    subprocess.run([sys.executable, "-c", RUN_CLI, "build", "--quiet", "--out", "cached.dmg.json"], cwd=work, env=env,
                   check=True)
    subprocess.run([sys.executable, "-c", RUN_CLI, "build", "--step", "2", "--quiet", "--out", "fine.dmg.json"], cwd=work,
                   env=env, check=True)
    _write_coms(work / "coms.csv", args.rows)
    rows = _whole_rows(args, work, env) + _in_process_rows(args, work)
    print("CPU = user + sys of the process and its workers.")
    print_table(f"A plan at 2 mm and {args.rows:,} COMs; median of {args.repeat} fresh processes",
                ["measurement", "wall", "CPU", "minor page faults", "notes"], rows, align="lrrrl")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
