"""Time of the COM estimate (reading a CSV log and the 3-D Kalman filter) against the log length.

Usage: python benchmarks/bench_estimate.py   (prints a table; CPU time of this process, best of 3)
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from dmgplan.estimation.com import estimate_from_log
from dmgplan.estimation.ftlog import write_log
from dmgplan.estimation.simulate import SensorModel, simulate_tray_log
from dmgplan.model.tray import Tray

SENSOR = SensorModel(noise_force=0.05, noise_torque=0.005)


def main() -> None:
    tray = Tray.load()
    print("| samples | best of 3 (s) |")
    print("|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for n in (1_000, 10_000, 50_000):
            path = write_log(Path(d) / f"log{n}.csv", simulate_tray_log(tray, [0.04, -0.03], 0.3, n, seed=1,
                                                                         sensor=SENSOR))
            best = float("inf")
            for _ in range(3):
                t0 = time.process_time()
                estimate_from_log(path, tray)
                best = min(best, time.process_time() - t0)
            print(f"| {n} | {best:.3f} |")


if __name__ == "__main__":
    main()
