"""Force-torque input of ``dmgplan estimate`` and ``balance --ft-log``: a CSV log or a ROS bag.

:func:`load_readings` turns either into a :class:`dmgplan.estimation.ftlog.FtLog` in the tray frame with the
torques about the grasp points, and :func:`estimate_from_readings` runs the COM filter
(:func:`dmgplan.estimation.com.estimate_from_log`) on it and adds the bag's ``source`` block.

- A CSV log (:mod:`dmgplan.estimation.ftlog`) carries its grasp points; sensor rotations and offsets, when
  given, are applied to its wrenches (:func:`dmgplan.estimation.sensors.to_grasp`).
- A bag (:mod:`dmgplan.estimation.bags`) carries none: the grasp points are those of the start nodes given,
  else the tray's start grasps (:meth:`dmgplan.model.tray.Tray.start_points`).

A time range keeps the samples whose time is in ``[t0, t1]`` (s; a bag's header stamps).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import InputError
from dmgplan.estimation.bags import DEFAULT_MAX_SKEW, bag_storage, read_bag_log
from dmgplan.estimation.ftlog import FtLog, read_log
from dmgplan.estimation.sensors import to_grasp


def grasp_points(tray, start: Sequence[int] | None = None, dmg=None) -> tuple[np.ndarray, np.ndarray]:
    """Grasp points (3,) of gripper 1 and 2 (m): of DMG nodes ``start``, else the tray's start grasps.

    Parameters
    ----------
    tray : Tray
    start : (int, int), optional
        Node ids of gripper 1's and 2's grasps in ``dmg``.
    dmg : DMG, optional
        Needed with ``start``.
    """
    if start is None:
        pts = tray.start_points()
        return pts[1], pts[2]
    if dmg is None:
        raise InputError("start nodes need the tray's DMG", param="start")
    ids = [dmg.node_id(int(n)) for n in start]
    if len(ids) != 2 or ids[0] == ids[1]:
        raise InputError(f"expected two different node ids, got {list(start)}", param="start")
    return dmg.grasp_points[ids[0]].copy(), dmg.grasp_points[ids[1]].copy()


def select_time(log: FtLog, time_range: tuple[float, float] | None) -> FtLog:
    """The samples of ``log`` with ``t0 <= t <= t1``; raises :class:`InputError` when none is."""
    if time_range is None:
        return log
    t0, t1 = (float(v) for v in time_range)
    if not t0 <= t1:
        raise InputError(f"time range: expected T0 <= T1 (s), got {t0:g} {t1:g}", param="time_range")
    keep = (log.t >= t0) & (log.t <= t1)
    if not keep.any():
        span = f"{log.t[0]:g}..{log.t[-1]:g} s" if len(log) else "no samples"
        raise InputError(f"{log.source}: no sample in the time range {t0:g}..{t1:g} s (the log spans {span})",
                         param="time_range")
    idx = np.flatnonzero(keep)
    return log.rows(int(idx[0]), int(idx[-1]) + 1) if np.all(np.diff(idx) == 1) else replace(
        log, **{k: getattr(log, k)[keep] for k in ("t", "f1", "tau1", "f2", "tau2", "p1", "p2", "n")})


@dataclass(frozen=True)
class ReadingOptions:
    """How :func:`load_readings` reads a log or a bag.

    Attributes
    ----------
    topics : sequence of str, optional
        For a bag: its two WrenchStamped topics (:func:`dmgplan.estimation.bags.read_bag_log`).
        ``topics`` with a CSV is an error.
    max_skew : float
        For a bag: the largest stamp difference (s) of a pair of messages.
    time_range : (float, float), optional
        Keep samples with ``t0 <= t <= t1`` (s).
    rotations, offsets : mapping {arm: ...}, optional
        Sensor frames (3, 3) and offsets ``o - p`` (3,) m (:func:`dmgplan.estimation.sensors.to_grasp`).
    start : (int, int), optional
        A bag's grasp nodes (with ``dmg``); default the tray's start grasps.
    dmg : DMG, optional
        The DMG of ``start``.
    """

    topics: Sequence[str] | None = None
    max_skew: float = DEFAULT_MAX_SKEW
    time_range: tuple[float, float] | None = None
    rotations: Mapping[int, np.ndarray] | None = None
    offsets: Mapping[int, np.ndarray] | None = None
    start: Sequence[int] | None = None
    dmg: Any = None


def load_readings(path: str | os.PathLike, tray,
                  reading: ReadingOptions = ReadingOptions()) -> tuple[FtLog, dict[str, Any] | None]:
    """A CSV log or a bag as a tray-frame log, and the bag's ``source`` block (None for a CSV).

    Parameters
    ----------
    path : path-like
        CSV file, ROS 1 ``.bag`` file or ROS 2 bag folder.
    tray : Tray
        For a bag's grasp points.
    reading : ReadingOptions
        Topics, skew and time range, sensor frames and offsets, a bag's grasp nodes.
    """
    r = reading
    topics, time_range, rotations, offsets = r.topics, r.time_range, r.rotations, r.offsets
    if bag_storage(path) is None:
        if topics is not None:
            raise InputError(f"{path}: topics are for ROS bags; this is a CSV log", param="topics")
        log = read_log(path)
        if rotations or offsets:
            log = to_grasp(log, rotations, offsets)
        return select_time(log, time_range), None
    p1, p2 = grasp_points(tray, r.start, r.dmg)
    log, src = read_bag_log(Path(path), p1, p2, topics=topics, max_skew=r.max_skew, time_range=time_range,
                            rotations=rotations, offsets=offsets)
    return log, src.to_dict()


def estimate_from_readings(path: str | os.PathLike, tray=None, *, reading: ReadingOptions | None = None,
                           **options):
    """Estimate the COM from a CSV log or a bag: what ``dmgplan estimate`` does.

    Parameters
    ----------
    path : path-like
        See :func:`load_readings`.
    tray : Tray, str, Path or None
        The tray or a reference for :meth:`Tray.load` (None: the paper tray).
    reading : ReadingOptions, optional
        How to read it (:func:`load_readings`; default :class:`ReadingOptions`).
    **options
        Of :func:`dmgplan.estimation.com.estimate_from_log` (prior, noises, gate, max_tilt, ...).

    Returns
    -------
    estimate : Estimate
    source : dict or None
        The bag's ``source`` block (:meth:`dmgplan.estimation.bags.BagSource.to_dict`); None for a CSV.
    """
    from dmgplan.estimation.com import estimate_from_log
    from dmgplan.model.tray import Tray

    if not isinstance(tray, Tray):
        tray = Tray.load(tray)
    log, source = load_readings(path, tray, reading or ReadingOptions())
    return estimate_from_log(log, tray, **options), source
