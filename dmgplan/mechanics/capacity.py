"""Whether two arms can carry a load at all, in any grasp pair.

The two grasp forces sum to the load's weight (WB eq. 1: f1 + f2 = -f_com), so the larger of the
two is at least half the weight, whatever the grasps: a load heavier than twice an arm's force
limit is beyond the arms in every grasp pair, and no plan can hold it within the limits.
"""

from __future__ import annotations

import numpy as np


def beyond_capacity(mass_total: float, gravity, force_limit: float) -> str | None:
    """The plain sentence saying that no grasp pair can carry the load, or None when one may.

    Parameters
    ----------
    mass_total : float
        Tray plus objects (kg).
    gravity : array_like, shape (3,)
        Gravity acceleration (m/s^2).
    force_limit : float
        Per-arm force limit (N).
    """
    weight = float(mass_total * np.linalg.norm(np.asarray(gravity, float)))
    if weight <= 2.0 * force_limit * (1.0 + 1e-9):
        return None
    return (f"the load ({mass_total:.3f} kg, {weight:.2f} N) is beyond what the two arms can carry in any grasp "
            f"pair: each arm would carry at least {weight / 2:.2f} N against its limit of {force_limit:.2f} N "
            f"(at most {2 * force_limit / np.linalg.norm(np.asarray(gravity, float)):.3f} kg in all); "
            "no plan can hold it within the limits")
