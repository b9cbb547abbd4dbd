"""Options of the gait planner: solver, goal, limits, check spacing, search budget, SARSA.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

from dmgplan.balance.solvers import SolverName
from dmgplan.control.learning import SarsaSettings
from dmgplan.errors import InputError
from dmgplan.model.gripper import Limits
from dmgplan.planning.options import BalanceOptions

GaitSolver = Literal["astar", "dijkstra", "sarsa"]
"""A gait solver."""
SOLVERS: tuple[str, ...] = get_args(GaitSolver)
"""Gait solvers: exact A* (default), exact Dijkstra, approximate SARSA(lambda)."""

GaitGoalKind = Literal["balanced", "targets"]
"""A goal kind of the gait search."""
GOALS: tuple[str, ...] = get_args(GaitGoalKind)
"""Goal kinds: any pair within the tolerance of the Problem 1 optimum, or the balance plan's targets."""

DEFAULT_TOLERANCE = 1e-5
"""Default goal slack per unit weight: ``J <= J* + tol (alpha + beta)``; with torque balancing
(beta = 100) the COM is within about 3 mm of the grasp line."""

DEFAULT_CHECK_SPACING = 0.001
"""Default spacing (m) of the poses at which the limits are checked along an edge."""

DEFAULT_MAX_EXPANSIONS = 500_000
"""Default search budget (states expanded)."""


# --------------------------------------------------------------------------------------------------
# options
# --------------------------------------------------------------------------------------------------
@dataclass
class SarsaOptions:
    """Parameters of the approximate SARSA(lambda) solver (:func:`dmgplan.control.learning.sarsa_lambda`).

    Attributes
    ----------
    episodes : int
        Learning episodes.
    learning : SarsaSettings
        Step size 0.5, discount 1, trace decay 0.5, exploration 0.1, replacing traces, 150 slides per
        episode at most (also the greedy roll-out's limit), no Dyna planning: the learner's settings.
    radius : float
        Neighbourhood (m): gripper ``i`` may visit node ``n`` when
        ``d(start_i, n) + d(n, goal nodes of i) <= d(start_i, goal nodes of i) + radius``
        (single-gripper shortest-path distances on the DMG).
    """

    episodes: int = 100
    learning: SarsaSettings = SarsaSettings(alpha=0.5, gamma=1.0, lam=0.5, epsilon=0.1, traces="replacing",
                                            max_steps=150)
    radius: float = 0.05


@dataclass
class GaitOptions(BalanceOptions):
    """Options of a tray gait (besides those of :class:`~dmgplan.planning.options.BalanceOptions`,
    whose ``angle_rule`` here also gives the standing gripper's rest angle for the collision check
    and the orientation each run of slides starts and ends at).

    Attributes
    ----------
    goal : str
        ``balanced`` (any pair within ``tolerance`` of the optimum) or ``targets`` (the balance plan's).
    tolerance : float
        Goal slack per unit weight, >= 0: ``J <= J* + tolerance * (alpha + beta)``.
    solver : str
        ``astar`` (default), ``dijkstra`` or ``sarsa``.
    limits : Limits or None
        Per-arm limits (N, N m); default the tray config's.
    max_expansions : int or None
        Search budget (states expanded).
    check_spacing : float
        Spacing (m) of the interpolated poses at which the limits are checked along an edge, > 0 and
        <= 2.5 mm; the largest sampled value on an edge is refined by a parabola through its
        neighbours, so a peak between samples is not missed.
    collisions : bool
        Forbid slides whose gripper body hits the other gripper's body.
    target_solver : str
        Problem 1 solver for ``goal="targets"`` (as ``balance``: ``grid``).
    seed : int
        Seed of the SARSA solver.
    sarsa : SarsaOptions
    compare_plan : bool
        Also run the balance plan (:class:`dmgplan.planning.planner.Planner`) and report its limit violations.
    tolerances : Tolerances or None
        End in any pair whose torque and force errors are within these
        (:class:`dmgplan.planning.tolerance.Tolerances`) instead of ``goal``.
    """

    goal: GaitGoalKind = "balanced"
    tolerance: float = DEFAULT_TOLERANCE
    solver: GaitSolver = "astar"
    limits: Limits | None = None
    max_expansions: int | None = DEFAULT_MAX_EXPANSIONS
    check_spacing: float = DEFAULT_CHECK_SPACING
    collisions: bool = True
    target_solver: SolverName = "grid"
    seed: int = 0
    sarsa: SarsaOptions = field(default_factory=SarsaOptions)
    compare_plan: bool = False
    tolerances: object | None = None

    def check(self) -> None:
        """Raise :class:`InputError` for an unknown name or a value out of range."""
        super().check()
        if self.goal not in GOALS:
            raise InputError(f"goal must be one of {', '.join(GOALS)}, got {self.goal!r}")
        if self.solver not in SOLVERS:
            raise InputError(f"gait solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if not (isinstance(self.tolerance, (int, float)) and math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise InputError(f"the goal tolerance must be a finite number >= 0, got {self.tolerance!r}")
        if not (math.isfinite(self.check_spacing) and 0 < self.check_spacing <= 0.0025):
            raise InputError(f"the check spacing must be in (0, 2.5 mm], got {self.check_spacing} m")
        if self.max_expansions is not None and self.max_expansions < 1:
            raise InputError(f"max_expansions must be >= 1, got {self.max_expansions}")
        s = self.sarsa
        if s.episodes < 1:
            raise InputError(f"SARSA needs episodes >= 1, got {s.episodes}")
        s.learning.check()
        if not (math.isfinite(s.radius) and s.radius >= 0):
            raise InputError(f"the SARSA neighbourhood radius must be >= 0 m, got {s.radius}")
        if self.limits is not None:
            for name, v in (("force", self.limits.force), ("torque", self.limits.torque)):
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise InputError(f"the {name} limit must be a positive number, got {v!r}")
