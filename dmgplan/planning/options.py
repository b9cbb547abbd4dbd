"""Options of the balance plan and of the gait planner, and the part they share.

Both turn a COM into target grasps by WB Problem 1 (weights, regions, the least-sliding tie-break),
choose target orientations and time the motion; :class:`BalanceOptions` holds those settings once,
:class:`PlanOptions` adds Algorithm 1's and :class:`dmgplan.gait.options.GaitOptions` the search's.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

from dmgplan.balance.angles import ANGLE_RULES, AngleRule
from dmgplan.balance.solvers import SOLVERS, SolverName
from dmgplan.balance.tiebreak import TieSlack
from dmgplan.balance.weights import MODES, BalanceWeights, Mode
from dmgplan.dmg.overlay import DEFAULT_FACTOR
from dmgplan.errors import InputError
from dmgplan.geometry.polygons import Region
from dmgplan.planning.ordering import COMPARES, Compare
from dmgplan.planning.trajectory import MotionLimits


def _finite(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


@dataclass
class BalanceOptions:
    """Settings shared by balance plans and gaits.

    Attributes
    ----------
    mode : str
        Weight preset of Problem 1: ``torque`` (default, the paper's working mode), ``force`` or ``both``.
    weights : BalanceWeights or None
        Explicit weights (override ``mode``).
    angle_rule : str
        Target (and rest) angle rule at a node: ``clearance`` or ``middle``
        (:func:`dmgplan.balance.angles.target_angle`).
    motion : MotionLimits
        Speed and acceleration limits of the timed trajectory.
    spacing : float
        Pose sampling of the trajectory along slides (m).
    regions : dict {1: Region, 2: Region} or None
        Override the tray config's regions.
    tie_tol : TieSlack or None
        Among node pairs whose torque and force errors are within these slacks (N m, N) of the
        optimum pair's, take the one needing the least sliding
        (:func:`dmgplan.balance.tiebreak.least_sliding_within_slack`); None keeps the solver's pair.
    """

    mode: Mode = "torque"
    weights: BalanceWeights | None = None
    angle_rule: AngleRule = "clearance"
    motion: MotionLimits = field(default_factory=MotionLimits)
    spacing: float = 0.002
    regions: dict[int, Region] | None = None
    tie_tol: TieSlack | None = field(default_factory=TieSlack)

    def check(self) -> None:
        """Raise :class:`InputError` for an unknown name or a value out of range."""
        if self.weights is None and self.mode not in MODES:
            raise InputError(f"unknown balancing mode {self.mode!r}; choose one of {', '.join(MODES)}")
        if self.angle_rule not in ANGLE_RULES:
            raise InputError(f"unknown target-angle rule {self.angle_rule!r}; choose one of {', '.join(ANGLE_RULES)}")
        if not (_finite(self.spacing) and self.spacing > 0):
            raise InputError(f"the trajectory spacing must be a positive number of metres, got {self.spacing!r}")
        if self.tie_tol is not None and not isinstance(self.tie_tol, TieSlack):
            raise InputError(f"the tie-break slack must be a TieSlack in N m and N, or None, got {self.tie_tol!r}")


@dataclass
class PlanOptions(BalanceOptions):
    """Options of a balance plan (besides those of :class:`BalanceOptions`).

    Attributes
    ----------
    solver : str
        ``grid``, ``slsqp`` or ``grid+slsqp``.
    compare : str
        Algorithm 1 comparison: ``cost`` (total length with penalties) or ``size`` (node count).
    penalty_factor : float
        Cost multiplier of edges whose slide hits an obstacle.
    block : bool
        Block such edges instead.
    strict : bool
        Raise :class:`LimitExceededError` when the plan exceeds an arm's limit.
    all_solvers : bool
        Also run every solver on the problem and report each one's J, errors, iterations and time.
    com_cov : ndarray, shape (3, 3), or None
        COM covariance (m^2): the targets minimise the expected cost over ``N(com, com_cov)``
        (:mod:`dmgplan.balance.robust`) and the plan reports the errors' rms and 95 % bounds.
    tolerances : Tolerances or None
        Take the least-sliding pair within these balance tolerances instead of the optimum
        (:class:`dmgplan.planning.tolerance.Tolerances`); with ``com_cov`` they apply to the 95 % bounds.
    search_time_limit : float or None
        Seconds after which the target searches stop and report that they were not exhaustive: the
        complete motion search (:mod:`dmgplan.planning.search`), tolerance mode's motion search
        (:mod:`dmgplan.planning.tolerance_motion`) and its least-sliding proof. None: the proof runs
        to the end; the motion searches (after a blocked motion or penalised slides) stop after
        :data:`dmgplan.planning.search.PENALISED_SEARCH_TIME_LIMIT` (5 s) and keep the best sliding
        plan they have, or refuse.
    search_pair_limit : int or None
        Pairs whose motion those motion searches check (the preferred one included) before they
        stop: a budget that gives the same plan on every run, used instead of their default 5 s. None: :data:`dmgplan.planning.search.PENALISED_SEARCH_PAIR_LIMIT` when
        ``DMGPLAN_DETERMINISTIC=1`` is set, else the clock's limit
        (:func:`dmgplan.planning.search.search_budget`).
    """

    solver: SolverName = "grid"
    compare: Compare = "cost"
    penalty_factor: float = DEFAULT_FACTOR
    block: bool = False
    strict: bool = False
    all_solvers: bool = False
    com_cov: Any = None
    tolerances: Any = None
    search_time_limit: float | None = None
    search_pair_limit: int | None = None

    def check(self) -> None:
        """Raise :class:`InputError` for an unknown name or a value out of range (as
        :meth:`dmgplan.gait.options.GaitOptions.check`); :class:`~dmgplan.planning.planner.Planner` calls it."""
        super().check()
        if self.solver not in SOLVERS:
            raise InputError(f"unknown solver {self.solver!r}; choose one of {', '.join(SOLVERS)}")
        if self.compare not in COMPARES:
            raise InputError(f"compare must be 'cost' or 'size', got {self.compare!r}")
        if not (_finite(self.penalty_factor) and self.penalty_factor >= 1.0):
            raise InputError(f"penalty factor must be a number >= 1, got {self.penalty_factor}")
        if self.search_time_limit is not None and not (_finite(self.search_time_limit) and self.search_time_limit >= 0):
            raise InputError(f"the search time limit must be a number of seconds >= 0 or None, "
                             f"got {self.search_time_limit!r}")
        n = self.search_pair_limit
        if n is not None and (isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1):
            raise InputError(f"the search pair limit must be a whole number >= 1 or None, got {n!r}")
