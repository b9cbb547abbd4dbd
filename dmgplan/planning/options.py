"""Options of the balance plan and of the gait planner, and the part they share.

Both turn a COM into target grasps by WB Problem 1 (weights, regions, the least-sliding tie-break),
choose target orientations and time the motion; :class:`BalanceOptions` holds those settings once,
:class:`PlanOptions` adds Algorithm 1's and :class:`dmgplan.gait.options.GaitOptions` the search's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from dmgplan.balance.tiebreak import TieSlack
from dmgplan.balance.weights import BalanceWeights
from dmgplan.dmg.obstacles import DEFAULT_FACTOR
from dmgplan.geometry.polygons import Region
from dmgplan.planning.trajectory import MotionLimits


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

    mode: str = "torque"
    weights: BalanceWeights | None = None
    angle_rule: str = "clearance"
    motion: MotionLimits = field(default_factory=MotionLimits)
    spacing: float = 0.002
    regions: dict[int, Region] | None = None
    tie_tol: TieSlack | None = field(default_factory=TieSlack)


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
        complete motion search (:mod:`dmgplan.planning.search`) and the tolerance mode's search.
        None: they run to the end.
    """

    solver: str = "grid"
    compare: str = "cost"
    penalty_factor: float = DEFAULT_FACTOR
    block: bool = False
    strict: bool = False
    all_solvers: bool = False
    com_cov: Any = None
    tolerances: Any = None
    search_time_limit: float | None = None
