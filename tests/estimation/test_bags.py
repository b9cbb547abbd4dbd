"""COM estimation from ROS bags (dmgplan.estimation.bags, dmgplan.estimation.sensors, dmgplan.estimation.readings; ``estimate BAG``).

The bags are written here with rosbags' own writers (ROS 1, ROS 2 sqlite3, ROS 2 mcap) from the
simulator's wrenches, turned into what sensors mounted at a known pose read with the test's own
formulas; the estimates are checked against the COM the simulator was given.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from support import DMGPLAN
from typer.testing import CliRunner

if os.environ.get("DMGPLAN_REQUIRE_ROS"):
    import rosbags  # noqa: F401 - CI installs the ros extra: the bag tests must run, not skip
else:
    pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from dmgplan.errors import InputError, LogFormatError  # noqa: E402
from dmgplan.estimation.bags import bag_storage, pair_by_stamp, read_bag_log, read_wrench_topics, write_bag  # noqa: E402
from dmgplan.estimation.ftlog import GripperSamples, make_log, read_log, write_log  # noqa: E402
from dmgplan.estimation.sensors import to_grasp  # noqa: E402
from dmgplan.estimation.simulate import SensorModel, simulate_tray_log  # noqa: E402

KINDS = ("rosbag1", "sqlite3", "mcap")
WS = "geometry_msgs/msg/WrenchStamped"
TRUTH = np.array([0.04, -0.03])
NOISE = {"sensor": SensorModel(noise_force=0.05, noise_torque=0.005)}
T1, T2 = "/left/ft/wrench", "/right/ft/wrench"


def rot(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (extrinsic x-y-z, degrees), written out here."""
    a, b, c = np.radians([roll, pitch, yaw])
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


MOUNT = {1: ((0.0, 90.0, 30.0), (0.0, 0.01, 0.045)), 2: ((180.0, 0.0, -45.0), (0.02, 0.0, 0.06))}
"""Each arm's sensor: roll pitch yaw (deg) and origin minus grasp point (m)."""


def sensor_readings(f, tau, rpy, d):
    """What a sensor turned by ``rpy`` with origin ``p + d`` reads: R^T f, R^T (tau_p - d x f)."""
    R = rot(*rpy)
    return f @ R, (tau - np.cross(np.asarray(d), f)) @ R


def write_raw_bag(path: Path, kind: str, streams: dict[str, tuple], other_topic: bool = False) -> Path:
    """A bag with rosbags' writers: ``streams`` = {topic: (stamps ns (N,), force (N, 3), torque (N, 3), frame)}."""
    ros1 = kind == "rosbag1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    T = ts.types
    V, W, H, Tm = (T[n] for n in ("geometry_msgs/msg/Vector3", "geometry_msgs/msg/Wrench", "std_msgs/msg/Header",
                                   "builtin_interfaces/msg/Time"))
    w = Writer1(path) if ros1 else Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP if kind == "mcap"
                                           else StoragePlugin.SQLITE3)
    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    with w:
        if other_topic:
            c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
            w.write(c, 1, ser(T["std_msgs/msg/String"](data="hello"), "std_msgs/msg/String"))
        for topic, (stamps, f, tau, frame) in streams.items():
            c = w.add_connection(topic, WS, typestore=ts)
            for k, ns in enumerate(stamps):
                ns = int(ns)
                hdr = H(**({"seq": k} if ros1 else {}), stamp=Tm(sec=ns // 10**9, nanosec=ns % 10**9),
                        frame_id=frame if isinstance(frame, str) else frame[k])
                msg = T[WS](header=hdr, wrench=W(force=V(x=f[k, 0], y=f[k, 1], z=f[k, 2]),
                                                 torque=V(x=tau[k, 0], y=tau[k, 1], z=tau[k, 2])))
                w.write(c, ns + 10**9, ser(msg, WS))   # record time != header stamp on purpose
    return path


def bag_path(tmp_path: Path, kind: str, name: str = "ft") -> Path:
    return tmp_path / (f"{name}.bag" if kind == "rosbag1" else name)


def mounted_bag(tmp_path, tray, kind, n=300, seed=1, name="ft", extra=None, **kw):
    """Simulated log (truth TRUTH, 0.3 kg) -> sensors mounted as MOUNT -> a bag; returns (path, log)."""
    log = simulate_tray_log(tray, TRUTH, 0.3, n, seed=seed, **NOISE)
    ns = np.round(log.t * 1e9).astype(np.int64)
    streams = {}
    for arm, topic in ((1, T1), (2, T2)):
        rpy, d = MOUNT[arm]
        f, tau = sensor_readings(getattr(log, f"f{arm}"), getattr(log, f"tau{arm}"), rpy, d)
        streams[topic] = (ns, f, tau, f"ft{arm}")
    streams.update(extra or {})
    return write_raw_bag(bag_path(tmp_path, kind, name), kind, streams, **kw), log


def mount_args():
    args = []
    for arm, (rpy, d) in MOUNT.items():
        args += ["--sensor-frame", str(arm), *map(str, rpy), "--sensor-offset", str(arm), *map(str, d)]
    return args


def run(args):
    return CliRunner().invoke(app, [str(a) for a in args])


# ---------------------------------------------------------------------------- sensor mounting
def test_offset_moves_the_torque_by_hand():
    # 1 N straight down at a sensor 0.1 m along +x from the grasp point, no torque at the sensor:
    # about the grasp point tau = d x f = (0.1, 0, 0) x (0, 0, -1) = (0, 0.1, 0)
    log = make_log([0.0], GripperSamples([0, 0, -1.0], [0, 0, 0], [0, 0, 0]), GripperSamples([0, 0, -1.0], [0, 0, 0], [1, 0, 0]))
    out = to_grasp(log, offsets={1: [0.1, 0, 0]})
    np.testing.assert_allclose(out.tau1, [[0.0, 0.1, 0.0]], atol=1e-15)
    np.testing.assert_allclose(out.tau2, [[0.0, 0.0, 0.0]], atol=1e-15)
    # a sensor yawed by 90 deg: its x axis is the tray's y; a reading (1, 0, 0) is (0, 1, 0)
    out = to_grasp(replace(log, f1=np.array([[1.0, 0, 0]])), rotations={1: rot(0, 0, 90)})
    np.testing.assert_allclose(out.f1, [[0.0, 1.0, 0.0]], atol=1e-15)


# ---------------------------------------------------------------------------- decoding and pairing
@pytest.mark.parametrize("kind", KINDS)
def test_decoder_matches_rosbags_deserializer(tmp_path, kind):
    rng = np.random.default_rng(3)
    n = 40
    f, tau = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    stamps = 1_700_000_000 * 10**9 + np.arange(n) * 7_000_001
    frames = ["a" * (k % 5) for k in range(n)]  # frame ids of 0..4 characters: several byte layouts
    p = write_raw_bag(bag_path(tmp_path, kind), kind, {T1: (stamps, f, tau, frames), T2: (stamps, -f, -tau, "b")})
    storage, found, chosen, (w1, w2) = read_wrench_topics(p)
    assert storage == kind and found == {T1: n, T2: n} and chosen == (T1, T2)
    with AnyReader([p]) as r:  # the independent decoding: rosbags' deserializer
        conn = next(c for c in r.connections if c.topic == T1)
        msgs = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(connections=[conn])]
    ref_stamp = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]
    ref_f = [[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in msgs]
    ref_t = [[m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z] for m in msgs]
    np.testing.assert_array_equal(w1.stamp, ref_stamp)
    np.testing.assert_array_equal(w1.force, ref_f)
    np.testing.assert_array_equal(w1.torque, ref_t)
    np.testing.assert_array_equal(w2.force, -f)
    assert w1.frame_ids == sorted(set(frames)) and w2.frame_ids == ["b"]


def test_pairing_by_hand():
    a = np.array([0, 10, 20, 30, 40])
    b = np.array([1, 12, 29, 100])       # 20 has no partner (29 is nearer 30); 100 is too far
    ia, ib = pair_by_stamp(a, b, 3)
    assert ia.tolist() == [0, 1, 3] and ib.tolist() == [0, 1, 2]
    ia, ib = pair_by_stamp(a, b, 1)
    assert ia.tolist() == [0, 3] and ib.tolist() == [0, 2]
    assert pair_by_stamp(a, np.array([], int), 5)[0].size == 0


# ---------------------------------------------------------------------------- estimates against the truth
@pytest.mark.parametrize("kind", KINDS)
def test_turned_and_offset_sensors_estimate_the_truth(tmp_path, tray, kind):
    p, log = mounted_bag(tmp_path, tray, kind)
    res = run(["estimate", p, "--summary", "-q", *mount_args()])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert np.linalg.norm(np.array(d["p_com"][:2]) - TRUTH) < 0.005
    assert d["mass"]["objects_kg"] == pytest.approx(0.3, abs=0.01)
    src = d["source"]
    assert src["storage"] == kind and src["topics"] == {"gripper1": T1, "gripper2": T2}
    assert src["messages"] == {"gripper1": 300, "gripper2": 300} and src["pairs"] == 300
    assert src["unpaired"] == {"gripper1": 0, "gripper2": 0} and src["skew_s"]["max_abs"] == 0.0
    assert src["grasp_points"]["gripper1"] == pytest.approx(tray.start_points()[1].tolist())
    # without the mounting the readings are not the tray's wrench at the grasp points: refused or far off
    res = run(["estimate", p, "--summary", "-q"])
    if res.exit_code == 0:
        assert np.linalg.norm(np.array(json.loads(res.stdout)["p_com"][:2]) - TRUTH) > 0.02
    else:
        assert res.exit_code == 2 and "not horizontal" in res.stderr


def test_bag_log_equals_the_simulated_log(tmp_path, tray):
    p, log = mounted_bag(tmp_path, tray, "sqlite3", n=50)
    rotations = {a: rot(*MOUNT[a][0]) for a in (1, 2)}
    offsets = {a: np.array(MOUNT[a][1]) for a in (1, 2)}
    got, src = read_bag_log(p, log.p1[0], log.p2[0], rotations=rotations, offsets=offsets)
    for name in ("f1", "tau1", "f2", "tau2", "p1", "p2"):
        np.testing.assert_allclose(getattr(got, name), getattr(log, name), atol=1e-12)
    np.testing.assert_allclose(got.t, log.t, atol=1e-9)


def test_unpaired_messages_are_counted_and_skew_reported(tmp_path, tray):
    log = simulate_tray_log(tray, TRUTH, 0.3, 100, seed=2, **NOISE)   # 100 Hz
    ns = np.round(log.t * 1e9).astype(np.int64)
    keep1 = np.setdiff1d(np.arange(100), np.arange(10, 15))          # gripper 1 lost 5 messages
    s2 = ns + 1_000_000                                               # gripper 2 stamps 1 ms late
    s2 = np.concatenate([s2, [5 * 10**9, 6 * 10**9]])                 # and 2 strays far after the end
    f2, t2 = np.vstack([log.f2, log.f2[:2]]), np.vstack([log.tau2, log.tau2[:2]])
    p = write_raw_bag(tmp_path / "gap.bag", "rosbag1", {T1: (ns[keep1], log.f1[keep1], log.tau1[keep1], "a"),
                                                       T2: (s2, f2, t2, "b")})
    res = run(["estimate", p, "--summary", "-q"])
    assert res.exit_code == 0, res.output
    src = json.loads(res.stdout)["source"]
    assert src["messages"] == {"gripper1": 95, "gripper2": 102} and src["pairs"] == 95
    assert src["unpaired"] == {"gripper1": 0, "gripper2": 7}
    assert src["skew_s"]["mean"] == pytest.approx(0.001, abs=1e-9)
    # the pairs carry the right partners: gripper 2's forces of the same instants
    got, _ = read_bag_log(p, log.p1[0], log.p2[0])
    np.testing.assert_allclose(got.f2, log.f2[keep1], atol=1e-12)
    # in a time window, a pair counts by gripper 1's stamp; a message counts as unpaired only when it has no partner
    res = run(["estimate", p, "--summary", "-q", "--time-range", "0.5", "0.9"])
    src = json.loads(res.stdout)["source"]
    assert src["messages"] == {"gripper1": 41, "gripper2": 40}   # gripper 2's stamps: t + 1 ms, t = 0.50 .. 0.89 s
    assert src["pairs"] == 41 and src["unpaired"] == {"gripper1": 0, "gripper2": 0}
    # a max skew below 1 ms pairs nothing
    res = run(["estimate", p, "--max-skew", "0.0005", "-q"])
    assert res.exit_code == 2 and "no message" in res.stderr and "Traceback" not in res.output


def test_time_range_selects_header_stamps(tmp_path, tray):
    p, log = mounted_bag(tmp_path, tray, "mcap", n=200)
    res = run(["estimate", p, "--summary", "-q", "--time-range", "0.5", "1.0", *mount_args()])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    expect = int(np.sum((log.t >= 0.5) & (log.t <= 1.0)))
    assert d["n_samples"] == expect and d["source"]["pairs"] == expect
    assert d["source"]["messages"]["gripper1"] == expect and d["source"]["time_range_s"] == [0.5, 1.0]
    res = run(["estimate", p, "-q", "--time-range", "10", "11"])
    assert res.exit_code == 2 and "time range" in res.stderr


def test_start_nodes_give_the_grasp_points(tmp_path, tray, dmg10):
    n1, n2 = 10, dmg10.n_nodes - 10
    g1, g2 = dmg10.grasp_points[n1], dmg10.grasp_points[n2]
    log = simulate_tray_log(tray, TRUTH, 0.3, 200, p1=g1, p2=g2, seed=4, **NOISE)
    ns = np.round(log.t * 1e9).astype(np.int64)
    p = write_raw_bag(tmp_path / "b", "sqlite3", {T1: (ns, log.f1, log.tau1, "a"), T2: (ns, log.f2, log.tau2, "b")})
    dmg_file = dmg10.save(tmp_path / "d.dmg.json")
    res = run(["estimate", p, "--summary", "-q", "--start", n1, n2, "--dmg", dmg_file])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["source"]["grasp_points"]["gripper2"] == pytest.approx(g2.tolist())
    assert np.linalg.norm(np.array(d["p_com"][:2]) - TRUTH) < 0.005


# ---------------------------------------------------------------------------- topics
@pytest.mark.parametrize("kind", KINDS)
def test_third_wrench_topic_needs_topics(tmp_path, tray, kind):
    n = 100
    third = {"/tool/ft/wrench": (np.arange(n) * 10**7, np.zeros((n, 3)), np.zeros((n, 3)), "tool")}
    p, _ = mounted_bag(tmp_path, tray, kind, n=n, extra=third, other_topic=True)
    res = run(["estimate", p, "-q"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "3 geometry_msgs/msg/WrenchStamped topics" in res.stderr
    for t in (T1, T2, "/tool/ft/wrench"):
        assert t in res.stderr
    res = run(["estimate", p, "--summary", "-q", "--topics", T1, T2, *mount_args()])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert np.linalg.norm(np.array(d["p_com"][:2]) - TRUTH) < 0.01
    assert set(d["source"]["wrench_topics_found"]) == {T1, T2, "/tool/ft/wrench"}   # /chatter is no wrench


def test_missing_topics_exit_2(tmp_path, tray):
    p, _ = mounted_bag(tmp_path, tray, "rosbag1", n=20)
    res = run(["estimate", p, "-q", "--topics", T1, "/nope"])
    assert res.exit_code == 2 and "/nope" in res.stderr and T2 in res.stderr
    one = write_raw_bag(tmp_path / "one", "mcap", {T1: (np.arange(5) * 10**7, np.ones((5, 3)), np.ones((5, 3)), "a")})
    res = run(["estimate", one, "-q"])
    assert res.exit_code == 2 and "1 geometry_msgs/msg/WrenchStamped topics" in res.stderr
    with pytest.raises(InputError, match="two different topics"):
        read_wrench_topics(p, [T1, T1])


# ---------------------------------------------------------------------------- broken input
def _corrupt(path: Path, how: str) -> None:
    data = bytearray(path.read_bytes())
    if how == "truncate":
        path.write_bytes(bytes(data[: len(data) // 2]))
    else:
        data[len(data) // 3: len(data) // 3 + 200] = b"\xff" * 200
        path.write_bytes(bytes(data))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("how", ["truncate", "overwrite"])
def test_corrupted_bag_exits_2(tmp_path, tray, kind, how):
    p, _ = mounted_bag(tmp_path, tray, kind, n=200)
    data_file = p if kind == "rosbag1" else next(f for f in p.iterdir() if f.suffix in (".db3", ".mcap"))
    _corrupt(data_file, how)
    res = run(["estimate", p, "-q"])
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("dmgplan: error:") and res.stderr.count("\n") == 1
    assert "Traceback" not in res.output


def test_not_a_bag_and_csv_with_topics(tmp_path):
    (tmp_path / "empty").mkdir()
    assert bag_storage(tmp_path / "empty") is None and bag_storage(tmp_path / "x.bag") == "rosbag1"
    with pytest.raises(LogFormatError, match="not a ROS bag"):
        read_wrench_topics(tmp_path / "x.bag")
    csv = tmp_path / "log.csv"
    assert run(["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--out", csv, "-q"]).exit_code == 0
    res = run(["estimate", csv, "-q", "--topics", "a", "b"])
    assert res.exit_code == 2 and "topics are for ROS bags" in res.stderr


def test_without_rosbags_one_line_naming_the_extra(tmp_path, tray, monkeypatch):
    p, _ = mounted_bag(tmp_path, tray, "sqlite3", n=10)
    monkeypatch.setitem(sys.modules, "rosbags", None)   # import rosbags -> ImportError
    res = run(["estimate", p, "-q"])
    assert res.exit_code == 2 and "dmgplan[ros]" in res.stderr and res.stderr.count("\n") == 1
    res = run(["simulate", "--com", "0.04", "0", "--format", "mcap", "--out", tmp_path / "m", "-q"])
    assert res.exit_code == 2 and "dmgplan[ros]" in res.stderr


# ---------------------------------------------------------------------------- CSV logs get the same options
def test_csv_sensor_offset_and_time_range(tmp_path, tray):
    log = simulate_tray_log(tray, TRUTH, 0.3, 200, seed=5, **NOISE)
    rpy, d = MOUNT[1]
    f, tau = sensor_readings(log.f1, log.tau1, rpy, d)
    csv = write_log(tmp_path / "m.csv", replace(log, f1=f, tau1=tau))
    res = run(["estimate", csv, "--summary", "-q", "--sensor-frame", 1, *rpy, "--sensor-offset", 1, *d,
               "--time-range", "0", "1.5"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["n_samples"] == int(np.sum(log.t <= 1.5)) and "source" not in out
    assert np.linalg.norm(np.array(out["p_com"][:2]) - TRUTH) < 0.005


# ---------------------------------------------------------------------------- simulate --format, balance --ft-log
@pytest.mark.parametrize("fmt, kind", [("bag1", "rosbag1"), ("bag2", "sqlite3"), ("mcap", "mcap")])
def test_simulate_writes_bags_rosbags_reads(tmp_path, fmt, kind):
    out = tmp_path / ("sim.bag" if fmt == "bag1" else "sim")
    base = ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "120", "--seed", "7",
            "--noise-force", "0.05", "--noise-torque", "0.005"]
    res = run(base + ["--format", fmt, "--out", out, "-q", "--sensor-frame", "2", "0", "0", "90",
                      "--sensor-offset", "2", "0", "0", "0.05"])
    assert res.exit_code == 0, res.output
    assert run(base + ["--out", tmp_path / "sim.csv", "-q"]).exit_code == 0
    csv = read_log(tmp_path / "sim.csv")
    with AnyReader([out]) as r:
        assert {c.topic for c in r.connections} == {"/gripper1/ft_sensor/wrench", "/gripper2/ft_sensor/wrench"}
        c2 = next(c for c in r.connections if c.topic.startswith("/gripper2"))
        m = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(connections=[c2])]
    assert len(m) == 120 and bag_storage(out) == kind
    f = np.array([[x.wrench.force.x, x.wrench.force.y, x.wrench.force.z] for x in m])
    tq = np.array([[x.wrench.torque.x, x.wrench.torque.y, x.wrench.torque.z] for x in m])
    ef, et = sensor_readings(csv.f2, csv.tau2, (0, 0, 90), (0, 0, 0.05))
    np.testing.assert_allclose(f, ef, atol=1e-9)
    np.testing.assert_allclose(tq, et, atol=1e-9)
    res = run(["estimate", out, "--summary", "-q", "--sensor-frame", "2", "0", "0", "90",
               "--sensor-offset", "2", "0", "0", "0.05"])
    assert res.exit_code == 0, res.output
    assert np.linalg.norm(np.array(json.loads(res.stdout)["p_com"][:2]) - TRUTH) < 0.005


def test_simulate_bag_needs_out_and_new_path(tmp_path):
    res = run(["simulate", "--com", "0.04", "0", "--format", "bag2", "-q"])
    assert res.exit_code == 2 and "--out" in res.stderr
    res = run(["simulate", "--com", "0.04", "0", "--format", "bag1", "--out", tmp_path / "x.db3", "-q"])
    assert res.exit_code == 2 and ".bag" in res.stderr
    res = run(["simulate", "--com", "0.04", "0", "--sensor-frame", "1", "0", "0", "90", "-q"])
    assert res.exit_code == 2 and "for bags" in res.stderr
    (tmp_path / "taken").mkdir()
    res = run(["simulate", "--com", "0.04", "0", "--format", "mcap", "--out", tmp_path / "taken", "-q"])
    assert res.exit_code == 2 and "exists" in res.stderr
    with pytest.raises(InputError, match="storage"):
        write_bag(tmp_path / "z", make_log([0.0], GripperSamples([0, 0, -1], 0, [0, 0, 0]), GripperSamples([0, 0, -1], 0, [1, 0, 0])), "zip")


def test_balance_ft_log_from_a_bag(tmp_path, tray, dmg10):
    p, _ = mounted_bag(tmp_path, tray, "sqlite3", n=200, seed=8)
    plain = tmp_path / "plain"
    log = simulate_tray_log(tray, TRUTH, 0.3, 200, seed=8, **NOISE)
    ns = np.round(log.t * 1e9).astype(np.int64)
    write_raw_bag(plain, "mcap", {T1: (ns, log.f1, log.tau1, "a"), T2: (ns, log.f2, log.tau2, "b")})
    res = run(["balance", "--ft-log", plain, "--dmg", dmg10.save(tmp_path / "d.json"), "-q", "--topics", T1, T2])
    assert res.exit_code == 0, res.output
    plan = json.loads(res.stdout)
    assert np.linalg.norm(np.array(plan["estimate"]["p_com"][:2]) - TRUTH) < 0.005
    assert plan["estimate"]["bag"]["pairs"] == 200
    from dmgplan.io.validate import validate_document

    validate_document(plan)


def test_cli_bag_as_subprocess(tmp_path):
    cmd = [DMGPLAN]
    out = tmp_path / "sim.bag"
    sim = subprocess.run(cmd + ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "150",
                                "--seed", "1", "--format", "bag1", "--out", str(out), "-q"],
                         capture_output=True, text=True, timeout=120)
    assert sim.returncode == 0, sim.stderr
    est = subprocess.run(cmd + ["estimate", str(out), "--summary"], capture_output=True, text=True, timeout=120)
    assert est.returncode == 0, est.stderr
    d = json.loads(est.stdout)
    assert np.linalg.norm(np.array(d["p_com"][:2]) - TRUTH) < 0.005 and d["source"]["storage"] == "rosbag1"
    assert "150 pairs" in est.stderr
    from dmgplan.io.validate import validate_document

    validate_document(d)
