"""Force-torque readings from ROS bags: ROS 1 ``.bag`` files and ROS 2 bag folders (sqlite3 or mcap).

Reads, and writes, ``geometry_msgs/WrenchStamped`` messages with the ``rosbags`` library (the
``ros`` extra: ``pip install 'dmgplan[ros]'``), which needs no ROS installation.

Each of the two topics holds one gripper's sensor: the wrench the tray exerts on that gripper, in
the sensor's own axes, the torque about the sensor origin (docs/estimation.md). Reading:

1. the header stamps (s) and wrenches of both topics are decoded (a vectorised decoder for the
   plain little-endian layouts, ``rosbags``' deserializer for anything else);
2. the two topics are **paired by header stamp**: message ``i`` of topic 1 and ``j`` of topic 2 pair
   when each is the other's nearest in time and they are at most ``max_skew`` apart; messages left
   over are counted, per topic, in :class:`BagSource`;
3. pairs whose time (the stamp of gripper 1's message) lies outside ``time_range`` are dropped;
4. the wrenches are moved into the tray frame at the grasp points (:func:`dmgplan.estimation.sensors.to_grasp`)
   and returned as a :class:`dmgplan.estimation.ftlog.FtLog` with constant grasp points.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import InputError, LogFormatError
from dmgplan.estimation.ftlog import FtLog, GripperSamples, make_log
from dmgplan.estimation.sensors import to_grasp, to_sensor

ROS_HINT = "pip install 'dmgplan[ros]'"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
STORAGES = ("rosbag1", "sqlite3", "mcap")
"""Bag kinds: a ROS 1 ``.bag`` file, a ROS 2 folder with sqlite3 (``.db3``) or mcap storage."""

FORMATS = {"bag1": "rosbag1", "bag2": "sqlite3", "mcap": "mcap"}
"""``dmgplan simulate --format`` names of the bag kinds."""

DEFAULT_TOPICS = ("/gripper1/ft_sensor/wrench", "/gripper2/ft_sensor/wrench")
DEFAULT_MAX_SKEW = 0.005
"""Largest stamp difference (s) of two paired messages."""


def require_rosbags():
    """Import ``rosbags`` or raise :class:`InputError` naming the extra."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise InputError(f"reading or writing ROS bags needs the rosbags library, which is not installed: {ROS_HINT}") from None


def bag_storage(path: str | os.PathLike) -> str | None:
    """The kind of bag at ``path`` (one of :data:`STORAGES`), or None when it is not a bag.

    A ``.bag`` file is ROS 1; a folder (or a ``.db3`` / ``.mcap`` file in one) with a
    ``metadata.yaml`` is ROS 2, its storage read from the metadata (else from the file names).
    """
    p = Path(path)
    if p.suffix.lower() == ".bag":
        return "rosbag1"
    if p.suffix.lower() in (".db3", ".mcap") and p.is_file():
        p = p.parent
    if not p.is_dir():
        return None
    meta = p / "metadata.yaml"
    if meta.is_file():
        import yaml

        try:
            info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
        except (yaml.YAMLError, UnicodeDecodeError, AttributeError):
            info = {}
        ident = str(info.get("storage_identifier", "")).lower() if isinstance(info, dict) else ""
        if ident in ("sqlite3", "mcap"):
            return ident
    if any(p.glob("*.mcap")):
        return "mcap"
    if any(p.glob("*.db3")) or meta.is_file():
        return "sqlite3"
    return None


def _bag_root(path: Path) -> Path:
    """The path rosbags opens: the folder of a ROS 2 bag, the file of a ROS 1 bag."""
    return path.parent if path.suffix.lower() in (".db3", ".mcap") and path.is_file() else path


# ---------------------------------------------------------------------------- decoding
@dataclass(frozen=True)
class Wrenches:
    """Decoded ``WrenchStamped`` messages of one topic, in stamp order.

    Attributes
    ----------
    stamp : ndarray of int64, shape (N,)
        Header stamps (ns).
    force, torque : ndarray, shape (N, 3)
        As in the message (N, N m; sensor axes, torque about the sensor origin).
    frame_ids : list of str
        The distinct header frame ids.
    """

    stamp: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    frame_ids: list[str]


def _decode_fixed(block: np.ndarray, ros2: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]] | None:
    """Decode messages of one byte length, stacked (n, L) uint8; None when the layout does not fit.

    ROS 2 (CDR, little endian): 4-byte encapsulation ``00 01 00 00``, sec int32, nanosec uint32,
    frame_id (uint32 length with the NUL, bytes), padding to 8 (from byte 4), 6 float64.
    ROS 1: seq uint32, sec uint32, nsec uint32, frame_id (uint32 length, bytes), 6 float64.
    """
    n, L = block.shape
    if L < 16:
        return None
    slen = block[:, 12:16].copy().view("<u4").reshape(-1)
    if np.any(slen != slen[0]):
        return None
    s = int(slen[0])
    start = 4 + 8 * math.ceil((12 + s) / 8) if ros2 else 16 + s
    if start + 48 != L:
        return None
    if ros2 and np.any(block[:, :2] != np.array([0, 1], np.uint8)):
        return None
    sec = block[:, 4:8].copy().view("<i4" if ros2 else "<u4").reshape(-1).astype(np.int64)
    nsec = block[:, 8:12].copy().view("<u4").reshape(-1).astype(np.int64)
    w = block[:, start:start + 48].copy().view("<f8").reshape(n, 6)
    names = {bytes(r).rstrip(b"\0").decode("utf-8", "replace") for r in np.unique(block[:, 16:16 + s], axis=0)}
    return sec * 1_000_000_000 + nsec, w[:, :3], w[:, 3:], sorted(names)


def _decode(raws: list[bytes], ros2: bool, deserialize) -> Wrenches:
    """Decode a topic's raw messages: vectorised per byte length, ``deserialize`` for the rest."""
    n = len(raws)
    stamp, wrench = np.zeros(n, np.int64), np.zeros((n, 6))
    names: set[str] = set()
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=n)
    for L in np.unique(lengths):
        idx = np.flatnonzero(lengths == L)
        block = np.frombuffer(b"".join(raws[i] for i in idx), dtype=np.uint8).reshape(len(idx), int(L))
        got = _decode_fixed(block, ros2)
        if got is None:
            for i in idx:
                m = deserialize(raws[i])
                stamp[i] = int(m.header.stamp.sec) * 1_000_000_000 + int(getattr(m.header.stamp, "nanosec", 0) or
                                                                          getattr(m.header.stamp, "nsec", 0))
                f, t = m.wrench.force, m.wrench.torque
                wrench[i] = (f.x, f.y, f.z, t.x, t.y, t.z)
                names.add(m.header.frame_id)
        else:
            stamp[idx], wrench[idx, :3], wrench[idx, 3:], ids = got
            names.update(ids)
    order = np.argsort(stamp, kind="stable")
    return Wrenches(stamp[order], wrench[order, :3], wrench[order, 3:], sorted(names))


# ---------------------------------------------------------------------------- reading
def _choose_topics(found: dict[str, int], topics: Sequence[str] | None, source: str) -> tuple[str, str]:
    """The two topics to use: ``topics`` (checked), or the bag's only two WrenchStamped topics."""
    listing = ", ".join(f"{t} ({n} messages)" for t, n in found.items()) or "none"
    if topics is not None:
        topics = tuple(topics)
        if len(topics) != 2 or topics[0] == topics[1]:
            raise InputError(f"expected two different topics (gripper 1, gripper 2), got {list(topics)}", param="topics")
        missing = [t for t in topics if t not in found]
        if missing:
            raise InputError(f"{source}: topic {missing[0]} is not a {WRENCH_TYPE} topic of the bag; "
                             f"its WrenchStamped topics: {listing}", param="topics")
        return topics[0], topics[1]
    if len(found) != 2:
        raise InputError(f"{source}: the bag has {len(found)} {WRENCH_TYPE} topics ({listing}); "
                         "name gripper 1's and gripper 2's", param="topics")
    a, b = sorted(found)
    return a, b


def read_wrench_topics(path: str | os.PathLike, topics: Sequence[str] | None = None
                       ) -> tuple[str, dict[str, int], tuple[str, str], tuple[Wrenches, Wrenches]]:
    """Read the two sensors' topics of a bag.

    Parameters
    ----------
    path : path-like
        A ROS 1 ``.bag`` file or a ROS 2 bag folder.
    topics : (str, str), optional
        Gripper 1's and gripper 2's topic; default the bag's two WrenchStamped topics, in name
        order, when it has exactly two.

    Returns
    -------
    storage : str
        One of :data:`STORAGES`.
    found : dict {topic: message count}
        Every WrenchStamped topic of the bag.
    chosen : (str, str)
    readings : (Wrenches, Wrenches)

    Raises
    ------
    InputError
        rosbags missing; not a bag; a corrupted bag (:class:`LogFormatError`); topics missing, or
        not exactly two WrenchStamped topics when ``topics`` is None.
    """
    require_rosbags()
    path = Path(path)
    storage = bag_storage(path)
    if storage is None or not path.exists():
        raise LogFormatError(f"{path}: not a ROS bag (a ROS 1 .bag file or a ROS 2 bag folder with metadata.yaml)")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        with AnyReader([_bag_root(path)], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            conns = [c for c in reader.connections if c.msgtype == WRENCH_TYPE]
            found: dict[str, int] = {}
            for c in conns:
                found[c.topic] = found.get(c.topic, 0) + int(c.msgcount)
            chosen = _choose_topics(found, topics, str(path))
            out = []
            for topic in chosen:
                cs = [c for c in conns if c.topic == topic]
                raws = [bytes(raw) for _, _, raw in reader.messages(connections=cs)]
                out.append(_decode(raws, reader.is2, lambda r: reader.deserialize(r, WRENCH_TYPE)))
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags, sqlite3, struct, lz4 ... each fail their own way on a broken bag
        raise LogFormatError(f"{path}: cannot read the {storage} bag ({type(exc).__name__}: {exc}); "
                             "is it complete (recording finished, not truncated)?") from None
    return storage, found, chosen, (out[0], out[1])


def pair_by_stamp(a: np.ndarray, b: np.ndarray, max_skew: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(i, j)`` of mutually nearest stamps at most ``max_skew`` apart.

    Parameters
    ----------
    a, b : ndarray of int64, shape (N,), (M,)
        Sorted stamps (ns).
    max_skew : int
        Largest ``|b_j - a_i|`` (ns).

    Returns
    -------
    ia, ib : ndarray of int, shape (K,)
        ``a[ia[k]]`` pairs with ``b[ib[k]]``; each index at most once, increasing.
    """
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, int), np.zeros(0, int)

    def nearest(x, y):  # index in y of the nearest of each x (ties: the earlier)
        j = np.clip(np.searchsorted(y, x), 1, len(y) - 1) if len(y) > 1 else np.zeros(len(x), int)
        if len(y) == 1:
            return j
        left = np.abs(x - y[j - 1]) <= np.abs(y[j] - x)
        return np.where(left, j - 1, j)

    nb, na = nearest(a, b), nearest(b, a)
    ia = np.arange(len(a))
    ok = (na[nb] == ia) & (np.abs(b[nb] - a) <= max_skew)
    return ia[ok], nb[ok]


@dataclass(frozen=True)
class BagSource:
    """Where a bag log came from and how its messages were paired (the ``source`` block of the JSON)."""

    path: str
    storage: str
    topics: tuple[str, str]
    wrench_topics: dict[str, int]
    messages: tuple[int, int]
    """Messages of each topic whose stamp is in the time range."""
    pairs: int
    """Pairs whose time (gripper 1's stamp) is in the time range."""
    unpaired: tuple[int, int]
    """Messages of each topic in the time range that have no partner."""
    skew: dict[str, float]
    max_skew: float
    time_range: tuple[float, float] | None
    frame_ids: tuple[list[str], list[str]]
    grasp_points: tuple[list[float], list[float]] = field(default=((), ()))

    def to_dict(self) -> dict[str, Any]:
        """JSON form (s, m)."""
        return {
            "path": self.path, "storage": self.storage,
            "topics": {"gripper1": self.topics[0], "gripper2": self.topics[1]},
            "wrench_topics_found": self.wrench_topics,
            "frame_ids": {"gripper1": self.frame_ids[0], "gripper2": self.frame_ids[1]},
            "messages": {"gripper1": self.messages[0], "gripper2": self.messages[1]},
            "pairs": self.pairs,
            "unpaired": {"gripper1": self.unpaired[0], "gripper2": self.unpaired[1]},
            "skew_s": self.skew, "max_skew_s": self.max_skew,
            "time_range_s": None if self.time_range is None else list(self.time_range),
            "grasp_points": {"gripper1": list(self.grasp_points[0]), "gripper2": list(self.grasp_points[1])},
        }


def _window(t: np.ndarray, time_range) -> np.ndarray:
    """Mask of ``t`` inside ``[t0, t1]``, all True when ``time_range`` is None."""
    if time_range is None:
        return np.ones(len(t), bool)
    return (t >= time_range[0]) & (t <= time_range[1])


def _check_options(max_skew: float, time_range) -> tuple[float, float] | None:
    if not (math.isfinite(max_skew) and max_skew >= 0):
        raise InputError(f"max skew must be a finite number of seconds >= 0, got {max_skew}", param="max_skew")
    if time_range is None:
        return None
    t0, t1 = (float(v) for v in time_range)
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 <= t1):
        raise InputError(f"time range: expected T0 <= T1 (s), got {t0:g} {t1:g}", param="time_range")
    return t0, t1


def read_bag_log(path: str | os.PathLike, p1, p2, *, topics: Sequence[str] | None = None,
                 max_skew: float = DEFAULT_MAX_SKEW, time_range: tuple[float, float] | None = None,
                 rotations: Mapping[int, np.ndarray] | None = None,
                 offsets: Mapping[int, np.ndarray] | None = None) -> tuple[FtLog, BagSource]:
    """A force-torque log from a bag's two WrenchStamped topics (module docstring, steps 1-4).

    Parameters
    ----------
    path : path-like
        ROS 1 ``.bag`` file or ROS 2 bag folder.
    p1, p2 : array_like, shape (3,)
        Grasp points of gripper 1 and 2 (m, tray frame); bags carry none.
    topics : (str, str), optional
        See :func:`read_wrench_topics`.
    max_skew : float
        Largest stamp difference of a pair (s).
    time_range : (float, float), optional
        Keep the pairs whose time (gripper 1's stamp, s) is in ``[t0, t1]``.
    rotations, offsets : mapping {arm: ...}, optional
        Sensor frames and offsets (:func:`dmgplan.estimation.sensors.to_grasp`).

    Returns
    -------
    log : FtLog
        One sample per pair; ``t`` = gripper 1's header stamp (s).
    source : BagSource
        Message counts and pairing statistics, within ``time_range``.

    Raises
    ------
    InputError
        See :func:`read_wrench_topics`; bad options; no pair in the window.
    """
    time_range = _check_options(float(max_skew), time_range)
    storage, found, chosen, (w1, w2) = read_wrench_topics(path, topics)
    ia, ib = pair_by_stamp(w1.stamp, w2.stamp, int(round(max_skew * 1e9)))
    s1, s2 = w1.stamp / 1e9, w2.stamp / 1e9     # division: 500000000 ns is 0.5 s exactly
    in1, in2 = _window(s1, time_range), _window(s2, time_range)
    lone1, lone2 = in1.copy(), in2.copy()       # messages in the window without a partner at all
    lone1[ia], lone2[ib] = False, False
    keep = in1[ia]
    ia, ib = ia[keep], ib[keep]
    n1, n2 = int(in1.sum()), int(in2.sum())
    if len(ia) == 0:
        raise InputError(f"{path}: no message of {chosen[0]} has one of {chosen[1]} within {max_skew * 1e3:g} ms"
                         + ("" if time_range is None else f" in the time range {time_range[0]:g}..{time_range[1]:g} s")
                         + f" ({n1} and {n2} messages); raise the max skew or check the stamps", param="max_skew")
    skew = (w2.stamp[ib] - w1.stamp[ia]) / 1e9
    P1, P2 = (np.asarray(p, float).reshape(3) for p in (p1, p2))
    raw = make_log(s1[ia], GripperSamples(w1.force[ia], w1.torque[ia], P1), GripperSamples(w2.force[ib], w2.torque[ib], P2),
                   source=str(path))
    info = BagSource(
        path=str(path), storage=storage, topics=chosen, wrench_topics=found, messages=(n1, n2), pairs=len(ia),
        unpaired=(int(lone1.sum()), int(lone2.sum())),
        skew={"mean": float(skew.mean()), "std": float(skew.std()), "max_abs": float(np.abs(skew).max())},
        max_skew=float(max_skew), time_range=time_range, frame_ids=(w1.frame_ids, w2.frame_ids),
        grasp_points=(P1.tolist(), P2.tolist()),
    )
    return to_grasp(raw, rotations, offsets), info


# ---------------------------------------------------------------------------- writing
def write_bag(path: str | os.PathLike, log: FtLog, storage: str, *, topics: Sequence[str] = DEFAULT_TOPICS,
              rotations: Mapping[int, np.ndarray] | None = None, offsets: Mapping[int, np.ndarray] | None = None,
              frame_ids: Sequence[str] = ("gripper1_ft", "gripper2_ft")) -> Path:
    """Write a log as two WrenchStamped topics of a new bag (what ``dmgplan simulate --format`` does).

    Parameters
    ----------
    path : path-like
        The ``.bag`` file (``rosbag1``) or the bag folder (``sqlite3``, ``mcap``); must not exist.
    log : FtLog
        Wrenches in the tray frame about the grasp points; header stamps and record times = ``t``.
    storage : str
        One of :data:`STORAGES`.
    topics : (str, str)
        Gripper 1's and gripper 2's topic.
    rotations, offsets : mapping, optional
        The sensors' mounting: the messages hold what such sensors read (:func:`dmgplan.estimation.sensors.to_sensor`).
    frame_ids : (str, str)
        Header frame ids.

    Raises
    ------
    InputError
        rosbags missing, an unknown storage, ``path`` exists, a negative time.
    """
    require_rosbags()
    if storage not in STORAGES:
        raise InputError(f"bag storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    path = Path(path)
    if path.exists():
        raise InputError(f"{path} exists; a bag is written to a new {'file' if storage == 'rosbag1' else 'folder'}")
    if len(log) and log.t[0] < 0:
        raise InputError("bag stamps must be >= 0 s")
    sensed = to_sensor(log, rotations, offsets)
    from rosbags.typesys import Stores, get_typestore

    ros1 = storage == "rosbag1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    # written whole in a scratch folder beside it, then renamed (atomic; the bag keeps its own name inside)
    scratch = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    _remove(scratch)
    scratch.mkdir()
    ns = np.round(log.t * 1e9).astype(np.int64)
    try:
        _write_topics(_open_writer(scratch / path.name, storage), ts, ros1, sensed, ns, topics, frame_ids)
        os.replace(scratch / path.name, path)
    finally:
        _remove(scratch)
    return path


def _remove(p: Path) -> None:
    """Delete a file or a folder tree, if it exists."""
    import shutil

    if p.is_dir():
        shutil.rmtree(p)
    elif p.exists():
        p.unlink()


def _write_topics(writer, ts, ros1: bool, sensed: FtLog, ns: np.ndarray, topics, frame_ids) -> None:
    """Write both arms' messages with an unopened rosbags ``writer``."""
    with writer:
        for arm, topic, frame in zip((1, 2), topics, frame_ids):
            conn = writer.add_connection(topic, WRENCH_TYPE, typestore=ts)
            ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
            f, tau = getattr(sensed, f"f{arm}"), getattr(sensed, f"tau{arm}")
            for k in range(len(ns)):
                msg = _wrench_msg(ts, int(ns[k]), frame, f[k], tau[k], seq=k if ros1 else None)
                writer.write(conn, int(ns[k]), ser(msg, WRENCH_TYPE))


def _open_writer(path: Path, storage: str):
    """A rosbags writer (not yet opened: use it as a context manager)."""
    if storage == "rosbag1":
        from rosbags.rosbag1 import Writer

        return Writer(path)
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    return Writer(path, version=9, storage_plugin=plugin)


def _wrench_msg(ts, ns: int, frame: str, f, tau, seq: int | None = None):
    """A WrenchStamped message of typestore ``ts``, stamp ``ns`` (ns)."""
    T = ts.types
    V, W = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Wrench"]
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    hdr = T["std_msgs/msg/Header"](**({} if seq is None else {"seq": seq}), stamp=stamp, frame_id=frame)
    wrench = W(force=V(x=float(f[0]), y=float(f[1]), z=float(f[2])),
               torque=V(x=float(tau[0]), y=float(tau[1]), z=float(tau[2])))
    return T[WRENCH_TYPE](header=hdr, wrench=wrench)
