"""Synthetic force-torque logs that follow the wrench model (:mod:`dmgplan.mechanics.wrench`, WB eq. 1-9).

Every sample holds the wrench the tray (mass ``m``, COM ``p_com``) exerts on each gripper at the
grasp points ``p1, p2``: ``f1 = (1 - r1') f_com``, ``f2 = (1 - r2') f_com`` (WB eq. 2) and
``tau1 = tau2 = r_a x f_com`` (WB eq. 6), with ``f_com = m g``; then independent Gaussian noise and
an optional constant bias per sensor channel. A gripper may slide to a new grasp point during the
log (:class:`Slide`), quasi-statically: the model holds at every intermediate pair (docs/theory.md#along-the-plan).
Randomness comes from a :class:`numpy.random.Generator`, so a seed reproduces a log exactly.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from dmgplan.errors import InputError, check_mass
from dmgplan.estimation.ftlog import FtLog, GripperSamples, make_log
from dmgplan.mechanics.wrench import grasp_wrenches

LOG = logging.getLogger("dmgplan")

STANDARD_GRAVITY = (0.0, 0.0, -9.80665)


@dataclass(frozen=True)
class Slide:
    """Gripper ``gripper`` slides in a straight line to ``to`` over samples ``start`` .. ``stop``.

    Attributes
    ----------
    gripper : int
        1 or 2.
    to : ndarray, shape (3,)
        Grasp point at the end of the slide (m, tray frame).
    start, stop : int
        The slide begins after sample ``start`` and reaches ``to`` at sample ``stop``
        (``start < stop``); the grasp stays at ``to`` afterwards.
    """

    gripper: int
    to: np.ndarray
    start: int
    stop: int


@dataclass(frozen=True)
class SensorModel:
    """The wrist sensors of a simulated log: sampling rate, noise and bias.

    Attributes
    ----------
    rate : float
        Sampling rate (Hz); ``t_k = k / rate``.
    noise_force, noise_torque : float
        Standard deviation of the Gaussian noise of each force (N) and torque (N m) component,
        independent per sample, component and sensor.
    bias : array_like, shape (2, 6), optional
        Constant bias added to sensor 1 and 2: ``[fx, fy, fz, tx, ty, tz]`` (N, N m).
    """

    rate: float = 100.0
    noise_force: float = 0.0
    noise_torque: float = 0.0
    bias: Any = None


@dataclass(frozen=True)
class TrayMotion:
    """How the grasps and the tray move during a simulated log.

    Attributes
    ----------
    slides : sequence of Slide
        Grasp changes during the log.
    gravity : array_like, shape (3,) or (N, 3), optional
        Gravity (m/s^2) in the tray frame, constant or per sample (a tilting tray); default
        standard gravity along -z (:func:`simulate_tray_log`: the tray config's gravity).
    normal : array_like, shape (3,) or (N, 3), optional
        Tray normal written to the log (``nx, ny, nz`` columns); default: none written (+z).
    """

    slides: Sequence[Slide] = ()
    gravity: Any = None
    normal: Any = None


def evenly_spaced_slides(grippers_and_targets: Sequence[tuple[int, Sequence[float]]], n_samples: int) -> list[Slide]:
    """Slides one after the other: with k slides, the log is cut into 2k + 1 equal parts and the
    slides happen in parts 2, 4, ..., 2k (the grasps are still before, between and after)."""
    k = len(grippers_and_targets)
    edges = np.linspace(0, n_samples - 1, 2 * k + 2).round().astype(int)
    return [
        Slide(int(g), np.asarray(to, dtype=float), int(edges[2 * i + 1]), int(edges[2 * i + 2]))
        for i, (g, to) in enumerate(grippers_and_targets)
    ]


def grasp_tracks(p1, p2, n_samples: int, slides: Sequence[Slide] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Grasp points of both grippers at every sample, shape (N, 3) each.

    Slides are applied in order; each moves its gripper linearly from where it is at ``start``.
    """
    tracks = {1: np.tile(np.asarray(p1, dtype=float), (n_samples, 1)), 2: np.tile(np.asarray(p2, dtype=float), (n_samples, 1))}
    for s in slides:
        if s.gripper not in (1, 2):
            raise InputError(f"slide: gripper must be 1 or 2, got {s.gripper}")
        if not (0 <= s.start < s.stop < n_samples):
            raise InputError(f"slide of gripper {s.gripper}: need 0 <= start < stop < {n_samples}, got {s.start}, {s.stop}")
        tr = tracks[s.gripper]
        a = tr[s.start].copy()
        w = np.clip((np.arange(n_samples) - s.start) / (s.stop - s.start), 0.0, 1.0)[s.start:, None]
        tr[s.start:] = (1.0 - w) * a + w * np.asarray(s.to, dtype=float)
    return tracks[1], tracks[2]


def _nonneg(x, name: str) -> float:
    x = float(x)
    if not (math.isfinite(x) and x >= 0):
        raise InputError(f"{name} must be a finite number >= 0, got {x}")
    return x


def simulate_log(
    p_com,
    mass: float,
    p1,
    p2,
    n_samples: int,
    *,
    sensor: SensorModel = SensorModel(),
    motion: TrayMotion = TrayMotion(),
    seed: int | np.random.Generator | None = None,
) -> FtLog:
    """A synthetic log of ``n_samples`` following the wrench model (WB eq. 1-9).

    Parameters
    ----------
    p_com : array_like, shape (3,)
        Centre of mass of tray plus objects (m, tray frame).
    mass : float
        Total mass, tray plus objects (kg).
    p1, p2 : array_like, shape (3,)
        Grasp points at the start (m).
    n_samples : int
        Number of samples (>= 1).
    sensor : SensorModel
        Sampling rate (default 100 Hz), noise (default none) and bias of the sensors.
    motion : TrayMotion
        Slides of the grasps, gravity in the tray frame (default standard gravity along -z) and the
        tray normal written to the log.
    seed : int, Generator or None
        Seed of ``numpy.random.default_rng``, or a Generator. Noise is drawn as one array
        (4, N, 3) in the order f1, tau1, f2, tau2.

    Returns
    -------
    FtLog
        The wrench the tray exerts on each gripper (the convention of :mod:`dmgplan.mechanics.wrench`).
    """
    N = int(n_samples)
    rate = sensor.rate
    if N < 1:
        raise InputError(f"number of samples must be >= 1, got {n_samples}")
    if not (float(rate) > 0 and math.isfinite(rate)):
        raise InputError(f"rate must be a positive number of Hz, got {rate}")
    mass = check_mass(mass, "the total mass", positive=True)
    sf, st = _nonneg(sensor.noise_force, "force noise"), _nonneg(sensor.noise_torque, "torque noise")
    pc = np.asarray(p_com, dtype=float).reshape(3)
    P1, P2 = grasp_tracks(p1, p2, N, motion.slides)
    if np.any(np.linalg.norm(P2 - P1, axis=1) == 0):
        raise InputError("grasp points p1 and p2 coincide; the wrench model needs two distinct grasps")
    gravity = STANDARD_GRAVITY if motion.gravity is None else motion.gravity
    f_com = float(mass) * np.broadcast_to(np.asarray(gravity, dtype=float), (N, 3))
    w = grasp_wrenches(P1, P2, pc, f_com)
    b = np.zeros((2, 6)) if sensor.bias is None else np.asarray(sensor.bias, dtype=float).reshape(2, 6)
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    e = rng.standard_normal((4, N, 3)) * np.array([sf, st, sf, st])[:, None, None]
    return make_log(
        np.arange(N) / float(rate),
        GripperSamples(w.f1 + e[0] + b[0, :3], w.tau + e[1] + b[0, 3:], P1),
        GripperSamples(w.f2 + e[2] + b[1, :3], w.tau + e[3] + b[1, 3:], P2),
        n=motion.normal,
        source="<simulated>",
    )


def simulate_tray_log(tray, com, mass_objects: float, n_samples: int, *, p1=None, p2=None, **options) -> FtLog:
    """A synthetic log for a tray: what ``dmgplan simulate`` does.

    Parameters
    ----------
    tray : Tray
        :class:`dmgplan.model.tray.Tray`; gives its mass, gravity, mid-plane and start grasps.
    com : array_like, shape (2,) or (3,)
        Combined COM of tray plus objects (m); z defaults to the tray's mid-plane
        (:attr:`Tray.mid_plane_z`). The same meaning as ``balance --com``.
    mass_objects : float
        Mass of the objects on the tray (kg), added to the tray's own mass.
    n_samples : int
    p1, p2 : array_like, shape (3,), optional
        Grasp points (m); default the tray's start grasps (:meth:`Tray.start_points`).
    **options
        ``sensor``, ``motion``, ``seed`` of :func:`simulate_log`; gravity is the tray config's unless
        ``motion`` gives one.
    """
    com = np.asarray(com, dtype=float).reshape(-1)
    if com.shape not in ((2,), (3,)) or not np.all(np.isfinite(com)):
        raise InputError(f"COM: expected 2 or 3 finite numbers x y [z] (m), got {com.tolist()}")
    if com.shape == (2,):
        com = np.array([com[0], com[1], tray.mid_plane_z])
    m_obj = check_mass(mass_objects, "the objects' mass")
    warning = tray.com_outside(com, m_obj)
    if warning:
        LOG.warning("%s", warning)
    starts = tray.start_points()
    motion = options.pop("motion", None) or TrayMotion()
    if motion.gravity is None:
        motion = replace(motion, gravity=tray.config.gravity)
    return simulate_log(
        com,
        tray.config.mass + m_obj,
        starts[1] if p1 is None else p1,
        starts[2] if p2 is None else p2,
        n_samples,
        motion=motion,
        **options,
    )
