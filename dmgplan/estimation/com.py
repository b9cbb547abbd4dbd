"""Centre-of-mass estimation from two wrist force-torque sensors (WB III-B, eq. 12-14).

:func:`estimate` runs the Kalman filter (:mod:`dmgplan.estimation.kalman`) on the observations of a
log (:mod:`dmgplan.estimation.observation`); :func:`estimate_from_log` reads a log file first. The
result is an :class:`Estimate` (mean, covariance, convergence, the ``dmgplan.estimate/1`` document).
This follows from the wrench model of :mod:`dmgplan.mechanics.wrench` (WB eq. 5-6,
``tau = r_a x f_com``) in its sign convention: the wrench the tray exerts on each gripper.

``C`` has rank 2: the component of ``p_com`` along ``f_com`` is not observable. The filter is the full
3-D one with that rank-2 ``C`` (Joseph-form update): when every sample's ``f_com`` points the same way
(to within ``rank_tol``), the unobserved component is learnt only through its prior correlations and
grows with ``Q dt`` (its direction is reported as ``unobservable_direction``); a log whose ``f_com``
direction varies enough (the tray tilted in several ways) makes all three observable.

Noise. The process noise ``Q`` is a rate (m^2/s), the intensity of the continuous model of WB
eq. 12, discretised per sample as ``Q dt`` with ``dt`` from the log's ``t`` column; the
observation noise ``R`` ((N m)^2) is per sample. The defaults are calibrated
(:mod:`dmgplan.estimation.noise`): ``observation_noise="auto"`` sets ``R`` from the spread of the
batch least-squares residuals, which makes the reported covariance match the sensors and the
innovation gate (``gate``) meaningful, and ``Q = 0`` models a static load, checked by a load-change
test (a moved load: the samples after the change are used). The paper's ``0.01 I`` and ``0.1 I``
are the ``paper`` preset.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.errors import InputError
from dmgplan.estimation.ftlog import FtLog, read_log, to_tray_frame
from dmgplan.estimation.kalman import auto_observation_noise, kalman_filter, noise_matrix
from dmgplan.estimation.noise import CALIBRATED_PROCESS_NOISE, load_change
from dmgplan.estimation.observation import (
    AUTO,
    DEFAULT_MAX_TILT,
    DEFAULT_PRIOR_STD,
    DEFAULT_RANK_TOL,
    observability,
    observations,
)

LOG = logging.getLogger("dmgplan")


# ---------------------------------------------------------------------------- the estimate
@dataclass(frozen=True)
class Estimate:
    """A COM estimate and how it was obtained.

    Attributes
    ----------
    p_com : ndarray, shape (3,)
        Estimated centre of mass of tray plus objects (m, tray frame).
    covariance : ndarray, shape (3, 3)
        Its covariance (m^2); along the unobservable direction, the prior's variance grown by Q dt (and
        changed only through the prior's correlations).
    rank : int
        Rank of the observations (2 or 3).
    unobservable_direction : ndarray, shape (3,) or None
        Unit direction of p_com that the observations do not see (rank 2): along f_com.
    ellipse_axes : ndarray, shape (rank,)
        Semi-axes (m) of the 2-sigma uncertainty ellipse (ellipsoid for rank 3) in the observed
        subspace, largest first.
    ellipse_directions : ndarray, shape (rank, 3)
        Their unit directions.
    prior_mean : ndarray, shape (3,)
    prior_cov : ndarray, shape (3, 3)
    process_noise : ndarray, shape (3, 3)
        Q (m^2/s).
    observation_noise : ndarray, shape (3, 3)
        R ((N m)^2), as used (after ``auto``).
    gate : float or None
    f_com_mean : ndarray, shape (3,)
        Mean measured ``f1 + f2`` (N).
    mass_total : float
        ``|f_com|`` averaged over the samples, over ``|g|`` (kg): tray plus objects.
    mass_objects : float or None
        ``mass_total`` minus the tray's own mass, when the tray is known (kg).
    tray : str or None
        Name of the tray, when known.
    t : ndarray, shape (N,)
    history : ndarray, shape (N, 3)
        Estimate after each sample (m).
    history_std : ndarray, shape (N, 3)
        Standard deviation of each coordinate after each sample (m).
    innovation : ndarray, shape (N, 3)
        Per-sample innovation (N m).
    mahalanobis : ndarray, shape (N,)
        Per-sample innovation Mahalanobis distance.
    accepted : ndarray of bool, shape (N,)
    residual : ndarray, shape (N, 3)
        ``z_k - C_k p_com`` with the final estimate (N m).
    source : str
    load_change : dict or None
        When the load-change test (static-load model, ``Q = 0``) found a step: ``t_s`` (time of
        the first sample used), ``samples_dropped``, ``statistic``, ``threshold``.
    """

    p_com: np.ndarray
    covariance: np.ndarray
    rank: int
    unobservable_direction: np.ndarray | None
    ellipse_axes: np.ndarray
    ellipse_directions: np.ndarray
    prior_mean: np.ndarray
    prior_cov: np.ndarray
    process_noise: np.ndarray
    observation_noise: np.ndarray
    gate: float | None
    f_com_mean: np.ndarray
    mass_total: float
    t: np.ndarray
    history: np.ndarray
    history_std: np.ndarray
    innovation: np.ndarray
    mahalanobis: np.ndarray
    accepted: np.ndarray
    residual: np.ndarray
    source: str = "<memory>"
    mass_objects: float | None = None
    tray: str | None = None
    load_change: dict | None = None

    @property
    def std(self) -> np.ndarray:
        """Standard deviation of each coordinate (m), shape (3,)."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def rejected(self) -> np.ndarray:
        """Indices of the samples rejected by the gate, shape (K,)."""
        return np.flatnonzero(~self.accepted)

    @property
    def residual_rms(self) -> float:
        """Root mean square of ``|residual|`` over the samples (N m)."""
        return float(np.sqrt(np.mean(np.sum(self.residual**2, axis=1))))

    def to_dict(self, samples: bool = True) -> dict[str, Any]:
        """JSON form (SI units). ``samples=False`` leaves out the per-sample arrays."""
        u = self.unobservable_direction
        d: dict[str, Any] = {
            "schema": schemas.ESTIMATE,
            "log": self.source,
            "n_samples": len(self.t),
            "p_com": self.p_com,
            "covariance": self.covariance,
            "std": self.std,
            "ellipse_2sigma": {"semi_axes": self.ellipse_axes, "directions": self.ellipse_directions},
            "rank": self.rank,
            "unobservable_direction": None if u is None else u,
            "prior": {"mean": self.prior_mean, "covariance": self.prior_cov},
            "noise": {"process": self.process_noise, "observation": self.observation_noise, "gate": self.gate},
            "f_com_mean": self.f_com_mean,
            "mass": {"total_kg": self.mass_total, "objects_kg": self.mass_objects},
            "rejected": self.rejected,
            "residual_rms": self.residual_rms,
        }
        if self.tray is not None:
            d["tray"] = self.tray
        if self.load_change is not None:
            d["load_change"] = self.load_change
        if samples:
            d["samples"] = {
                "t": self.t,
                "estimate": self.history,
                "std": self.history_std,
                "innovation": self.innovation,
                "mahalanobis": self.mahalanobis,
                "accepted": self.accepted,
                "residual": self.residual,
            }
        return d


def _uncertainty_axes(cov_q: np.ndarray, basis: np.ndarray, k: float = 2.0):
    """k-sigma semi-axes (m) and directions (3,) of a covariance in the observed subspace."""
    lam, V = np.linalg.eigh(cov_q)
    order = np.argsort(lam)[::-1]
    return k * np.sqrt(np.maximum(lam[order], 0.0)), (basis @ V[:, order]).T


@dataclass(frozen=True)
class FilterSettings:
    """How :func:`estimate` filters a log: its noises, gate and observability checks.

    Attributes
    ----------
    process_noise : float, array_like (3,) or (3, 3)
        Q, a rate (m^2/s), used as ``Q dt`` between samples. Default 0: a static load, checked by
        :func:`dmgplan.estimation.noise.load_change` (when the load moved, only the samples after the
        change are used). The paper's value is 0.01 I (``noise_preset("paper")``).
    observation_noise : float, array_like (3,) or (3, 3), or "auto"
        R ((N m)^2 per sample). Default ``"auto"``: from the batch residuals (the paper's: 0.1 I).
    gate : float, optional
        Innovation gate (Mahalanobis distance, in sigmas); samples beyond it are not used.
        Off by default. Meaningful when R matches the sensors (e.g. ``"auto"``).
    max_tilt : float
        Largest accepted angle (rad) between ``f_com`` and the tray normal.
    rank_tol : float
        Threshold of :func:`observability`.

    ``FilterSettings(**noise_preset("paper").options())`` is the paper's filter.
    """

    process_noise: Any = CALIBRATED_PROCESS_NOISE
    observation_noise: Any = AUTO
    gate: float | None = None
    max_tilt: float = DEFAULT_MAX_TILT
    rank_tol: float = DEFAULT_RANK_TOL


def estimate(
    log: FtLog,
    prior_mean,
    prior_cov=DEFAULT_PRIOR_STD**2,
    settings: FilterSettings = FilterSettings(),
    g: float = 9.80665,
) -> Estimate:
    """Estimate the COM from a force-torque log with a Kalman filter (WB eq. 12-14, docs/theory.md#kalman-filter).

    Parameters
    ----------
    log : FtLog
        Wrenches (tray on gripper), grasp points, normals, in the tray frame.
    prior_mean : array_like, shape (3,)
        Prior COM (m); its component along the unobservable direction moves only through the prior's correlations.
    prior_cov : float, array_like (3,) or (3, 3)
        Prior covariance (m^2); a number means times I. Default (0.1 m)^2 I.
    settings : FilterSettings
        Process and observation noise, gate, tilt and rank checks (default: the calibrated filter).
    g : float
        ``|g|`` (m/s^2), to report the total mass.

    Returns
    -------
    Estimate

    Raises
    ------
    InputError
        Empty log, a sample with no load or too much tilt (``f_com.n`` near 0), bad noise
        matrices, a non-positive gate.
    """
    gate, observation_noise = settings.gate, settings.observation_noise
    if len(log) == 0:
        raise InputError(f"{log.source}: the log has no samples")
    if gate is not None and not gate > 0:
        raise InputError(f"gate must be a positive number of sigmas, got {gate}")
    m0 = np.asarray(prior_mean, dtype=float).reshape(-1)
    if m0.shape != (3,) or not np.all(np.isfinite(m0)):
        raise InputError(f"prior mean: expected 3 finite numbers (m), got {prior_mean!r}")
    P0 = noise_matrix(prior_cov, "prior covariance")
    Q = noise_matrix(settings.process_noise, "process noise", allow_zero=True)
    z, C = observations(log, settings.max_tilt)
    obs = observability(C, log.n.mean(axis=0), settings.rank_tol)
    s0 = 0.0 if obs.unobservable is None else float(obs.unobservable @ m0)
    R = _observation_noise(observation_noise, z, C, obs, s0)
    change = None
    if not np.any(Q):  # a static load: check that it did not move
        zq = z if obs.unobservable is None else z - (C @ obs.unobservable) * s0
        step = load_change(zq, C @ obs.basis, R)
        if step is not None:
            k = step.index
            change = {"t_s": float(log.t[k]), "samples_dropped": k, "statistic": step.statistic,
                      "threshold": step.threshold}
            log, z, C = log.rows(k), z[k:], C[k:]
            R = _observation_noise(observation_noise, z, C, obs, s0)
    dt = np.concatenate([[0.0], np.diff(log.t)])
    # the full 3-D filter with the rank-2 C of WB eq. 13: the unobserved component keeps its
    # prior correlations and grows with Q dt, as the model says
    run = kalman_filter(z, C, dt, m0, P0, Q, R, gate)
    if not run.accepted.any():
        raise InputError(f"{log.source}: the gate ({gate} sigma) rejected every sample; raise the gate or check R", param="gate")
    means, covs = run.means, run.covs
    axes, dirs = _uncertainty_axes(obs.basis.T @ covs[-1] @ obs.basis, obs.basis)
    p = means[-1]
    fc = log.f_com
    return Estimate(
        p_com=p,
        covariance=covs[-1],
        rank=obs.rank,
        unobservable_direction=obs.unobservable,
        ellipse_axes=axes,
        ellipse_directions=dirs,
        prior_mean=m0,
        prior_cov=P0,
        process_noise=Q,
        observation_noise=R,
        gate=gate,
        f_com_mean=fc.mean(axis=0),
        mass_total=float(np.linalg.norm(fc, axis=1).mean() / g),
        t=log.t,
        history=means,
        history_std=np.sqrt(np.einsum("kii->ki", covs)),
        innovation=run.innovation,
        mahalanobis=run.mahalanobis,
        accepted=run.accepted,
        residual=z - C @ p,
        source=log.source,
        load_change=change,
    )


def _observation_noise(observation_noise, z, C, obs, s0) -> np.ndarray:
    """R ((N m)^2, (3, 3)): the given one, or ``auto`` from the batch residuals in the observed subspace."""
    if isinstance(observation_noise, str):
        if observation_noise != AUTO:
            raise InputError(f"observation noise: expected a number, a 3x3 matrix or 'auto', got {observation_noise!r}")
        # the batch fit runs in the observed subspace (C has rank 2 when f_com keeps one direction)
        zq = z if obs.unobservable is None else z - (C @ obs.unobservable) * s0
        return auto_observation_noise(zq, C @ obs.basis)
    return noise_matrix(observation_noise, "observation noise")


def estimate_from_log(
    source: FtLog | str | Path,
    tray=None,
    *,
    prior_mean=None,
    prior_std: float = DEFAULT_PRIOR_STD,
    prior_cov=None,
    sensor_rotations: Mapping[int, np.ndarray] | None = None,
    **options,
) -> Estimate:
    """Estimate the COM of a tray and its load from a log file (what ``dmgplan estimate`` does).

    Parameters
    ----------
    source : FtLog or path
        The log, or a CSV file to read (:func:`dmgplan.estimation.ftlog.read_log`).
    tray : Tray, str, Path or None
        The tray (:class:`dmgplan.model.tray.Tray`) or a reference for :meth:`Tray.load` (None: the
        bundled paper tray). Gives the default prior mean (the tray's own COM), gravity and the
        tray's mass (to report the objects' mass).
    prior_mean : array_like, shape (3,), optional
        Prior COM (m); default the tray's own COM.
    prior_std : float
        Prior standard deviation of each coordinate (m), used when ``prior_cov`` is None.
    prior_cov : float or array_like (3,) / (3, 3), optional
        Prior covariance (m^2), overrides ``prior_std``.
    sensor_rotations : mapping {1: (3, 3), 2: (3, 3)}, optional
        Orientation of each wrist sensor's frame in the tray frame (:func:`dmgplan.estimation.ftlog.to_tray_frame`).
    **options
        ``process_noise``, ``observation_noise``, ``gate``, ``max_tilt``, ``rank_tol``: the fields of
        :class:`FilterSettings`.

    Returns
    -------
    Estimate
        With ``mass_objects`` = measured total mass minus the tray's.
    """
    from dmgplan.model.tray import Tray

    if prior_cov is None and not (math.isfinite(prior_std) and prior_std > 0):
        raise InputError(f"prior std must be a positive number of metres, got {prior_std}")
    if not isinstance(tray, Tray):
        tray = Tray.load(tray)
    if isinstance(source, FtLog):
        log = to_tray_frame(source, sensor_rotations) if sensor_rotations else source
    else:
        log = read_log(source, sensor_rotations)
    mean = tray.com if prior_mean is None else prior_mean
    cov = prior_std**2 if prior_cov is None else prior_cov
    est = estimate(log, mean, cov, FilterSettings(**options), g=float(np.linalg.norm(tray.config.gravity)))
    objects = est.mass_total - tray.config.mass
    if objects < -0.05 * tray.config.mass:
        LOG.warning(
            "%s: the measured load (%.3f kg) is less than the tray's own mass (%.3f kg): check the sensor bias "
            "and the sign convention (the wrench the tray exerts on each gripper)", log.source, est.mass_total,
            tray.config.mass,
        )
    return replace(est, mass_objects=objects, tray=tray.name)
