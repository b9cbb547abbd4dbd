"""The handful of entry points a Python user needs, re-exported by :mod:`dmgplan`.

::

    import dmgplan
    tray = dmgplan.load_tray("paper_tray")            # bundled config, mesh in metres
    dmg = dmgplan.build_dmg(tray)                     # 5 mm / 5 deg, cached on disk
    plan = dmgplan.Planner(tray, dmg).plan([0.05, 0.02], 0.25)

Every quantity is in SI units in the tray frame (m, rad, kg, N, N m, s).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from dmgplan.dmg.graph import DMG
    from dmgplan.estimation.com import Estimate
    from dmgplan.estimation.ftlog import FtLog
    from dmgplan.model.tray import Tray


def load_tray(ref: str | Path | None = None, units: str | None = None, **overrides: Any) -> Tray:
    """Load a tray: a config (YAML), a bundled name (``paper_tray``, ...) or a bare mesh file.

    Parameters
    ----------
    ref : str or Path, optional
        Config file, bundled tray name, or mesh (STL, OBJ, PLY, OFF); default the paper's tray.
    units : str, optional
        Length unit of the mesh file (``mm``, ``m``, ``cm``, ``in``); a config names its own.
    **overrides
        ``scale``, ``gripper`` (a gripper YAML) or ``mass`` (kg) instead of the config's.

    Returns
    -------
    dmgplan.model.tray.Tray
        ``mesh`` in metres, ``com`` (3,) m, ``config`` (regions, start grasps, limits, gripper).
    """
    from dmgplan.model.tray import Tray

    return Tray.load(ref, units=units, **overrides)


def build_dmg(tray: Tray, step: float | None = None, angle_step: float | None = None, *, use_cache: bool = True,
              progress: Callable[[int, int], object] | None = None) -> DMG:
    """The Dexterous Manipulation Graph of a tray for its gripper, from the disk cache or built.

    Parameters
    ----------
    tray : dmgplan.model.tray.Tray
    step : float, optional
        Spacing of the contact points (m); default the tray config's, else 0.005.
    angle_step : float, optional
        Spacing of the gripper orientations (rad); default the config's, else 5 deg.
    use_cache : bool
        Read and write the cache (``$DMGPLAN_CACHE`` or ``~/.cache/dmgplan``).
    progress : callable, optional
        ``progress(done, total)`` during a build.

    Returns
    -------
    dmgplan.dmg.graph.DMG
        ``positions`` (N, 3) m, ``normals`` (N, 3), ``widths`` (N,) m, arcs (N,) rad, ``edges`` (E, 2).
    """
    from dmgplan.dmg.cache import load_or_build

    dmg, _ = load_or_build(tray, step, angle_step, use_cache=use_cache, progress=progress)
    return dmg


def load_dmg(path: str | Path) -> DMG:
    """Read a DMG JSON file (``dmgplan.dmg/1``, as ``dmgplan build`` writes it).

    Returns
    -------
    dmgplan.dmg.graph.DMG
    """
    from dmgplan.dmg.graph import DMG

    return DMG.load(path)


def estimate_com(log: FtLog | str | Path, tray: Tray | str | None = None, **options: Any) -> Estimate:
    """Estimate the COM of tray plus objects from two wrist force-torque sensors (WB eq. 12-14).

    Parameters
    ----------
    log : dmgplan.estimation.ftlog.FtLog or str or Path
        The log, or its CSV file (docs/estimation.md).
    tray : Tray or str, optional
        The tray (default the paper's): prior mean, gravity and the tray's own mass.
    **options
        ``prior_mean`` (3,) m, ``prior_std`` m, ``prior_cov`` m^2, ``sensor_rotations``,
        ``process_noise``, ``observation_noise``, ``gate``, ... of
        :func:`dmgplan.estimation.com.estimate_from_log`.

    Returns
    -------
    dmgplan.estimation.com.Estimate
        ``p_com`` (3,) m, ``covariance`` (3, 3) m^2, ``mass_total`` and ``mass_objects`` kg.
    """
    from dmgplan.estimation.com import estimate_from_log

    return estimate_from_log(log, tray, **options)
