"""Reading a COM estimate document (``dmgplan.estimate/1``, what ``dmgplan estimate`` writes) back.

``balance --ft-log`` takes a log, or an estimate written before: the plan then uses the estimate's
mean, covariance and masses, as it would after estimating from the log itself.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dmgplan.core import schemas
from dmgplan.core.jsonio import read_json
from dmgplan.errors import InputError


@dataclass(frozen=True)
class EstimateDocument:
    """The parts of an estimate a plan uses.

    Attributes
    ----------
    p_com : ndarray, shape (3,)
        COM of tray plus objects (m, tray frame).
    covariance : ndarray, shape (3, 3)
        Its covariance (m^2).
    mass_total : float
        Tray plus objects (kg).
    mass_objects : float or None
        The objects' mass (kg), when the estimate knew the tray.
    source : str
        The log the estimate came from.
    """

    p_com: np.ndarray
    covariance: np.ndarray
    mass_total: float
    mass_objects: float | None
    source: str


def is_estimate_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a regular file holding a JSON object (an estimate, not a CSV log or a bag)."""
    p = Path(path)
    if not p.is_file():
        return False
    with open(p, "rb") as fh:
        head = fh.read(256).lstrip()
    return head.startswith(b"{")


def read_estimate(path: str | os.PathLike) -> EstimateDocument:
    """An estimate document; :class:`InputError` if it is not one or its numbers are not usable."""
    doc = read_json(path)
    if not isinstance(doc, dict) or doc.get("schema") != schemas.ESTIMATE:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: not a COM estimate ({schemas.ESTIMATE}), got {got!r}; give a force-torque log or "
                         "the output of 'dmgplan estimate'")
    try:
        p = np.asarray(doc["p_com"], float).reshape(3)
        cov = np.asarray(doc["covariance"], float).reshape(3, 3)
        mass = doc.get("mass") or {}
        total = float(mass["total_kg"])
        objects = None if mass.get("objects_kg") is None else float(mass["objects_kg"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: the estimate lacks a usable p_com, covariance or mass ({exc})") from None
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(cov)) and np.isfinite(total) and total > 0):
        raise InputError(f"{path}: the estimate's p_com, covariance and total mass must be finite (mass > 0)")
    return EstimateDocument(p, cov, total, objects, str(doc.get("log", path)))
