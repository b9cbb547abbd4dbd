"""dmgplan: planning bimanual in-hand sliding on a tray.

Dexterous Manipulation Graphs (:mod:`dmgplan.dmg`, :mod:`dmgplan.build`), the wrench model and
wrench balancing (:mod:`dmgplan.wrench`, :mod:`dmgplan.balance`), ordered in-hand paths
(:mod:`dmgplan.ordering`), COM estimation (:mod:`dmgplan.estimate`) and manipulation gaits
(:mod:`dmgplan.control`, :mod:`dmgplan.gait`). SI units and the tray frame throughout.
"""

import logging

__version__ = "0.1.0"

logging.getLogger("dmgplan").addHandler(logging.NullHandler())

from .errors import (  # noqa: E402
    DmgplanError,
    InfeasibleError,
    InputError,
)

__all__ = ["DmgplanError", "InfeasibleError", "InputError", "__version__"]
