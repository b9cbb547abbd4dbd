"""Noise settings of the COM filter: the calibrated default, the paper's preset, and a load-change test.

The paper ran its filter with observation noise ``R = 0.1 I`` and process noise ``Q = 0.01 I``
(WB IV). For a COM that does not move, that process noise makes the state a random walk whose
covariance grows with time, and an ``R`` far above a wrist sensor's noise inflates it further: the
stated uncertainty is then many times the real error. The ``calibrated`` preset (the default)
instead takes ``R`` from the log's own residuals (:func:`dmgplan.estimation.kalman.auto_observation_noise`)
and ``Q = 0``, the model of a static load, under which the filter's covariance is the exact
posterior covariance of the COM. A static model is honest only if the load did not move, so it is
checked: :func:`load_change` tests every split of the log for a step in the COM (a likelihood-ratio
test in the observed subspace, Bonferroni-corrected over the splits), and when the load moved the
estimate uses the samples after the change only (docs/estimation.md#noise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dmgplan.errors import InputError
from dmgplan.estimation.observation import AUTO, PAPER_OBSERVATION_NOISE, PAPER_PROCESS_NOISE

CALIBRATED_PROCESS_NOISE = 0.0
"""Process noise of the calibrated preset: a static load (m^2/s)."""

CHANGE_LEVEL = 1e-3
"""False-alarm probability of :func:`load_change` on a log whose load did not move."""

CHANGE_SPLITS = 24
"""Candidate change points tested by :func:`load_change` (evenly spaced)."""


@dataclass(frozen=True)
class NoisePreset:
    """Process noise ``Q`` (m^2/s, times I) and observation noise ``R`` ((N m)^2, times I, or ``auto``)."""

    name: str
    process: float
    observation: float | str
    description: str

    def options(self) -> dict:
        """The ``process_noise`` and ``observation_noise`` keywords of :func:`dmgplan.estimation.com.estimate`."""
        return {"process_noise": self.process, "observation_noise": self.observation}


PRESETS = {
    "calibrated": NoisePreset("calibrated", CALIBRATED_PROCESS_NOISE, AUTO,
                              "R from the log's residuals, Q = 0 (a static load), load-change test"),
    "paper": NoisePreset("paper", PAPER_PROCESS_NOISE, PAPER_OBSERVATION_NOISE,
                         "the paper's R = 0.1 I (N m)^2 and Q = 0.01 I m^2/s"),
}
DEFAULT_NOISE = "calibrated"


def noise_preset(name: str) -> NoisePreset:
    """The preset called ``name`` (``calibrated`` or ``paper``)."""
    if name not in PRESETS:
        raise InputError(f"noise preset must be one of {', '.join(PRESETS)}, got {name!r}")
    return PRESETS[name]


@dataclass(frozen=True)
class LoadChange:
    """A step of the COM found in a log.

    Attributes
    ----------
    index : int
        First sample after the change.
    statistic : float
        Likelihood-ratio statistic of the split (chi-square with ``rank`` degrees of freedom
        under a static load).
    threshold : float
        Its Bonferroni-corrected threshold at :data:`CHANGE_LEVEL`.
    """

    index: int
    statistic: float
    threshold: float


def _whitened_residuals(z, C, R) -> np.ndarray:
    """Residuals (N, 3) of the least-squares fit of ``z = C x`` over the whole log, whitened by ``R``
    (unit variance per component under the model)."""
    L = np.linalg.cholesky(np.linalg.inv(R)).T  # L^T L = R^-1
    zw, Cw = z @ L.T, np.einsum("ij,kjl->kil", L, C)
    A = np.einsum("kij,kil->jl", Cw, Cw)
    b = np.einsum("kij,ki->j", Cw, zw)
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return zw - Cw @ x


def _split_statistics(rw: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Median-difference statistic of each split: ``|med(before) - med(after)|^2 / ((pi/2)(1/k + 1/(N-k)))``,
    chi-square with 3 degrees of freedom under a static load (a median's variance is ``pi/2`` times
    the mean's); medians make one knock on a sensor no change."""
    N = len(rw)
    out = np.empty(len(ks))
    for i, k in enumerate(ks):
        d = np.median(rw[:k], axis=0) - np.median(rw[k:], axis=0)
        out[i] = float(d @ d) / (0.5 * math.pi * (1.0 / k + 1.0 / (N - k)))
    return out


def load_change(z, C, R, level: float = CHANGE_LEVEL, splits: int = CHANGE_SPLITS) -> LoadChange | None:
    """The step of a static COM in a log, if the data show one.

    A step of the COM shifts the residuals of a single fit (``z - C x``, whitened by ``R``) by a
    constant after it (``C = -S(f_com)`` is the same for every grasp of a level tray). For
    ``splits`` split points between 10 % and 90 % of the samples, the component-wise medians of the
    residuals before and after are compared (:func:`_split_statistics`); a statistic above the
    ``1 - level / splits`` quantile of chi-square(3) is a change. Its place is then refined over
    every sample between the neighbouring split points, as the split of the best two-level fit in
    absolute deviations (:func:`_split_l1_costs`), and ``index`` is put a little (2 % of the
    samples) after it, so that no sample of the old load is used.

    Parameters
    ----------
    z : ndarray, shape (N, 3)
        Observations (N m).
    C : ndarray, shape (N, 3, r)
        Observation matrices in the observed subspace (rank ``r``).
    R : ndarray, shape (3, 3)
        Observation noise ((N m)^2).

    Returns
    -------
    LoadChange or None
    """
    from scipy.stats import chi2

    N = len(z)
    if N < 20:
        return None
    rw = _whitened_residuals(z, C, R)
    ks = np.unique(np.linspace(0.1 * N, 0.9 * N, splits).astype(int))
    stats = _split_statistics(rw, ks)
    threshold = float(chi2.ppf(1.0 - level / len(ks), 3))
    i = int(np.argmax(stats))
    if not math.isfinite(stats[i]) or stats[i] <= threshold:
        return None
    lo, hi = ks[max(i - 1, 0)], ks[min(i + 1, len(ks) - 1)]
    fine = np.arange(lo, hi + 1, max(1, (hi - lo) // 200))
    k = int(fine[int(np.argmin(_split_l1_costs(rw, fine)))])
    return LoadChange(min(k + max(1, N // 50), N - 1), float(_split_statistics(rw, np.array([k]))[0]), threshold)


def _split_l1_costs(rw: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Two-level fit of each split, ``sum |r - med(before)|`` over the samples before it plus
    ``sum |r - med(after)|`` after it: least at the step itself, where the median difference of
    :func:`_split_statistics` is flat (a few samples of the old load hardly move a median), and
    as robust to a knock."""
    out = np.empty(len(ks))
    for i, k in enumerate(ks):
        a, b = rw[:k], rw[k:]
        out[i] = float(np.abs(a - np.median(a, axis=0)).sum() + np.abs(b - np.median(b, axis=0)).sum())
    return out
