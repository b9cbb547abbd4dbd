"""Benchmark of the DMG build: time and peak memory per tray and resolution (a table, not a test).

Each case runs in a fresh Python process (so that memory peaks and caches do not leak from one case
to the next): it imports dmgplan, loads the tray, records the process's peak resident memory
(``ru_maxrss``), builds the DMG ``--repeat`` times (fewer when one build takes over ``--budget`` s)
and reports the median time, the node / edge counts and the peak memory after the builds. Time is
wall-clock time of :func:`dmgplan.dmg.build.build_dmg` only (no import, no mesh loading). Run::

    python benchmarks/bench_build.py            # all cases, markdown table on stdout
    python benchmarks/bench_build.py --quick    # skip the slow 5 mm builds of the walled and L trays

Target: the paper tray at 5 mm / 5 deg under 1 s on a 2-core machine and under 200 MB.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import textwrap

CASES = [
    # (tray, step mm, angle step deg, slow)
    ("paper_tray", 20, 20, False),
    ("paper_tray", 10, 10, False),
    ("paper_tray", 5, 5, False),
    ("paper_tray_tall", 5, 5, False),
    ("pybullet_tray", 20, 20, False),
    ("pybullet_tray", 10, 10, False),
    ("pybullet_tray", 5, 5, True),
    ("l_plate", 10, 10, False),
    ("l_plate", 5, 5, True),
]

WORKER = textwrap.dedent(
    """
    import json, math, resource, statistics, sys, time
    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray

    tray, step, angle, repeat, budget = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
    t = Tray.load(tray)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        d = build_dmg(t, step / 1000.0, math.radians(angle))
        times.append(time.perf_counter() - t0)
        if times[-1] > budget:
            break
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"time_s": statistics.median(times), "runs": len(times), "nodes": d.n_nodes, "edges": d.n_edges,
                      "components": len(set(d.component.tolist())), "points": d.meta["build"]["points"],
                      "fcl_checks": d.meta["build"]["fcl_checks"], "base_kb": base, "peak_kb": peak}))
    """
)


def kb_to_mb(kb: int) -> float:
    """``ru_maxrss`` (kB on Linux, bytes on macOS) in MB."""
    return kb / (1024.0 * 1024.0) if sys.platform == "darwin" else kb / 1024.0


def run_case(tray: str, step: float, angle: float, repeat: int, budget: float) -> dict:
    """Run one case in a fresh interpreter; returns the worker's JSON record."""
    p = subprocess.run([sys.executable, "-c", WORKER, tray, str(step), str(angle), str(repeat), str(budget)],
                       capture_output=True, text=True, timeout=3600)
    if p.returncode != 0:
        raise RuntimeError(f"{tray} {step} mm / {angle} deg failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    """Print the markdown table; exit code 1 if the paper-tray target is missed (with ``--check``)."""
    ap = argparse.ArgumentParser(description="DMG build benchmark (fresh process per case)")
    ap.add_argument("--repeat", type=int, default=3, help="builds per case (median reported); default 3")
    ap.add_argument("--budget", type=float, default=2.0, help="stop repeating a case once one build took longer (s)")
    ap.add_argument("--quick", action="store_true", help="skip the slow cases")
    ap.add_argument("--check", action="store_true", help="exit 1 when the paper tray 5 mm / 5 deg target is missed")
    args = ap.parse_args(argv)

    import numpy
    import trimesh

    import dmgplan

    print(f"dmgplan {dmgplan.__version__}, Python {platform.python_version()}, numpy {numpy.__version__}, "
          f"trimesh {trimesh.__version__}, {platform.machine()}, {os.cpu_count()} CPU(s)\n")
    print("| tray | step | angle step | nodes | edges | components | build time (s) | peak RSS (MB) | RSS added by the build (MB) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    ok, note = True, ""
    for tray, step, angle, slow in CASES:
        if slow and args.quick:
            continue
        r = run_case(tray, step, angle, args.repeat, args.budget)
        peak, added = kb_to_mb(r["peak_kb"]), kb_to_mb(r["peak_kb"] - r["base_kb"])
        runs = "" if r["runs"] > 1 else " (1 run)"
        print(f"| {tray} | {step:g} mm | {angle:g} deg | {r['nodes']} | {r['edges']} | {r['components']} | "
              f"{r['time_s']:.3f}{runs} | {peak:.0f} | {added:.0f} |", flush=True)
        if (tray, step, angle) == ("paper_tray", 5, 5):
            target = (r["time_s"] < 1.0, peak < 200.0)
            ok = all(target)
            note = (f"\ntarget, paper tray 5 mm / 5 deg: time {r['time_s']:.3f} s < 1 s: {'yes' if target[0] else 'NO'}; "
                    f"peak {peak:.0f} MB < 200 MB: {'yes' if target[1] else 'NO'}")
    print(note)
    return 0 if (ok or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
