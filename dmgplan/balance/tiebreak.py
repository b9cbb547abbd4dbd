"""The least-sliding tie-break among near-optimal target pairs.

Torque balancing has a continuum of optima (every grasp line through the COM balances), so among
the pairs whose cost is within a tolerance of the optimum the planner takes the one that needs the
least sliding (docs/theory.md, tie-break).
"""

from __future__ import annotations

import math

import numpy as np

from dmgplan.balance.cost import pair_chunks, pair_cost_matrix
from dmgplan.balance.problem import BalanceProblem
from dmgplan.errors import InfeasibleError

# ---------------------------------------------------------------------------- near-optimal pairs
DEFAULT_TIE_TOL = 1e-6
"""Default cost slack per unit weight for :func:`least_motion_pair` (see there)."""

DEFAULT_MOTION_WEIGHT = 1e-2
"""Default weight (1/m^2, per unit of alpha + beta) of the sliding term in
:func:`least_motion_pair`."""


def least_motion_pair(problem: BalanceProblem, J_star: float, tol: float = DEFAULT_TIE_TOL,
                      motion_weight: float = DEFAULT_MOTION_WEIGHT, pair_costs: np.ndarray | None = None,
                      pair_cost=None) -> tuple[int, int, float]:
    """Among node pairs as balanced as the optimum, the one needing the least sliding.

    Torque balancing has a whole family of optimal pairs (every grasp line through the COM), and a
    COM above the grasp plane adds the same constant to every pair, so the strict argmin over the
    DMG is decided by round-off among near-ties and jumps with millimetre changes of the COM. This
    minimises ``J + motion_weight * (alpha + beta) * D`` over the pairs with
    ``J <= J_star + tol * (alpha + beta)`` (by default ``|r_a|`` within about 1 mm, or
    ``r1' - r2'`` within about 0.001 in force mode: 10 x^2 <= 1e-6 x 10, of the optimum), where ``D`` (m^2) is the sum of squared
    distances of the grasp points from the start grasps (the smaller of the two assignments of the
    grippers, as Algorithm 1 may swap them). The regularised minimum moves smoothly with the COM.

    ``pair_costs`` (shape (n1, n2), e.g. :attr:`SolverResult.pair_costs` of the grid solver on the
    same problem) saves recomputing the costs. ``pair_cost`` (callable ``(P1, P2) -> (n1, n2)``
    costs, e.g. the expected cost of :mod:`dmgplan.balance.robust`) replaces the cost at the COM.

    Returns
    -------
    node1, node2, J : int, int, float
    """
    w = problem.weights
    scale = w.alpha + w.beta
    slack = J_star + tol * scale
    lam = motion_weight * scale
    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    s1, s2 = gp[problem.start[1]], gp[problem.start[2]]
    P1, P2 = gp[c1], gp[c2]
    best = (math.inf, -1, -1, math.inf)
    d1a = np.sum((P1 - s1) ** 2, axis=1)
    d1b = np.sum((P1 - s2) ** 2, axis=1)
    d2a = np.sum((P2 - s2) ** 2, axis=1)
    d2b = np.sum((P2 - s1) ** 2, axis=1)
    if pair_cost is None:
        def pair_cost(A, B):
            return pair_cost_matrix(A, B, problem.p_com, w, problem.f_com)
    if pair_costs is not None and pair_costs.shape == (len(c1), len(c2)):
        chunks = [slice(0, len(c1))]
    else:
        pair_costs = None
        chunks = pair_chunks(len(c1), len(c2))
    for sl in chunks:
        a = sl.start
        J = pair_costs if pair_costs is not None else pair_cost(P1[sl], P2)
        # only the pairs within the slack (few), in row-major order so that ties go as over the
        # whole matrix: to the first pair
        # (flat indices split by divmod: the same (i, j) in the same order as np.nonzero of the 2-D
        # mask, several times faster)
        ii, jj = np.divmod(np.flatnonzero(J <= slack), J.shape[1])
        if len(ii) == 0:
            continue
        motion = np.minimum(d1a[a + ii] + d2a[jj], d1b[a + ii] + d2b[jj])
        score = J[ii, jj] + lam * motion
        k = int(np.argmin(score))
        if score[k] < best[0]:
            best = (float(score[k]), a + int(ii[k]), int(jj[k]), float(J[ii[k], jj[k]]))
    if best[1] < 0:
        raise InfeasibleError("no node pair reaches the optimum's cost; the optimum is not a DMG node pair")
    return int(c1[best[1]]), int(c2[best[2]]), best[3]
