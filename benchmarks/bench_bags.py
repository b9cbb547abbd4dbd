"""Benchmark of the ROS bag input of ``dmgplan estimate``, printed as markdown.

1. **Estimation error**: 10 simulated bags of each kind (ROS 1 ``.bag``, ROS 2 sqlite3, ROS 2 mcap),
   each with its own random COM (footprint of the paper tray), objects' mass (0.2-0.35 kg), sensor
   orientation and offset (up to 6 cm) per arm, 200 samples at 100 Hz with the paper's noise (0.05 N,
   0.005 N m). Written by ``dmgplan.estimation.bags.write_bag`` (rosbags' writers), read back and estimated by
   ``dmgplan.estimation.readings.estimate_from_readings`` with the same sensor frames and offsets; the error is
   the distance in x-y (mm) to the COM the simulator was given (z is unobservable on a level tray).
2. **Read time** of a 60 s, 1 kHz two-topic bag (120,000 WrenchStamped messages) of each kind:
   ``dmgplan.estimation.bags.read_bag_log`` (open, decode, pair, move to the grasp points), best and median of
   ``--repeat`` runs; target < 2 s. For comparison, rosbags' own per-message deserializer over the
   same messages.

Usage::

    python benchmarks/bench_bags.py [--repeat 3] [--bags 10]

Timings depend on the machine and its load (printed).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

KINDS = ("rosbag1", "sqlite3", "mcap")


def _path(d: Path, kind: str, name: str) -> Path:
    return d / (f"{name}.bag" if kind == "rosbag1" else name)


def errors_table(d: Path, n_bags: int) -> str:
    from scipy.spatial.transform import Rotation

    from dmgplan.estimation.bags import write_bag
    from dmgplan.estimation.readings import ReadingOptions, estimate_from_readings
    from dmgplan.estimation.simulate import SensorModel, simulate_tray_log
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    rows = []
    for kind in KINDS:
        rng = np.random.default_rng(14)
        err, mass_err, secs = [], [], []
        for k in range(n_bags):
            com = np.array([rng.uniform(-0.08, 0.10), rng.uniform(-0.07, 0.07)])
            m = float(rng.uniform(0.2, 0.35))
            rot = {a: Rotation.from_euler("xyz", rng.uniform(-180, 180, 3), degrees=True).as_matrix() for a in (1, 2)}
            off = {a: rng.uniform(-0.06, 0.06, 3) for a in (1, 2)}
            log = simulate_tray_log(tray, com, m, 200, sensor=SensorModel(noise_force=0.05, noise_torque=0.005), seed=100 + k)
            p = write_bag(_path(d, kind, f"err_{kind}_{k}"), log, kind, rotations=rot, offsets=off)
            t0 = time.perf_counter()
            est, src = estimate_from_readings(p, tray, reading=ReadingOptions(rotations=rot, offsets=off))
            secs.append(time.perf_counter() - t0)
            assert src["pairs"] == 200 and src["unpaired"] == {"gripper1": 0, "gripper2": 0}
            err.append(float(np.linalg.norm(est.p_com[:2] - com)) * 1e3)
            mass_err.append(abs(float(est.mass_objects) - m))
        rows.append(f"| {kind} | {n_bags} | {np.mean(err):.2f} | {np.median(err):.2f} | {np.max(err):.2f} | "
                    f"{np.max(mass_err) * 1e3:.1f} | {statistics.median(secs) * 1e3:.0f} |")
    head = ("| bag kind | bags | mean x-y error (mm) | median (mm) | max (mm) | max mass error (g) | read + estimate (ms) |\n"
            "|---|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(rows)


def big_bag(d: Path, kind: str, seconds: float = 60.0, rate: float = 1000.0) -> Path:
    """Two topics at ``rate`` Hz for ``seconds``; gripper 2's stamps 0.3 ms after gripper 1's."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    ros1 = kind == "rosbag1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    T = ts.types
    V, W, H, Tm = (T[n] for n in ("geometry_msgs/msg/Vector3", "geometry_msgs/msg/Wrench", "std_msgs/msg/Header",
                                   "builtin_interfaces/msg/Time"))
    WS = "geometry_msgs/msg/WrenchStamped"
    path = _path(d, kind, f"big_{kind}")
    w = Writer1(path) if ros1 else Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP if kind == "mcap"
                                           else StoragePlugin.SQLITE3)
    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    n = int(seconds * rate)
    rng = np.random.default_rng(0)
    f = rng.normal([0, 0, -2.4], 0.05, (2, n, 3))
    with w:
        conns = [w.add_connection(f"/gripper{a}/ft_sensor/wrench", WS, typestore=ts) for a in (1, 2)]
        for k in range(n):
            for a in (0, 1):
                ns = 1_700_000_000_000_000_000 + int(k * 1e9 / rate) + a * 300_000
                hdr = H(**({"seq": k} if ros1 else {}), stamp=Tm(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=f"ft{a + 1}")
                msg = T[WS](header=hdr, wrench=W(force=V(x=f[a, k, 0], y=f[a, k, 1], z=f[a, k, 2]),
                                                 torque=V(x=0.01, y=0.02, z=0.0)))
                w.write(conns[a], ns, ser(msg, WS))
    return path


def read_table(d: Path, repeat: int) -> str:
    from rosbags.highlevel import AnyReader

    from dmgplan.estimation.bags import read_bag_log

    rows = []
    for kind in KINDS:
        t0 = time.perf_counter()
        p = big_bag(d, kind)
        write_s = time.perf_counter() - t0
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            log, src = read_bag_log(p, [-0.13, 0, 0.0025], [0.15, 0, 0.0025])
            times.append(time.perf_counter() - t0)
        assert src.pairs == 60000
        t0 = time.perf_counter()
        with AnyReader([p]) as r:
            for c, _, raw in r.messages(connections=r.connections):
                r.deserialize(raw, c.msgtype)
        deser = time.perf_counter() - t0
        size = sum(f.stat().st_size for f in ([p] if p.is_file() else p.iterdir())) / 2**20
        rows.append(f"| {kind} | {src.messages[0] + src.messages[1]} | {src.pairs} | {size:.1f} | {min(times):.2f} | "
                    f"{statistics.median(times):.2f} | {deser:.2f} | {write_s:.1f} |")
    head = ("| bag kind | messages | pairs | size (MiB) | read_bag_log best (s) | median (s) | "
            "rosbags deserialize loop (s) | writing it (s) |\n|---|---|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bags", type=int, default=10)
    args = ap.parse_args(argv)
    try:
        import rosbags  # noqa: F401
    except ImportError:
        print("bench_bags: needs the ros extra: pip install 'dmgplan[ros]'", file=sys.stderr)
        return 2
    print(f"# ROS bag input (load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs)\n")
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        print(f"## Estimation error, {args.bags} simulated bags per kind (turned and offset sensors)\n")
        print(errors_table(d, args.bags))
        print("\n## Reading a 60 s, 1 kHz two-topic bag (target < 2 s)\n")
        print(read_table(d, args.repeat))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
