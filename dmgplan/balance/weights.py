"""Weights of WB Problem 1 (eq. 10-11): the paper's force, torque and combined presets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from dmgplan.errors import InputError

Penalty = Literal["continuous", "paper"]
"""A separation penalty ``c(p_r)`` (WB eq. 11)."""
PENALTIES: tuple[str, ...] = get_args(Penalty)
"""Names of the separation penalties ``c(p_r)`` (WB eq. 11)."""

Mode = Literal["force", "torque", "both"]
"""A weight preset (WB VI: force and torque balancing experiments)."""
MODES: tuple[str, ...] = get_args(Mode)
"""Names of the weight presets (WB VI: force and torque balancing experiments)."""


# ---------------------------------------------------------------------------- weights
@dataclass(frozen=True)
class BalanceWeights:
    """Weights of the cost of Problem 1 (WB eq. 10-11).

    The defaults are the paper's torque balancing (WB VI: ``alpha = 0, beta = 100``, the mode that
    worked on the robot) with ``gamma = 1000`` and ``d_min = 0.15 m``.

    Attributes
    ----------
    alpha : float
        Weight of the force term ``(r1' - r2')^2`` (dimensionless term), >= 0.
    beta : float
        Weight of the torque term ``|r_a|^2`` (1/m^2 makes it dimensionless), >= 0.
    gamma : float
        Weight of the separation penalty ``c(p_r)`` (1/m^2), >= 0.
    d_min : float
        Separation (m) below which the penalty applies, >= 0.
    penalty : str
        ``"continuous"`` (default, :func:`penalty_continuous`) or ``"paper"``
        (:func:`penalty_paper`, WB eq. 11 as printed, with its jump at ``d_min``).
    mode : str or None
        Name of the preset these weights came from (``force``, ``torque``, ``both``), for reports.
    """

    alpha: float = 0.0
    beta: float = 100.0
    gamma: float = 1000.0
    d_min: float = 0.15
    penalty: str = "continuous"
    mode: str | None = None

    def __post_init__(self):
        for name in ("alpha", "beta", "gamma", "d_min"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v) or v < 0:
                raise InputError(f"weight {name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.penalty not in PENALTIES:
            raise InputError(f"penalty must be one of {', '.join(PENALTIES)}, got {self.penalty!r}")
        if self.alpha == 0.0 and self.beta == 0.0:
            raise InputError("alpha and beta are both 0: nothing to balance; give alpha > 0 (forces) or beta > 0 (torques)")
        if self.mode is not None and self.mode not in MODES:
            raise InputError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")

    @classmethod
    def preset(cls, mode: str = "torque", **overrides) -> BalanceWeights:
        """The paper's weights for a mode, with optional overrides (``alpha=...``, ``penalty=...``).

        ``force``: ``alpha = 10, beta = 0``; ``torque``: ``alpha = 0, beta = 100``; ``both``:
        ``alpha = 10, beta = 100``; all with ``gamma = 1000, d_min = 0.15 m`` (WB VI).
        Raises :class:`InputError` for an unknown mode.
        """
        table = {"force": (10.0, 0.0), "torque": (0.0, 100.0), "both": (10.0, 100.0)}
        if mode not in table:
            raise InputError(f"unknown balancing mode {mode!r}; choose one of {', '.join(MODES)}")
        a, b = table[mode]
        kw = {"alpha": a, "beta": b, "gamma": 1000.0, "d_min": 0.15, "penalty": "continuous", "mode": mode}
        kw.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``{alpha, beta, gamma, d_min, penalty, mode}`` (d_min in m)."""
        return {"alpha": self.alpha, "beta": self.beta, "gamma": self.gamma, "d_min": self.d_min,
                "penalty": self.penalty, "mode": self.mode}
