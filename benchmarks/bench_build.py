"""Benchmark of the DMG build: time and peak memory per tray and resolution (a table, not a test).

Each case runs in fresh Python processes (so that memory peaks and caches do not leak from one case
to the next), after one unmeasured run that prepares the mesh in the cache folder:

- *in process*: a worker imports dmgplan, loads the tray, builds the DMG ``--repeat`` times (fewer
  when one build takes over ``--budget`` s) and reports the median wall and CPU time of
  :func:`dmgplan.dmg.build.build_dmg` and the process's peak memory (``ru_maxrss``);
- *whole process*: ``dmgplan build TRAY --step S --angle-step A --out FILE``, wall and CPU time
  (user + sys) and peak memory of the process (median of ``--repeat``).

Every process runs a checkout from its source tree (first on ``PYTHONPATH``, in a temporary working
folder; the benchmark refuses a run that imported another checkout). With ``--compare DIR`` every
case also runs on another checkout (e.g. one made with ``git worktree add /tmp/main main``),
alternating with this one so that both see the same load, and the last column says whether the two DMGs are the same (their nodes, edges, arcs and
components as JSON, compared as bytes; the build's own counters and time left out).

Both checkouts keep their compiled byte code in a private folder (``PYTHONPYCACHEPREFIX``, filled
by one unmeasured run), as an installed package has it.

Cases: the bundled trays; ``handle_tray`` (slots, rim, feet); ``fine_tray``, the paper tray cut into
101,120 perturbed triangles (written by ``benchmarks/fine_tray.py`` into a temporary folder); and
``balance`` on a cached 2 mm DMG of the paper tray (whole process only). Run::

    python benchmarks/bench_build.py                       # all cases, markdown table on stdout
    python benchmarks/bench_build.py --quick               # skip the slow cases
    python benchmarks/bench_build.py --compare ../base     # A/B against another checkout
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

CASES = [
    # (tray, step mm, angle step deg, slow)
    ("paper_tray", 20, 20, False),
    ("paper_tray", 10, 10, False),
    ("paper_tray", 5, 5, False),
    ("paper_tray", 2, 5, False),
    ("paper_tray_tall", 5, 5, False),
    ("pybullet_tray", 20, 20, False),
    ("pybullet_tray", 10, 10, False),
    ("pybullet_tray", 5, 5, True),
    ("l_plate", 10, 10, False),
    ("l_plate", 5, 5, False),
    ("handle_tray", 5, 5, True),
    ("fine_tray", 5, 5, True),
]

WORKER = textwrap.dedent(
    """
    import hashlib, json, math, os, resource, statistics, sys, time
    import dmgplan
    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray

    tray, step, angle, repeat, budget = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
    t = Tray.load(tray)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    times, cpus = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        d = build_dmg(t, step / 1000.0, math.radians(angle))
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if times[-1] > budget:
            break
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    graph = [d.positions, d.normals, d.widths, d.arc_start, d.arc_end, d.component, d.point, d.edges, d.lengths,
             d.edge_angles]
    digest = hashlib.sha256(json.dumps([a.tolist() for a in graph]).encode()).hexdigest()[:12]
    print(json.dumps({"time_s": statistics.median(times), "cpu_s": statistics.median(cpus), "runs": len(times),
                      "nodes": d.n_nodes, "edges": d.n_edges, "components": len(set(d.component.tolist())),
                      "base_kb": base, "peak_kb": peak, "digest": digest,
                      "source": os.path.dirname(os.path.dirname(os.path.abspath(dmgplan.__file__)))}))
    """
)

PREPARE = ("import sys; from dmgplan.model.tray import Tray; m = Tray.load(sys.argv[1]).mesh; m.solids(); "
           "m.collision_triangles(); m.face_adjacency")

RUN_CLI = ("import atexit, os, resource, sys; from dmgplan_cli.main import run; sys.argv[0] = 'dmgplan'; "
           "atexit.register(lambda: sys.stderr.write('\\nPEAK_KB %d\\nSOURCE %s\\n' % "
           "(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "
           "os.path.dirname(os.path.dirname(os.path.abspath(sys.modules['dmgplan'].__file__)))))); run()")


def kb_to_mb(kb: int) -> float:
    """``ru_maxrss`` (kB on Linux, bytes on macOS) in MB."""
    return kb / (1024.0 * 1024.0) if sys.platform == "darwin" else kb / 1024.0


def _env(source: Path, cache: Path) -> dict:
    """The environment of one checkout's processes: its source tree first on the path (whatever
    checkout the environment has installed), its DMG cache, and its compiled byte code kept in a
    folder beside that cache (``PYTHONPYCACHEPREFIX``), so that neither checkout recompiles its
    modules in every process (an installed package has its byte code; an environment with
    ``PYTHONDONTWRITEBYTECODE`` would otherwise charge the compilation to every run)."""
    env = dict(os.environ, DMGPLAN_CACHE=str(cache), DMGPLAN_DETERMINISTIC="1",
               PYTHONPYCACHEPREFIX=str(cache.parent / f"pycache-{cache.name}"),
               PYTHONPATH=os.pathsep.join([str(source), str(source / "cli")]))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _check_source(found: str, source: Path) -> None:
    """Refuse a measurement of the wrong checkout (e.g. a source tree ahead of ``PYTHONPATH``)."""
    if Path(found).resolve() != source.resolve():
        raise RuntimeError(f"measured the dmgplan of {found}, not of {source}")


def run_case(tray: str, step: float, angle: float, repeat: int, budget: float, env: dict, cwd: Path) -> dict:
    """Run one in-process case in a fresh interpreter in ``cwd`` (not a checkout: ``python -c`` puts
    the working folder ahead of ``PYTHONPATH``); returns the worker's JSON record."""
    p = subprocess.run([sys.executable, "-c", WORKER, tray, str(step), str(angle), str(repeat), str(budget)],
                       capture_output=True, text=True, timeout=3600, env=env, cwd=cwd)
    if p.returncode != 0:
        raise RuntimeError(f"{tray} {step} mm / {angle} deg failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def run_cli(argv: list[str], env: dict, cwd: Path) -> tuple[float, float, float]:
    """Wall time (s), CPU time (user + sys, s) and peak memory (MB) of one ``dmgplan`` process (run
    in ``cwd``, which must not be a checkout); the checkout it ran is checked against ``env``'s."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN_CLI, *argv], capture_output=True, text=True, env=env, cwd=cwd)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"dmgplan {' '.join(argv)} failed ({p.returncode}): {p.stderr[-800:]}")
    peak = next((int(line.split()[1]) for line in p.stderr.splitlines() if line.startswith("PEAK_KB")), 0)
    found = next((line.split(None, 1)[1] for line in p.stderr.splitlines() if line.startswith("SOURCE ")), "?")
    _check_source(found, Path(env["PYTHONPATH"].split(os.pathsep)[0]))
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), kb_to_mb(peak)


def _tray_ref(tray: str, fine: Path, src: Path) -> str:
    """What to pass for a case's tray: the generated fine tray's path, else the config in the checkout
    ``src``'s own ``trays/`` (a newer config may hold keys an older reader refuses, e.g. ``robot``)."""
    if tray == "fine_tray":
        return str(fine)
    own = src / "trays" / f"{tray}.yaml"
    return str(own) if own.is_file() else tray


def _median(runs: list[tuple]) -> tuple:
    return tuple(statistics.median(r[i] for r in runs) for i in range(len(runs[0])))


def main(argv: list[str] | None = None) -> int:
    """Print the markdown table."""
    ap = argparse.ArgumentParser(description="DMG build benchmark (fresh processes per case)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per case (median reported; one once a run took over 5 budgets); default 3")
    ap.add_argument("--budget", type=float, default=2.0, help="stop repeating an in-process build once one took longer (s)")
    ap.add_argument("--quick", action="store_true", help="skip the slow cases")
    ap.add_argument("--compare", type=Path, default=None, help="another checkout's root, run from source (A/B)")
    ap.add_argument("--only", nargs="*", default=None, help="only these trays (and 'balance')")
    args = ap.parse_args(argv)
    from fine_tray import write_fine_tray
    from tables import print_table

    import dmgplan

    work = Path(tempfile.mkdtemp(prefix="dmgplan-bench-build-"))
    fine = write_fine_tray(work / "fine")
    versions = [("this", ROOT)] + ([("compare", args.compare.resolve())] if args.compare else [])
    caches = {name: work / f"cache-{name}" for name, _ in versions}
    for name, src in versions:  # unmeasured: compiles each checkout's modules into its byte-code folder
        run_cli(["build", "--step", "20", "--angle-step", "20", "--out", "warm.dmg.json", "--quiet"],
                _env(src, caches[name]), work)
    rows = []
    for tray, step, angle, slow in CASES:
        if (slow and args.quick) or (args.only is not None and tray not in args.only):
            continue
        refs = {name: _tray_ref(tray, fine, src) for name, src in versions}
        cli = {name: ["build", refs[name], "--step", str(step), "--angle-step", str(angle), "--out", "out.dmg.json",
                      "--quiet"] for name in refs}
        res: dict = {}
        for name, src in versions:  # prepare the mesh once (unmeasured)
            subprocess.run([sys.executable, "-c", PREPARE, refs[name]], env=_env(src, caches[name]), check=True, cwd=work)
        whole: dict = {name: [] for name, _ in versions}
        for _ in range(args.repeat):
            for name, src in versions:  # alternating, so both see the same load
                if not whole[name] or max(r[0] for r in whole[name]) < 5 * args.budget:
                    whole[name].append(run_cli(cli[name], _env(src, caches[name]), work))
        for name, src in versions:
            res[name] = run_case(refs[name], step, angle, args.repeat, args.budget, _env(src, caches[name]), work)
            _check_source(res[name]["source"], src)
        for name, _ in versions:
            r, (wall, cpu, peak) = res[name], _median(whole[name])
            same = "" if name == "this" or not args.compare else ("yes" if r["digest"] == res["this"]["digest"] else "NO")
            rows.append((f"{tray} {step:g} mm / {angle:g} deg ({name})", r["nodes"], r["edges"], r["components"],
                         f"{r['time_s']:.3f}", f"{r['cpu_s']:.3f}", f"{kb_to_mb(r['peak_kb']):.0f}",
                         f"{wall:.2f}", f"{cpu:.2f}", f"{peak:.0f}", same))
            print(" | ".join(map(str, rows[-1])), file=sys.stderr, flush=True)
    if args.only is None or "balance" in args.only:
        rows += _balance_rows(args, versions, caches, work)
    import numpy

    print(f"dmgplan {dmgplan.__version__}, Python {platform.python_version()}, numpy {numpy.__version__}, "
          f"{platform.machine()}. Time in s, memory in MB; CPU = user + sys.\n")
    print_table("DMG builds, median of fresh processes",
                ["case", "nodes", "edges", "components", "build wall", "build CPU", "build peak", "process wall",
                 "process CPU", "process peak", "same DMG"], rows, align="lrrrrrrrrrr")
    return 0


def _balance_rows(args, versions, caches, work: Path) -> list[tuple]:
    """``dmgplan balance`` on a cached 2 mm / 5 deg DMG of the paper tray, whole process."""
    subprocess.run([sys.executable, "-c", RUN_CLI, "build", "--step", "2", "--angle-step", "5", "--out", "p2.dmg.json",
                    "--quiet"], cwd=work, env=_env(ROOT, caches["this"]), check=True, capture_output=True)
    cli = ["balance", "--dmg", "p2.dmg.json", "--com", "0.05", "0.02", "--mass", "0.25", "--out", "plan.json"]
    runs: dict = {name: [] for name, _ in versions}
    for name, src in versions:
        run_cli(cli, _env(src, caches[name]), work)  # unmeasured: prepares the mesh
    for _ in range(args.repeat):
        for name, src in versions:
            runs[name].append(run_cli(cli, _env(src, caches[name]), work))
            (work / f"plan-{name}.json").write_bytes((work / "plan.json").read_bytes())
    rows = []
    for name, _ in versions:
        wall, cpu, peak = _median(runs[name])
        same = "" if name == "this" else ("yes" if (work / "plan-this.json").read_bytes() ==
                                          (work / f"plan-{name}.json").read_bytes() else "NO")
        rows.append((f"balance on a cached paper tray 2 mm / 5 deg DMG ({name})", "", "", "", "", "", "",
                     f"{wall:.2f}", f"{cpu:.2f}", f"{peak:.0f}", same and f"plan {same}"))
    return rows


if __name__ == "__main__":
    sys.exit(main())
