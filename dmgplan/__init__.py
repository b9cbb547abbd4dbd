"""dmgplan: planning bimanual in-hand sliding on a tray.

The pipeline, one subpackage a step: :mod:`~dmgplan.model` (tray, gripper, objects) ->
:mod:`~dmgplan.dmg` (the Dexterous Manipulation Graph: build, obstacles) -> :mod:`~dmgplan.mechanics`
(the wrench model) -> :mod:`~dmgplan.balance` (WB Problem 1) -> :mod:`~dmgplan.planning`
(Algorithm 1, timing, the plan) -> :mod:`~dmgplan.gait` (limit-keeping gaits, on
:mod:`~dmgplan.control`); :mod:`~dmgplan.estimation` (the COM Kalman filter), :mod:`~dmgplan.io`
(documents, validation, export) and :mod:`~dmgplan.viz` (figures) around it, on the plumbing of
:mod:`~dmgplan.core` (JSON, schema names, cache folder). The layer order is docs/architecture.md.
The math is in docs/theory.md. SI units and the tray frame throughout.

The entry points are re-exported here and imported on first use, so ``import dmgplan`` stays
cheap: :func:`load_tray`, :func:`build_dmg`, :func:`load_dmg`, :class:`Planner` (with
:class:`PlanOptions`), :class:`GaitPlanner` (with :class:`GaitOptions`) and :func:`estimate_com`;
every error class of :mod:`dmgplan.errors` is exported too.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from dmgplan.core.version import __version__

logging.getLogger("dmgplan").addHandler(logging.NullHandler())

from dmgplan.api import build_dmg, estimate_com, load_dmg, load_tray  # noqa: E402
from dmgplan.errors import (  # noqa: E402
    ConfigError,
    DmgFormatError,
    DmgplanError,
    DocumentError,
    EmptyDmgError,
    InfeasibleError,
    InputError,
    LimitExceededError,
    LogFormatError,
    MeshError,
    UnreachableError,
)

if TYPE_CHECKING:  # what a type checker sees of the classes imported on first use
    from dmgplan.gait.options import GaitOptions
    from dmgplan.gait.planner import GaitPlanner
    from dmgplan.planning.options import PlanOptions
    from dmgplan.planning.planner import Planner

_LAZY = {
    "Planner": "dmgplan.planning.planner",
    "PlanOptions": "dmgplan.planning.options",
    "GaitPlanner": "dmgplan.gait.planner",
    "GaitOptions": "dmgplan.gait.options",
}


def __getattr__(name: str):
    """Import :data:`_LAZY` classes on first access (PEP 562)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'dmgplan' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public names, the lazily imported classes included (PEP 562)."""
    return sorted(set(globals()) | set(__all__))


__all__ = ["ConfigError", "DmgFormatError", "DmgplanError", "DocumentError", "EmptyDmgError", "GaitOptions",
           "GaitPlanner", "InfeasibleError", "InputError", "LimitExceededError", "LogFormatError", "MeshError",
           "PlanOptions", "Planner", "UnreachableError", "__version__", "build_dmg", "estimate_com", "load_dmg",
           "load_tray"]
