"""Time of ``dmgplan joints`` on the README's main plan at the bundled YuMi's default tray pose, as markdown.

Makes the plan (``dmgplan balance --com 0.05 0.02 --mass 0.25``), then times:

- in process: :func:`dmgplan.robot.joints.plan_joints` on it (the first call loads the URDF and
  imports pinocchio; later calls of a process reuse nothing but the import), and its IK time per
  sample;
- whole process: ``dmgplan joints plan.json --out joints.json`` as a subprocess.

Usage::

    python benchmarks/bench_joints.py [--repeat 5]

Timings depend on the machine's load (printed).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DMGPLAN = str(Path(sys.executable).parent / "dmgplan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        plan = Path(tmp) / "plan.json"
        subprocess.run([DMGPLAN, "balance", "--com", "0.05", "0.02", "--mass", "0.25",
                        "--out", str(plan), "-q"], check=True)
        code = ("import json, time; t0 = time.perf_counter(); c0 = time.process_time(); "
                "from dmgplan.robot.joints import plan_joints; "
                f"r = plan_joints(json.load(open({str(plan)!r}))); "
                "print(time.perf_counter() - t0, r.stats['ik_time_s'], r.stats['ik_per_sample_time_s'], len(r), "
                "time.process_time() - c0)")
        inproc, ik, per, cpu, whole_cpu = [], [], [], [], []
        for _ in range(args.repeat):
            out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.split()
            inproc.append(float(out[0]))
            ik.append(float(out[1]))
            per.append(float(out[2]))
            n = int(out[3])
            cpu.append(float(out[4]))
        whole = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run([DMGPLAN, "joints", str(plan), "--out", str(Path(tmp) / "j.json"), "-q"], check=True)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            whole.append(time.perf_counter() - t0)
            whole_cpu.append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
    print(f"## dmgplan joints, README main plan, default tray pose ({n} samples; load {os.getloadavg()[0]:.1f})\n")
    print("| quantity | median | min |\n|---|---|---|")
    print(f"| in process, first call (imports pinocchio, loads the URDF) | {statistics.median(inproc):.3f} s | {min(inproc):.3f} s |")
    print(f"| of which IK | {statistics.median(ik):.3f} s | {min(ik):.3f} s |")
    print(f"| IK per sample | {1e3 * statistics.median(per):.2f} ms | {1e3 * min(per):.2f} ms |")
    print(f"| in process, CPU time | {statistics.median(cpu):.3f} s | {min(cpu):.3f} s |")
    print(f"| whole process (dmgplan joints plan.json --out joints.json) | {statistics.median(whole):.3f} s | {min(whole):.3f} s |")
    print(f"| whole process, CPU time | {statistics.median(whole_cpu):.3f} s | {min(whole_cpu):.3f} s |")


if __name__ == "__main__":
    main()
