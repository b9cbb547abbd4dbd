"""The least-sliding tie-break among near-optimal target pairs, with slacks in physical units.

Torque balancing has a continuum of optima (every grasp line through the COM balances), so among
the pairs whose torque error (N m) and force error (N) are within slacks of the optimum pair's the
planner takes the one that needs the least sliding (docs/theory.md#tie-break). A slack in newtons
and newton metres means the same on every DMG: a finer DMG cannot give a worse-balanced plan than
the optimum by more than the slacks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmgplan.balance.cost import pair_chunks, pair_cost_matrix, penalty
from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.pruning import pairs_within
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.mechanics.wrench import pair_distances2, pair_geometry

# ---------------------------------------------------------------------------- slack in physical units
DEFAULT_TORQUE_SLACK = 1e-3
"""Default torque slack (N m) of :class:`TieSlack`."""

DEFAULT_FORCE_SLACK = 0.05
"""Default force slack (N) of :class:`TieSlack`."""


@dataclass(frozen=True)
class TieSlack:
    """How much worse than the optimum pair a pair may balance and still be taken for less sliding.

    Attributes
    ----------
    torque : float
        Slack on the torque error ``|tau_e|`` (N m, WB eq. 9); with a COM covariance, on its rms.
    force : float
        Slack on the force error ``|f_e|`` (N, WB eq. 9); with a COM covariance, on its rms.
    """

    torque: float = DEFAULT_TORQUE_SLACK
    force: float = DEFAULT_FORCE_SLACK

    def __post_init__(self):
        for name, v, unit in (("torque", self.torque, "N m"), ("force", self.force, "N")):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not (math.isfinite(v) and v >= 0):
                raise InputError(f"the {name} slack must be a finite number >= 0 ({unit}), got {v!r}")

    def to_dict(self) -> dict[str, float]:
        return {"torque_Nm": float(self.torque), "force_N": float(self.force)}


@dataclass(frozen=True)
class TieChoice:
    """The pair the tie-break keeps and what it is compared with (all errors in N m and N).

    ``torque_error_Nm``/``force_error_N`` and the optimum's are the errors at the COM, or their rms
    under a COM covariance (``applies_to`` says which); ``sliding_m`` is the straight-line sliding
    estimate (m) of the pair kept and ``solver_sliding_m`` that of the optimum pair.
    """

    slack: TieSlack
    solver_nodes: tuple[int, int]
    nodes: tuple[int, int]
    J: float
    torque_error_Nm: float
    force_error_N: float
    optimum_torque_error_Nm: float
    optimum_force_error_N: float
    sliding_m: float
    solver_sliding_m: float
    pairs_within: int
    applies_to: str

    def to_dict(self) -> dict[str, Any]:
        return {"slack": self.slack.to_dict(), "applies_to": self.applies_to,
                "solver_nodes": list(self.solver_nodes), "nodes": list(self.nodes), "J": self.J,
                "torque_error_Nm": self.torque_error_Nm, "force_error_N": self.force_error_N,
                "optimum_torque_error_Nm": self.optimum_torque_error_Nm,
                "optimum_force_error_N": self.optimum_force_error_N,
                "sliding_m": self.sliding_m, "solver_sliding_m": self.solver_sliding_m,
                "pairs_within": self.pairs_within,
                "rule": "least sliding among pairs whose torque and force errors are within the slacks of the optimum's"}


def pair_error_matrices(P1, P2, p_com, f_com, cov=None) -> tuple[np.ndarray, np.ndarray]:
    """Torque and force errors of all pairs ``(P1[i], P2[j])``, each shape (n1, n2) (WB eq. 9).

    ``|tau_e| = |f_com| |r_a x f_hat|`` (N m) and ``|f_e| = |f_com| |r1' - r2'|`` (N) at the COM;
    with a COM covariance ``cov`` (m^2) their rms values (:func:`dmgplan.balance.robust.pair_moments`).
    ``inf`` where ``p1 == p2``.
    """
    P1, P2 = np.asarray(P1, float), np.asarray(P2, float)
    if cov is not None:
        from dmgplan.balance.robust import pair_moments

        m = pair_moments(P1, P2, p_com, cov, f_com, bounds=False)
        t, f = m.torque_rms, m.force_rms
    else:
        W = float(np.linalg.norm(f_com))
        g = pair_geometry(P1, P2, np.asarray(p_com, float), f_com)
        with np.errstate(invalid="ignore"):
            t = W * np.sqrt(g.ra2_perp)
            f = W * np.abs(2.0 * g.r1p - 1.0)
    bad = ~(pair_distances2(P1, P2) > 0) | np.isnan(t) | np.isnan(f)
    t = np.where(bad, np.inf, t)
    f = np.where(bad, np.inf, f)
    return t, f


def straight_sliding(A, B, s1, s2) -> np.ndarray:
    """Straight-line sliding estimate (m) to target pairs, the tie-break's ranking key.

    The distance from the start grasp points to the targets, summed over both grippers, for the
    better of the two assignments of the grippers (Algorithm 1 may swap which gripper goes where).

    Parameters
    ----------
    A, B : ndarray, shape (k, 3)
        Grasp points (m) of the pairs' first and second nodes.
    s1, s2 : ndarray, shape (3,)
        Start grasp points (m) of grippers 1 and 2.

    Returns
    -------
    ndarray, shape (k,)
        ``min(|A - s1| + |B - s2|, |A - s2| + |B - s1|)`` (m).
    """
    d = np.linalg.norm
    return np.minimum(d(A - s1, axis=1) + d(B - s2, axis=1), d(A - s2, axis=1) + d(B - s1, axis=1))


def _least_sliding_full(problem: BalanceProblem, P1, P2, t_max: float, f_max: float, pen_opt: float,
                        cov) -> tuple[tuple, int]:
    """The least-sliding pair within the bounds over every pair, chunk by chunk: ((sliding, torque
    error, row, column), number of pairs within)."""
    w = problem.weights
    gp = problem.dmg.grasp_points
    s1, s2 = gp[problem.start[1]], gp[problem.start[2]]
    best = (math.inf, math.inf, -1, -1)
    count = 0
    for sl in pair_chunks(len(P1), len(P2)):
        t, f = pair_error_matrices(P1[sl], P2, problem.p_com, problem.f_com, cov)
        ok = (t <= t_max) & (f <= f_max)
        ii, jj = np.divmod(np.flatnonzero(ok), len(P2))
        if w.gamma and len(ii):
            keep = w.gamma * penalty(P2[jj] - P1[sl][ii], w) <= pen_opt + 1e-15
            ii, jj = ii[keep], jj[keep]
        if len(ii) == 0:
            continue
        count += len(ii)
        s = straight_sliding(P1[sl][ii], P2[jj], s1, s2)
        k = int(np.lexsort((t[ii, jj], s))[0])  # least sliding, then the better torque error, then the first
        if (s[k], t[ii[k], jj[k]]) < best[:2]:
            best = (float(s[k]), float(t[ii[k], jj[k]]), sl.start + int(ii[k]), int(jj[k]))
    return best, count


def _least_sliding_pruned(problem: BalanceProblem, P1, P2, t_max: float, f_max: float,
                          pen_opt: float) -> tuple[tuple, int]:
    """:func:`_least_sliding_full` at the COM (no covariance), with the pairs within the bounds from
    :func:`dmgplan.balance.pruning.pairs_within` (the same pairs, errors and choice)."""
    w = problem.weights
    gp = problem.dmg.grasp_points
    s1, s2 = gp[problem.start[1]], gp[problem.start[2]]
    ii, jj, t = pairs_within(P1, P2, problem.p_com, problem.f_com, t_max, f_max, w)
    if w.gamma and len(ii):
        keep = w.gamma * penalty(P2[jj] - P1[ii], w) <= pen_opt + 1e-15
        ii, jj, t = ii[keep], jj[keep], t[keep]
    if len(ii) == 0:
        return (math.inf, math.inf, -1, -1), 0
    s = straight_sliding(P1[ii], P2[jj], s1, s2)
    k = int(np.lexsort((t, s))[0])  # least sliding, then the better torque error, then the first (row-major)
    return (float(s[k]), float(t[k]), int(ii[k]), int(jj[k])), len(ii)


def least_sliding_within_slack(problem: BalanceProblem, optimum: tuple[int, int], slack: TieSlack = TieSlack(),
                               cov=None, pair_cost=None) -> TieChoice:
    """Among pairs balanced within ``slack`` of the optimum pair, the one needing the least sliding.

    Torque balancing has a whole family of optimal pairs (every grasp line through the COM), so the
    argmin over the DMG is decided by round-off among near-ties. This keeps, among the candidate
    pairs whose torque error is at most the optimum pair's plus ``slack.torque``, whose force error
    is at most the optimum's plus ``slack.force`` (both rms with a COM covariance ``cov``, m^2) and
    whose separation penalty (WB eq. 11) is no larger than the optimum's, the pair with the least
    straight-line sliding from the start grasps (either assignment, as Algorithm 1 may swap them);
    ties go to the smaller torque error, then to the first pair in row-major order. The optimum pair itself
    qualifies, so the choice always exists; a finer DMG can then be worse than the optimum by at
    most the slacks.

    Parameters
    ----------
    problem : BalanceProblem
    optimum : (int, int)
        The solver's pair (node ids of grippers 1 and 2).
    slack : TieSlack
    cov : array_like or None
        COM covariance (m^2): the slacks then apply to the rms errors.
    pair_cost : callable or None
        ``(P1, P2) -> (n1, n2)`` costs (e.g. the expected cost); default ``J`` at the COM.
    """
    w = problem.weights
    gp = problem.dmg.grasp_points
    c1, c2 = problem.candidates[1], problem.candidates[2]
    s1, s2 = gp[problem.start[1]], gp[problem.start[2]]
    P1, P2 = gp[c1], gp[c2]
    o1, o2 = int(optimum[0]), int(optimum[1])
    t_opt, f_opt = (float(a[0, 0]) for a in pair_error_matrices(gp[[o1]], gp[[o2]], problem.p_com, problem.f_com, cov))
    pen_opt = float(w.gamma * penalty(gp[o2] - gp[o1], w)) if w.gamma else 0.0
    if pair_cost is None:
        def pair_cost(A, B):
            return pair_cost_matrix(A, B, problem.p_com, w, problem.f_com)
    t_max, f_max = t_opt + slack.torque, f_opt + slack.force
    if cov is None:
        best, count = _least_sliding_pruned(problem, P1, P2, t_max, f_max, pen_opt)
    else:
        best, count = _least_sliding_full(problem, P1, P2, t_max, f_max, pen_opt, cov)
    if best[2] < 0:
        raise InfeasibleError("no node pair is as balanced as the optimum pair; the optimum is not a candidate pair")
    n1, n2 = int(c1[best[2]]), int(c2[best[3]])
    t, f = pair_error_matrices(gp[[n1]], gp[[n2]], problem.p_com, problem.f_com, cov)
    J = float(pair_cost(gp[[n1]], gp[[n2]])[0, 0])
    s_opt = float(straight_sliding(gp[[o1]], gp[[o2]], s1, s2)[0])
    applies = "error at the COM" if cov is None else "rms error under the COM covariance"
    return TieChoice(slack, (o1, o2), (n1, n2), J, float(t[0, 0]), float(f[0, 0]), t_opt, f_opt, best[0], s_opt,
                     count, applies)
