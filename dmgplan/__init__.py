"""dmgplan: planning bimanual in-hand sliding on a tray.

Dexterous Manipulation Graphs (:mod:`dmgplan.dmg.graph`, :mod:`dmgplan.dmg.build`), the wrench model and
wrench balancing (:mod:`dmgplan.mechanics.wrench`, :mod:`dmgplan.balance.solvers`), ordered in-hand paths
(:mod:`dmgplan.planning.ordering`), COM estimation (:mod:`dmgplan.estimation.kalman`) and manipulation gaits
(:mod:`dmgplan.control`, :mod:`dmgplan.gait.planner`). SI units and the tray frame throughout.
"""

import logging

__version__ = "0.1.0"

logging.getLogger("dmgplan").addHandler(logging.NullHandler())

from dmgplan.errors import (  # noqa: E402
    DmgplanError,
    InfeasibleError,
    InputError,
)

__all__ = ["DmgplanError", "InfeasibleError", "InputError", "__version__"]
