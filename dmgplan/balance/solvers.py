"""Solvers of WB Problem 1: the discrete global grid, SLSQP as in the paper, and grid+SLSQP.

Targets must in the end be DMG nodes (docs/theory.md, Problem 1). Three solvers are offered:

- ``grid`` (default): ``J`` of every pair (candidate node of gripper 1, candidate node of gripper 2),
  evaluated vectorised, with the pairs that bounds rule out skipped
  (:func:`dmgplan.balance.pruning.pruned_grid`, the same pair as the full
  :func:`dmgplan.balance.cost.pair_grid`) -- the discrete global optimum over the graph;
- ``slsqp``: scipy's SLSQP from the start grasps, as in the paper (WB III-C.1), over the x, y of
  each grasp point (z fixed at the grasp plane), then snapped to the best DMG node pair among the
  ``k`` nearest candidates of each gripper;
- ``grid+slsqp``: the grid optimum refined by SLSQP, then snapped (never worse than ``grid``;
  on 1,000 COMs it never found another pair, ``benchmarks/bench_solvers.py``, docs/theory.md#solvers).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np

from dmgplan.balance.cost import cost
from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.pruning import pruned_grid
from dmgplan.balance.weights import BalanceWeights
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.geometry.polygons import Region
from dmgplan.mechanics.wrench import grasp_wrenches

SolverName = Literal["grid", "slsqp", "grid+slsqp"]
"""A solver of Problem 1."""
SOLVERS: tuple[str, ...] = get_args(SolverName)
"""Names of the solvers of Problem 1; ``grid`` is the default."""

DEFAULT_SNAP_K = 9
"""Nearest candidates per gripper considered when snapping a continuous optimum to DMG nodes."""


# ---------------------------------------------------------------------------- solvers
@dataclass
class SolverResult:
    """What one solver of Problem 1 found.

    Attributes
    ----------
    name : str
        ``grid``, ``slsqp`` or ``grid+slsqp``.
    p1, p2 : ndarray, shape (3,)
        Continuous optimum (m): SLSQP's solution, or the grid's node grasp points.
    node1, node2 : int
        DMG target nodes (snapped).
    J : float
        Cost (WB eq. 10) at the node pair.
    J_continuous : float
        Cost at ``(p1, p2)``.
    force_error_N : float
        ``|f_e|`` (N) at the node pair (WB eq. 7).
    torque_error_Nm : float
        ``|tau_e|`` (N m) at the node pair (WB eq. 7).
    iterations : int
        SLSQP iterations (sum over stages), or vectorised chunks for ``grid``.
    time_s : float
        Wall time of the solve, snapping included (s).
    success : bool
        ``grid``: a finite optimum was found. ``slsqp``: SLSQP converged (when False its nodes are
        still the best snapped pair). ``grid+slsqp``: a finite optimum was found -- its nodes are the
        grid's whatever SLSQP did; the message says whether the refinement converged.
    message : str
    pairs_evaluated : int
        Node pairs searched (grid and snapping): the grid's pairs are all of them, each evaluated
        or ruled out by a bound that its cost cannot beat (:mod:`dmgplan.balance.pruning`).
    """

    name: str
    p1: np.ndarray
    p2: np.ndarray
    node1: int
    node2: int
    J: float
    force_error_N: float
    torque_error_Nm: float
    iterations: int
    time_s: float
    success: bool
    message: str
    J_continuous: float = math.nan
    pairs_evaluated: int = 0
    pair_costs: np.ndarray | None = field(default=None, repr=False, compare=False)
    """Cost matrix over the candidate pairs (n1, n2) when a solver computed it whole (not serialised;
    the pruned grid does not)."""

    @property
    def nodes(self) -> tuple[int, int]:
        """``(node1, node2)``."""
        return self.node1, self.node2

    def to_dict(self) -> dict[str, Any]:
        """JSON form (m, N, N m, s)."""
        return {
            "name": self.name,
            "node1": self.node1,
            "node2": self.node2,
            "p1": [float(x) for x in self.p1],
            "p2": [float(x) for x in self.p2],
            "J": _finite_or_none(self.J),
            "J_continuous": _finite_or_none(self.J_continuous),
            "force_error_N": self.force_error_N,
            "torque_error_Nm": self.torque_error_Nm,
            "iterations": self.iterations,
            "pairs_evaluated": self.pairs_evaluated,
            "time_s": self.time_s,
            "success": self.success,
            "message": self.message,
        }


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


def _errors(p1, p2, p_com, f_com) -> tuple[float, float]:
    w = grasp_wrenches(p1, p2, p_com, f_com)
    return float(w.force_error), float(w.torque_error)


def solve_grid(dmg: DMG, candidates1, candidates2, p_com, f_com, weights: BalanceWeights) -> SolverResult:
    """Discrete global optimum of Problem 1 over DMG node pairs (WB eq. 10, docs/theory.md#problem-1).

    Evaluates ``J`` of every pair (node of ``candidates1``, node of ``candidates2``) vectorised,
    in chunks of at most 2^20 pairs.

    Parameters
    ----------
    dmg : DMG
    candidates1, candidates2 : array_like of int, shape (n1,), (n2,)
        Candidate nodes of grippers 1 and 2 (:func:`candidate_nodes`).
    p_com : array_like, shape (3,)
        COM (m).
    f_com : array_like, shape (3,)
        Force at the COM (N), for the reported errors.
    weights : BalanceWeights

    Returns
    -------
    SolverResult
        ``name="grid"``; ties go to the pair listed first.
    """
    t0 = time.perf_counter()
    c1, c2 = _as_candidates(candidates1, 1), _as_candidates(candidates2, 2)
    gp = dmg.grasp_points
    pc = np.asarray(p_com, dtype=float)
    i, j, jmin, chunks = pruned_grid(gp[c1], gp[c2], pc, weights, f_com)
    n1, n2 = int(c1[i]), int(c2[j])
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    return SolverResult(
        "grid", gp[n1].copy(), gp[n2].copy(), n1, n2, jmin, fe, te, chunks, time.perf_counter() - t0,
        bool(math.isfinite(jmin)), f"discrete global optimum over {len(c1)} x {len(c2)} node pairs",
        J_continuous=jmin, pairs_evaluated=len(c1) * len(c2),
    )


def _as_candidates(c, gripper: int) -> np.ndarray:
    a = np.asarray(c, dtype=int).reshape(-1)
    if a.size == 0:
        raise InfeasibleError(f"gripper {gripper}: no target candidate")
    return a


def _region_constraint(region: Region, sl: slice) -> dict:
    """SLSQP inequality ``-g(p) >= 0`` on the x, y at ``sl`` of the variables.

    A convex polygon gives its edges' half-planes (linear, exact: inside iff every signed edge
    distance is >= 0, i.e. ``g(p) <= 0``); any other polygon uses the signed distance itself.
    """
    a = region.polygon
    b = np.roll(a, -1, axis=0)
    e = b - a
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if np.all(cross >= -1e-15):
        L = np.linalg.norm(e, axis=1)
        # inward normal of a CCW edge: (-ey, ex) / |e|
        nrm = np.stack([-e[:, 1], e[:, 0]], axis=1) / L[:, None]
        off = np.sum(nrm * a, axis=1)
        A = np.zeros((len(a), 4))
        A[:, sl] = nrm

        return {"type": "ineq", "fun": lambda x: A @ x - off, "jac": lambda x: A}
    return {"type": "ineq", "fun": lambda x: np.atleast_1d(-region.signed_distance(x[sl]))}


def _slsqp(x0: np.ndarray, z: tuple[float, float], p_com, weights: BalanceWeights, regions, maxiter: int, ftol: float,
           f_com=None):
    """Run SLSQP on ``x = (x1, y1, x2, y2)``; returns scipy's OptimizeResult."""
    from scipy.optimize import minimize

    pc = np.asarray(p_com, dtype=float)
    z1, z2 = z
    h = 1e-7
    eye = np.eye(4) * h

    def points(X):
        X = np.atleast_2d(X)
        p1 = np.stack([X[:, 0], X[:, 1], np.full(len(X), z1)], axis=1)
        p2 = np.stack([X[:, 2], X[:, 3], np.full(len(X), z2)], axis=1)
        return p1, p2

    def fun(x):
        p1, p2 = points(x)
        v = float(cost(p1, p2, pc, weights, f_com)[0])
        return v if math.isfinite(v) else 1e12

    def jac(x):
        # central differences, one vectorised call of the cost on 8 points
        X = np.concatenate([x + eye, x - eye])
        p1, p2 = points(X)
        v = cost(p1, p2, pc, weights, f_com)
        v = np.where(np.isfinite(v), v, 1e12)
        return (v[:4] - v[4:]) / (2 * h)

    cons = [_region_constraint(regions[0], slice(0, 2)), _region_constraint(regions[1], slice(2, 4))]
    return minimize(fun, np.asarray(x0, float), jac=jac, method="SLSQP", constraints=cons,
                    options={"maxiter": int(maxiter), "ftol": float(ftol)})


def _snap(dmg: DMG, c1: np.ndarray, c2: np.ndarray, p1, p2, p_com, weights: BalanceWeights, k: int,
          extra: tuple[int, int] | None = None, f_com=None) -> tuple[int, int, float, int]:
    """Best node pair among the ``k`` candidates of each gripper nearest (x, y) to ``p1``, ``p2``
    (plus the ``extra`` pair). Ties go to the pair closest to ``(p1, p2)``.

    Returns (node1, node2, J, pairs evaluated).
    """
    gp = dmg.grasp_points
    near = []
    for c, p in ((c1, p1), (c2, p2)):
        d = np.linalg.norm(gp[c, :2] - np.asarray(p, float)[:2], axis=1)
        kk = min(int(k), len(c))
        sel = np.argpartition(d, kk - 1)[:kk] if kk < len(c) else np.arange(len(c))
        near.append(c[sel])
    n1 = near[0]
    n2 = near[1]
    if extra is not None:
        n1 = np.union1d(n1, [extra[0]])
        n2 = np.union1d(n2, [extra[1]])
    J = cost(gp[n1][:, None, :], gp[n2][None, :, :], p_com, weights, f_com)
    jmin = J.min()
    ii, jj = np.nonzero(J <= jmin)
    dist = (np.linalg.norm(gp[n1[ii], :2] - np.asarray(p1, float)[:2], axis=1)
            + np.linalg.norm(gp[n2[jj], :2] - np.asarray(p2, float)[:2], axis=1))
    b = int(np.argmin(dist))
    return int(n1[ii[b]]), int(n2[jj[b]]), float(jmin), int(J.size)


def _plane_z(dmg: DMG, c: np.ndarray) -> float:
    return float(np.median(dmg.grasp_points[c, 2]))


def solve_slsqp(dmg: DMG, candidates1, candidates2, p_com, f_com, weights: BalanceWeights,
                regions: Sequence[Region], start: Sequence[int], *, k: int = DEFAULT_SNAP_K,
                maxiter: int = 200, ftol: float = 1e-12) -> SolverResult:
    """Problem 1 by SLSQP from the start grasps, as in the paper (WB III-C.1), then snapped.

    Optimises the x, y of both grasp points (z fixed at each gripper's grasp plane: the median z of
    its candidates' grasp points) subject to ``g_i(p_i) <= 0`` (:func:`_region_constraint`), with a
    central-difference gradient. A single local solve: it may return a poor local optimum (docs/theory.md#problem-1).
    The continuous optimum is then snapped to the best node pair among the ``k`` candidates of each
    gripper nearest to it.

    Parameters
    ----------
    dmg : DMG
    candidates1, candidates2 : array_like of int
        Candidate nodes of grippers 1 and 2.
    p_com : array_like, shape (3,)
        COM (m).
    f_com : array_like, shape (3,)
        Force at the COM (N).
    weights : BalanceWeights
    regions : (Region, Region)
        ``g1``, ``g2``.
    start : (int, int)
        Start nodes (their grasp points are the initial guess).
    k : int
        Candidates per gripper considered when snapping (``k * k`` pairs evaluated).
    maxiter, ftol : int, float
        SLSQP options.

    Returns
    -------
    SolverResult
        ``name="slsqp"``.
    """
    t0 = time.perf_counter()
    c1, c2 = _as_candidates(candidates1, 1), _as_candidates(candidates2, 2)
    gp = dmg.grasp_points
    pc = np.asarray(p_com, dtype=float)
    s1, s2 = int(start[0]), int(start[1])
    x0 = np.concatenate([gp[s1, :2], gp[s2, :2]])
    z = (_plane_z(dmg, c1), _plane_z(dmg, c2))
    res = _slsqp(x0, z, pc, weights, regions, maxiter, ftol, f_com)
    p1 = np.array([res.x[0], res.x[1], z[0]])
    p2 = np.array([res.x[2], res.x[3], z[1]])
    n1, n2, jn, pairs = _snap(dmg, c1, c2, p1, p2, pc, weights, k, f_com=f_com)
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    jc = float(cost(p1, p2, pc, weights, f_com))
    return SolverResult(
        "slsqp", p1, p2, n1, n2, jn, fe, te, int(res.nit), time.perf_counter() - t0, bool(res.success),
        f"SLSQP from start nodes ({s1}, {s2}): {res.message}; snapped to the best of {pairs} nearby node pairs",
        J_continuous=jc, pairs_evaluated=pairs,
    )


def solve_grid_slsqp(dmg: DMG, candidates1, candidates2, p_com, f_com, weights: BalanceWeights,
                     regions: Sequence[Region], *, k: int = DEFAULT_SNAP_K, maxiter: int = 200,
                     ftol: float = 1e-12) -> SolverResult:
    """Problem 1 by the grid optimum refined by SLSQP, then snapped (docs/theory.md#solvers).

    The grid's node pair is the start of SLSQP; the refined continuous optimum is snapped to the
    best pair among its ``k`` nearest candidates per gripper **and the grid pair**, so that the
    result is never worse than :func:`solve_grid` (equal ``J``; among equal-cost pairs the one
    nearest the continuous optimum is kept). Parameters as :func:`solve_slsqp`.

    Returns
    -------
    SolverResult
        ``name="grid+slsqp"``; ``iterations`` are SLSQP's, ``pairs_evaluated`` grid + snapping.
    """
    t0 = time.perf_counter()
    g = solve_grid(dmg, candidates1, candidates2, p_com, f_com, weights)
    c1, c2 = _as_candidates(candidates1, 1), _as_candidates(candidates2, 2)
    gp = dmg.grasp_points
    pc = np.asarray(p_com, dtype=float)
    z = (_plane_z(dmg, c1), _plane_z(dmg, c2))
    x0 = np.concatenate([gp[g.node1, :2], gp[g.node2, :2]])
    res = _slsqp(x0, z, pc, weights, regions, maxiter, ftol, f_com)
    p1 = np.array([res.x[0], res.x[1], z[0]])
    p2 = np.array([res.x[2], res.x[3], z[1]])
    jc = float(cost(p1, p2, pc, weights, f_com))
    if not (math.isfinite(jc) and jc <= g.J_continuous + 1e-15):
        # SLSQP drifted (e.g. outside the regions): keep the grid's point as the continuous optimum
        p1, p2, jc = g.p1.copy(), g.p2.copy(), g.J_continuous
    n1, n2, jn, pairs = _snap(dmg, c1, c2, p1, p2, pc, weights, k, extra=(g.node1, g.node2), f_com=f_com)
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    status = "converged" if res.success else "did not converge"
    return SolverResult(
        "grid+slsqp", p1, p2, n1, n2, jn, fe, te, int(res.nit), time.perf_counter() - t0, bool(math.isfinite(jn)),
        f"grid optimum ({g.node1}, {g.node2}) refined by SLSQP ({status}: {res.message}); snapped to the best "
        f"of {pairs} nearby node pairs", J_continuous=jc, pairs_evaluated=g.pairs_evaluated + pairs,
        pair_costs=g.pair_costs,
    )


def solve(problem: BalanceProblem, solver: str = "grid", *, k: int = DEFAULT_SNAP_K) -> SolverResult:
    """Solve Problem 1 with a named solver (``grid``, ``slsqp`` or ``grid+slsqp``).

    Raises :class:`InputError` for an unknown solver name.
    """
    p = problem
    args = (p.dmg, p.candidates[1], p.candidates[2], p.p_com, p.f_com, p.weights)
    regs = (p.regions[1], p.regions[2])
    if solver == "grid":
        return solve_grid(*args)
    if solver == "slsqp":
        return solve_slsqp(*args, regs, (p.start[1], p.start[2]), k=k)
    if solver == "grid+slsqp":
        return solve_grid_slsqp(*args, regs, k=k)
    raise InputError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")


def solve_all(problem: BalanceProblem, solvers: Sequence[str] = SOLVERS, *, k: int = DEFAULT_SNAP_K) -> dict[str, SolverResult]:
    """Run several solvers on one problem (for the per-solver report); keys are solver names."""
    return {s: solve(problem, s, k=k) for s in solvers}
