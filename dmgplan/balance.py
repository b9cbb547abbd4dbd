"""Target grasps that balance the wrenches of two arms (WB Problem 1, eq. 10-11; SPEC 5).

Problem 1 of the wrench-balancing paper chooses grasp points ``p1`` (gripper 1) and ``p2``
(gripper 2) minimising (WB eq. 10)::

    J(p1, p2) = alpha (r1' - r2')^2 + beta |r_a|^2 + gamma c(p_r)   s.t.  g1(p1) <= 0,  g2(p2) <= 0

with the stick projections ``r1', r2'`` (dimensionless, WB eq. 3), the COM offset from the grasp
line ``r_a`` (m, WB eq. 5), ``p_r = p2 - p1`` and the separation penalty ``c`` (m^2, WB eq. 11).
``J`` is therefore a sum of a dimensionless term, ``beta`` times metres squared and ``gamma`` times
metres squared, exactly as printed (SPEC 5); the paper's weights assume SI units.

Targets must in the end be DMG nodes. Three solvers are offered (SPEC 5):

- ``grid``: ``J`` of every pair (candidate node of gripper 1, candidate node of gripper 2),
  evaluated vectorised -- the discrete global optimum over the graph;
- ``slsqp``: scipy's SLSQP from the start grasps, as in the paper (WB III-C.1), over the x, y of
  each grasp point (z fixed at the grasp plane), then snapped to the best DMG node pair among the
  ``k`` nearest candidates of each gripper;
- ``grid+slsqp`` (default): the grid optimum refined by SLSQP, then snapped (never worse than
  ``grid``).

A gripper's candidates are the nodes whose grasp point lies in its region ``g_i`` and in the
component of its start node (a finger cannot leave its component). The target *angle* at a node is
redundant for the balance; :func:`target_angle` picks the angle of the node's arc that keeps the
palm farthest from the tray (WB III-C.1: "maximizes the distance between the gripper and the edge
of the tray"), or the arc's middle.

Grasp points are the middle of each pinch, :attr:`dmgplan.dmg.DMG.grasp_points` (m, tray frame).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import InitVar, dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

from .arcs import TWO_PI, arc_length, arc_middle, wrap
from .collision import tray_object
from .config import Region
from .dmg import DMG
from .errors import InfeasibleError, InputError
from .wrench import com_offset, grasp_wrenches, gravity_force, stick_projections

PENALTIES = ("continuous", "paper")
"""Names of the separation penalties ``c(p_r)`` (WB eq. 11)."""

MODES = ("force", "torque", "both")
"""Names of the weight presets (WB VI: force and torque balancing experiments)."""

SOLVERS = ("grid", "slsqp", "grid+slsqp")
"""Names of the solvers of Problem 1; ``grid+slsqp`` is the default."""

ANGLE_RULES = ("clearance", "middle")
"""Rules of :func:`target_angle`."""

DEFAULT_SNAP_K = 9
"""Nearest candidates per gripper considered when snapping a continuous optimum to DMG nodes."""

_MAX_PAIRS_PER_CHUNK = 1 << 20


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


# ---------------------------------------------------------------------------- cost
def penalty_paper(p_r, d_min: float) -> np.ndarray:
    """Separation penalty exactly as printed (WB eq. 11), vectorised.

    ``c(p_r) = 0`` if ``|p_r| > d_min``, else ``|p_r - d_min 1|^2`` with ``1 = (1, 1, 1)``.
    The penalty jumps at ``|p_r| = d_min`` (it is not 0 there), which hurts gradient methods.

    Parameters
    ----------
    p_r : array_like, shape (..., 3)
        ``p2 - p1`` (m).
    d_min : float
        Separation threshold (m).

    Returns
    -------
    ndarray, shape (...)
        Penalty (m^2).
    """
    pr = np.asarray(p_r, dtype=float)
    n = np.linalg.norm(pr, axis=-1)
    return np.where(n > d_min, 0.0, np.sum((pr - d_min) ** 2, axis=-1))


def penalty_continuous(p_r, d_min: float) -> np.ndarray:
    """Continuous separation penalty (SPEC 5): ``(d_min - |p_r|)^2`` if ``|p_r| < d_min``, else 0.

    Parameters
    ----------
    p_r : array_like, shape (..., 3)
        ``p2 - p1`` (m).
    d_min : float
        Separation threshold (m).

    Returns
    -------
    ndarray, shape (...)
        Penalty (m^2); continuous with a continuous gradient at ``|p_r| = d_min``.
    """
    n = np.linalg.norm(np.asarray(p_r, dtype=float), axis=-1)
    return np.where(n < d_min, (d_min - n) ** 2, 0.0)


def penalty(p_r, weights: BalanceWeights) -> np.ndarray:
    """``c(p_r)`` (m^2, shape (...)) of the weights' penalty kind (WB eq. 11 / SPEC 5)."""
    fn = penalty_paper if weights.penalty == "paper" else penalty_continuous
    return fn(p_r, weights.d_min)


def cost(p1, p2, p_com, weights: BalanceWeights) -> np.ndarray:
    """Cost of Problem 1 (WB eq. 10) for grasp pairs, vectorised over leading dimensions.

    ``J = alpha (r1' - r2')^2 + beta |r_a|^2 + gamma c(p_r)``, with ``r1', r2'`` from WB eq. 3,
    ``r_a`` from WB eq. 5 and ``c`` from WB eq. 11 (see :class:`BalanceWeights`).

    Parameters
    ----------
    p1, p2 : array_like, shape (..., 3)
        Grasp points of grippers 1 and 2 (m, tray frame); they broadcast together.
    p_com : array_like, shape (..., 3)
        Centre of mass (m).
    weights : BalanceWeights

    Returns
    -------
    ndarray, shape (...)
        ``J``; ``inf`` where ``p1 == p2`` (the grasp line is undefined).

    Notes
    -----
    ``r_a`` is the full 3-D offset of the COM from the grasp line, as printed: a COM at height
    ``dz`` above the grasp plane adds the constant ``beta dz^2`` to every pair (it does not move
    the optimum), while the torque error ``|r_a x f_com|`` only sees the horizontal part.
    """
    p1, p2, pc = (np.asarray(a, dtype=float) for a in (p1, p2, p_com))
    r1p, r2p = stick_projections(p1, p2, pc)
    j = weights.gamma * penalty(p2 - p1, weights)
    if weights.alpha:
        j = j + weights.alpha * (r1p - r2p) ** 2
    if weights.beta:
        ra = com_offset(p1, p2, pc)
        j = j + weights.beta * np.sum(ra * ra, axis=-1)
    j = np.asarray(j, dtype=float)
    return np.where(np.isnan(j), np.inf, j)


# ---------------------------------------------------------------------------- problem
def combined_com(tray_com, tray_mass: float, object_mass, object_com) -> np.ndarray:
    """Centre of mass of the tray plus objects on it (mass-weighted mean).

    Parameters
    ----------
    tray_com : array_like, shape (3,)
        The tray's own COM (m, tray frame).
    tray_mass : float
        The tray's mass (kg), > 0 (the paper's tray with grippers and sensors: about 0.6 kg).
    object_mass : float or array_like, shape (K,)
        Masses of the objects (kg), >= 0.
    object_com : array_like, shape (3,) or (K, 3)
        Their COMs (m).

    Returns
    -------
    ndarray, shape (3,)
        Combined COM (m); the total mass is ``tray_mass + sum(object_mass)``.

    Raises
    ------
    InputError
        Non-finite values, ``tray_mass <= 0`` or a negative object mass.
    """
    tc = np.asarray(tray_com, dtype=float).reshape(3)
    om = np.atleast_1d(np.asarray(object_mass, dtype=float))
    oc = np.asarray(object_com, dtype=float).reshape(-1, 3)
    if len(oc) != len(om):
        raise InputError(f"{len(om)} object masses but {len(oc)} object COMs")
    if not (np.all(np.isfinite(tc)) and np.all(np.isfinite(oc)) and np.all(np.isfinite(om)) and math.isfinite(tray_mass)):
        raise InputError("COMs and masses must be finite numbers")
    if tray_mass <= 0:
        raise InputError(f"the tray's mass must be positive, got {tray_mass} kg")
    if np.any(om < 0):
        raise InputError(f"object masses must be >= 0 kg, got {om.tolist()}")
    total = tray_mass + om.sum()
    return (tray_mass * tc + (om[:, None] * oc).sum(axis=0)) / total


def candidate_nodes(dmg: DMG, region: Region, start_node: int, gripper: int = 1, region_name=None) -> np.ndarray:
    """Target candidates of one gripper: nodes whose grasp point lies in ``region`` and in the
    component of ``start_node``.

    Parameters
    ----------
    dmg : DMG
    region : Region
        ``g_i`` of this gripper (``Region.contains``, boundary included).
    start_node : int
        The gripper's start node; its finger cannot leave its component.
    gripper : int
        1 or 2, for messages.
    region_name : str, optional
        Name of the region in messages (default ``region <gripper>``).

    Returns
    -------
    ndarray of int, shape (M,)
        Sorted node ids, ``M >= 1``.

    Raises
    ------
    InfeasibleError
        No node qualifies (the message names the gripper and the region).
    """
    gp = dmg.grasp_points
    inside = region.contains(gp[:, :2]) if dmg.n_nodes else np.zeros(0, bool)
    comp = dmg.component[int(start_node)]
    cand = np.flatnonzero(inside & (dmg.component == comp))
    if cand.size == 0:
        rname = region_name or f"region {gripper}"
        lo = np.round(region.bounds, 4).tolist()
        why = ("no DMG node lies in it" if not inside.any()
               else f"its {int(inside.sum())} nodes are all outside component {comp} of the start node {int(start_node)}")
        raise InfeasibleError(f"gripper {gripper}: no target candidate in {rname} (bounds {lo} m): {why}")
    return cand


@dataclass
class BalanceProblem:
    """An instance of Problem 1 on a DMG (WB eq. 10-11).

    Attributes
    ----------
    dmg : DMG
    tray : Tray or None
        The tray (used by :func:`target_angle` and for provenance).
    p_com : ndarray, shape (3,)
        Centre of mass of tray plus objects (m, tray frame).
    mass_total : float
        Total mass (kg), > 0.
    f_com : ndarray, shape (3,)
        Force at the COM, ``m g`` (N).
    weights : BalanceWeights
    regions : dict {1: Region, 2: Region}
        ``g1``, ``g2``.
    start : dict {1: int, 2: int}
        Start nodes of grippers 1 and 2.
    candidates : dict {1: ndarray of int, 2: ndarray of int}
        Computed: each gripper's target candidates (:func:`candidate_nodes`).

    Raises
    ------
    InputError
        Non-finite COM or force, ``mass_total <= 0``, bad start node.
    InfeasibleError
        A gripper has no candidate.
    """

    dmg: DMG
    tray: Any
    p_com: np.ndarray
    mass_total: float
    f_com: np.ndarray
    weights: BalanceWeights
    regions: dict[int, Region]
    start: dict[int, int]
    candidates: dict[int, np.ndarray] = field(init=False, repr=False)
    reuse_candidates: InitVar[dict[int, np.ndarray] | None] = None

    def __post_init__(self, reuse_candidates=None):
        pc = np.asarray(self.p_com, dtype=float).reshape(-1)
        if pc.size != 3:
            raise InputError(f"the COM must have 3 coordinates (m), got {pc.size}")
        if not np.all(np.isfinite(pc)):
            raise InputError(f"the COM must be finite, got {pc.tolist()}")
        self.p_com = pc
        m = self.mass_total
        if isinstance(m, bool) or not isinstance(m, (int, float, np.floating, np.integer)) or not math.isfinite(m):
            raise InputError(f"the total mass must be a finite number (kg), got {m!r}")
        if m <= 0:
            raise InputError(f"the total mass must be positive, got {m} kg")
        self.mass_total = float(m)
        fc = np.asarray(self.f_com, dtype=float).reshape(-1)
        if fc.size != 3 or not np.all(np.isfinite(fc)):
            raise InputError(f"f_com must be 3 finite numbers (N), got {fc.tolist()}")
        self.f_com = fc
        if not isinstance(self.weights, BalanceWeights):
            raise InputError("weights must be a BalanceWeights")
        if self.dmg.n_nodes == 0:
            raise InfeasibleError("the DMG has no nodes: no grasp is possible on this tray")
        for i in (1, 2):
            if i not in self.regions:
                raise InputError(f"no region for gripper {i}")
            if i not in self.start:
                raise InputError(f"no start node for gripper {i}")
        self.start = {i: self.dmg.node_id(self.start[i]) for i in (1, 2)}
        gp = self.dmg.grasp_points
        if np.linalg.norm(gp[self.start[1]] - gp[self.start[2]]) < 1e-9:
            raise InputError(f"grippers 1 and 2 start at the same grasp point (nodes {self.start[1]} and {self.start[2]}); "
                             "give two distinct start grasps")
        if reuse_candidates is not None:  # same DMG, regions and starts (with_com): they do not depend on the COM
            self.candidates = reuse_candidates
        else:
            self.candidates = {i: candidate_nodes(self.dmg, self.regions[i], self.start[i], i) for i in (1, 2)}

    @classmethod
    def create(cls, dmg: DMG, tray, com, *, mass_total: float | None = None, weights: BalanceWeights | None = None,
               mode: str | None = None, regions: Mapping[int, Region] | None = None,
               start: Mapping[int, Any] | Sequence[Any] | None = None) -> BalanceProblem:
        """Problem 1 for a tray, a DMG and a COM, with the tray config's defaults.

        Parameters
        ----------
        dmg : DMG
        tray : Tray
        com : array_like, shape (2,) or (3,)
            COM of tray plus objects (m, tray frame); with two numbers z is the tray's mid-plane
            (:attr:`Tray.mid_z`). See :func:`combined_com`.
        mass_total : float, optional
            Total mass (kg); default the tray's own mass.
        weights : BalanceWeights, optional
            Default :meth:`BalanceWeights.preset` of ``mode`` (default ``torque``).
        mode : str, optional
            ``force``, ``torque`` or ``both`` when ``weights`` is not given.
        regions : mapping {1: Region, 2: Region}, optional
            Default the tray config's regions.
        start : mapping {1: ref, 2: ref} or sequence of 2, optional
            Start grasps: node ids / labels, or points (m) snapped to the nearest node. Default the
            nodes nearest to :meth:`Tray.start_points`.
        """
        c = np.asarray(com, dtype=float).reshape(-1)
        if c.size == 2:
            c = np.array([c[0], c[1], tray.mid_z])
        if c.size != 3:
            raise InputError(f"the COM must have 2 or 3 coordinates (m), got {c.size}")
        if not np.all(np.isfinite(c)):
            raise InputError(f"the COM must be finite, got {c.tolist()}")
        m = tray.config.mass if mass_total is None else mass_total
        if weights is None:
            weights = BalanceWeights.preset(mode or "torque")
        regs = dict(tray.config.regions if regions is None else regions)
        if start is None:
            start = tray.start_points()
        elif not isinstance(start, Mapping):
            start = list(start)
            if len(start) != 2:
                raise InputError(f"give two start grasps (gripper 1 and 2), got {len(start)}")
            start = {1: start[0], 2: start[1]}
        nodes = {i: resolve_start(dmg, start[i], gripper=i) for i in (1, 2)}
        try:
            mf = float(m)
        except (TypeError, ValueError):
            raise InputError(f"the total mass must be a number (kg), got {m!r}") from None
        if not math.isfinite(mf) or mf <= 0:
            raise InputError(f"the total mass must be a positive finite number, got {m} kg")
        f = gravity_force(mf, tray.config.gravity)
        return cls(dmg, tray, c, mf, f, weights, regs, nodes)

    def with_com(self, com, mass_total: float | None = None) -> BalanceProblem:
        """The same problem for another COM (m, shape (3,)) and optionally another total mass (kg).

        The candidates do not depend on the COM and are reused; useful for batches over many COMs.
        """
        m = self.mass_total if mass_total is None else mass_total
        # gravity from the tray when known: f_com / mass_total would carry this problem's round-off
        # into the next (a batch's plans would depend on its first row, shards on where they start)
        cfg = getattr(self.tray, "config", None)
        g = cfg.gravity if cfg is not None else self.f_com / self.mass_total
        return replace(self, p_com=np.asarray(com, float), mass_total=m, f_com=gravity_force(float(m), g),
                       reuse_candidates=self.candidates)

    def evaluate(self, node1: int, node2: int) -> dict[str, float]:
        """Cost and wrenches at a node pair (WB eq. 2, 6, 7, 10).

        Returns
        -------
        dict
            ``J``, ``force_error_N`` (|f_e|), ``torque_error_Nm`` (|tau_e|), ``force1_N``,
            ``force2_N`` (|f1|, |f2|), ``torque1_Nm``, ``torque2_Nm`` (|tau| carried by each arm).
        """
        gp = self.dmg.grasp_points
        p1, p2 = gp[int(node1)], gp[int(node2)]
        w = grasp_wrenches(p1, p2, self.p_com, self.f_com)
        t = float(w.torque)
        return {
            "J": float(cost(p1, p2, self.p_com, self.weights)),
            "force_error_N": float(w.force_error),
            "torque_error_Nm": float(w.torque_error),
            "force1_N": float(w.force1),
            "force2_N": float(w.force2),
            "torque1_Nm": t,
            "torque2_Nm": t,
        }


def resolve_start(dmg: DMG, ref, gripper: int | None = None) -> int:
    """A start grasp as a node id: an id or label (:meth:`DMG.node_id`), or a point (m, 2 or 3
    numbers) snapped to the node with the nearest grasp point.

    A point farther than :func:`start_tolerance` from every node is not on the DMG:
    :class:`InputError` (a start grasp in the wrong unit or beyond the tray must not be snapped).
    """
    if isinstance(ref, (int, np.integer, str)):
        return dmg.node_id(ref)
    p = np.asarray(ref, dtype=float).reshape(-1)
    if p.size not in (2, 3) or not np.all(np.isfinite(p)):
        raise InputError(f"a start grasp is a node id or a point of 2 or 3 finite numbers (m), got {ref!r}")
    n = dmg.nearest_node(p)
    d = float(np.linalg.norm(dmg.grasp_points[n, :p.size] - p))
    tol = start_tolerance(dmg)
    if d > tol:
        who = f" of gripper {gripper}" if gripper is not None else ""
        raise InputError(f"the start grasp{who} at {np.round(p, 4).tolist()} m is not on the DMG: the nearest node ({n}) "
                         f"is {d * 1000:.0f} mm away (more than {tol * 1000:.0f} mm); check the start point and its units")
    return n


def start_tolerance(dmg: DMG) -> float:
    """Largest distance (m) from a start point to its snapped node: 3 DMG steps, at least 25 mm."""
    step = dmg.meta.get("resolution", {}).get("step_m") or 0.02
    return max(0.025, 3.0 * float(step))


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
        Node pairs whose cost was evaluated (grid and snapping).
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
    """Cost matrix over the candidate pairs (n1, n2) when the grid computed it (not serialised)."""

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


def _pair_costs(P1: np.ndarray, P2: np.ndarray, p_com: np.ndarray, weights: BalanceWeights) -> np.ndarray:
    """``J`` of all pairs of rows of P1 (n1, 3) and P2 (n2, 3), shape (n1, n2) (WB eq. 10).

    The same quantities as :func:`cost` (WB eq. 3, 5, 11), computed from (n1, n2) arrays and one
    matrix product instead of (n1, n2, 3) temporaries: with ``d1 = p_com - p1`` and
    ``p_r = p2 - p1``, ``|p_r|^2`` is summed per coordinate, ``d1 . p_r = d1 . p2 - d1 . p1``,
    ``r1' = d1 . p_r / |p_r|^2``, ``r2' = 1 - r1'``, ``|r_a|^2 = |d1|^2 - r1' (d1 . p_r)`` (WB eq. 5,
    Pythagoras), and the printed penalty's ``|p_r - d_min 1|^2 = |p_r|^2 - 2 d_min sum_k p_rk + 3 d_min^2``.
    A pair with ``p1 == p2`` costs ``inf``.
    """
    P1 = np.asarray(P1, dtype=float)
    P2 = np.asarray(P2, dtype=float)
    nn = np.zeros((len(P1), len(P2)))
    for k in range(3):
        diff = P2[None, :, k] - P1[:, None, k]
        nn += diff * diff
    d1 = p_com - P1  # (n1, 3)
    dpr = d1 @ P2.T - np.einsum("ij,ij->i", d1, P1)[:, None]  # d1 . p_r, (n1, n2)
    with np.errstate(invalid="ignore", divide="ignore"):
        r1p = dpr / nn
        if not weights.gamma:
            J = np.zeros(nn.shape)
        elif weights.penalty == "continuous":
            n = np.sqrt(nn)
            J = weights.gamma * np.where(n < weights.d_min, (weights.d_min - n) ** 2, 0.0)
        else:
            d = weights.d_min
            spr = P2.sum(axis=1)[None, :] - P1.sum(axis=1)[:, None]
            J = weights.gamma * np.where(np.sqrt(nn) > d, 0.0, nn - 2 * d * spr + 3 * d * d)
        if weights.alpha:
            J += weights.alpha * (2.0 * r1p - 1.0) ** 2
        if weights.beta:
            ra2 = np.maximum(np.einsum("ij,ij->i", d1, d1)[:, None] - r1p * dpr, 0.0)
            J += weights.beta * ra2
    J[~(nn > 0) | np.isnan(J)] = np.inf
    return J


def _pair_grid(P1: np.ndarray, P2: np.ndarray, p_com, weights: BalanceWeights) -> tuple[int, int, float, int, np.ndarray | None]:
    """Argmin of ``J`` over all pairs of rows of P1 (n1, 3) and P2 (n2, 3), chunked by rows.

    Returns (i, j, J_min, chunks, J) with ties to the smallest (i, j) in row-major order; ``J`` is
    the full (n1, n2) cost matrix when it was computed in one chunk, else None.
    """
    n1, n2 = len(P1), len(P2)
    rows = max(1, _MAX_PAIRS_PER_CHUNK // max(n2, 1))
    best = (0, 0, math.inf)
    chunks = 0
    pc = np.asarray(p_com, dtype=float)
    full = None
    for a in range(0, n1, rows):
        J = _pair_costs(P1[a:a + rows], P2, pc, weights)
        chunks += 1
        if a == 0 and rows >= n1:
            full = J
        k = int(np.argmin(J))
        i, j = divmod(k, n2)
        if J[i, j] < best[2]:
            best = (a + i, j, float(J[i, j]))
    return best[0], best[1], best[2], chunks, full


def solve_grid(dmg: DMG, candidates1, candidates2, p_com, f_com, weights: BalanceWeights) -> SolverResult:
    """Discrete global optimum of Problem 1 over DMG node pairs (WB eq. 10, SPEC 5).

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
    i, j, jmin, chunks, full = _pair_grid(gp[c1], gp[c2], pc, weights)
    n1, n2 = int(c1[i]), int(c2[j])
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    return SolverResult(
        "grid", gp[n1].copy(), gp[n2].copy(), n1, n2, jmin, fe, te, chunks, time.perf_counter() - t0,
        bool(math.isfinite(jmin)), f"discrete global optimum over {len(c1)} x {len(c2)} node pairs",
        J_continuous=jmin, pairs_evaluated=len(c1) * len(c2), pair_costs=full,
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


def _slsqp(x0: np.ndarray, z: tuple[float, float], p_com, weights: BalanceWeights, regions, maxiter: int, ftol: float):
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
        v = float(cost(p1, p2, pc, weights)[0])
        return v if math.isfinite(v) else 1e12

    def jac(x):
        # central differences, one vectorised call of the cost on 8 points
        X = np.concatenate([x + eye, x - eye])
        p1, p2 = points(X)
        v = cost(p1, p2, pc, weights)
        v = np.where(np.isfinite(v), v, 1e12)
        return (v[:4] - v[4:]) / (2 * h)

    cons = [_region_constraint(regions[0], slice(0, 2)), _region_constraint(regions[1], slice(2, 4))]
    return minimize(fun, np.asarray(x0, float), jac=jac, method="SLSQP", constraints=cons,
                    options={"maxiter": int(maxiter), "ftol": float(ftol)})


def _snap(dmg: DMG, c1: np.ndarray, c2: np.ndarray, p1, p2, p_com, weights: BalanceWeights, k: int,
          extra: tuple[int, int] | None = None) -> tuple[int, int, float, int]:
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
    J = cost(gp[n1][:, None, :], gp[n2][None, :, :], p_com, weights)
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
    central-difference gradient. A single local solve: it may return a poor local optimum (SPEC 5).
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
    res = _slsqp(x0, z, pc, weights, regions, maxiter, ftol)
    p1 = np.array([res.x[0], res.x[1], z[0]])
    p2 = np.array([res.x[2], res.x[3], z[1]])
    n1, n2, jn, pairs = _snap(dmg, c1, c2, p1, p2, pc, weights, k)
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    jc = float(cost(p1, p2, pc, weights))
    return SolverResult(
        "slsqp", p1, p2, n1, n2, jn, fe, te, int(res.nit), time.perf_counter() - t0, bool(res.success),
        f"SLSQP from start nodes ({s1}, {s2}): {res.message}; snapped to the best of {pairs} nearby node pairs",
        J_continuous=jc, pairs_evaluated=pairs,
    )


def solve_grid_slsqp(dmg: DMG, candidates1, candidates2, p_com, f_com, weights: BalanceWeights,
                     regions: Sequence[Region], *, k: int = DEFAULT_SNAP_K, maxiter: int = 200,
                     ftol: float = 1e-12) -> SolverResult:
    """Problem 1 by the grid optimum refined by SLSQP, then snapped (default solver, SPEC 5).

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
    res = _slsqp(x0, z, pc, weights, regions, maxiter, ftol)
    p1 = np.array([res.x[0], res.x[1], z[0]])
    p2 = np.array([res.x[2], res.x[3], z[1]])
    jc = float(cost(p1, p2, pc, weights))
    if not (math.isfinite(jc) and jc <= g.J_continuous + 1e-15):
        # SLSQP drifted (e.g. outside the regions): keep the grid's point as the continuous optimum
        p1, p2, jc = g.p1.copy(), g.p2.copy(), g.J_continuous
    n1, n2, jn, pairs = _snap(dmg, c1, c2, p1, p2, pc, weights, k, extra=(g.node1, g.node2))
    fe, te = _errors(gp[n1], gp[n2], pc, f_com)
    status = "converged" if res.success else "did not converge"
    return SolverResult(
        "grid+slsqp", p1, p2, n1, n2, jn, fe, te, int(res.nit), time.perf_counter() - t0, bool(math.isfinite(jn)),
        f"grid optimum ({g.node1}, {g.node2}) refined by SLSQP ({status}: {res.message}); snapped to the best "
        f"of {pairs} nearby node pairs", J_continuous=jc, pairs_evaluated=g.pairs_evaluated + pairs,
        pair_costs=g.pair_costs,
    )


def solve(problem: BalanceProblem, solver: str = "grid+slsqp", *, k: int = DEFAULT_SNAP_K) -> SolverResult:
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


# ---------------------------------------------------------------------------- target angle
class TargetAngle(NamedTuple):
    """The orientation chosen at a target node.

    Attributes
    ----------
    angle : float
        Radians, ``[0, 2 pi)``, on the node's arc (:mod:`dmgplan.frames` convention).
    rule : str
        Rule actually used: ``clearance`` or ``middle`` (``middle`` also when ``clearance`` cannot
        apply: no tray given, or an arc of a single angle).
    clearance_m : float
        Distance (m) of the gripper from the tray (palm and body boxes) and from the obstacles
        (whole gripper) at ``angle``; NaN when not computed; negative when in collision (FCL).
    """

    angle: float
    rule: str
    clearance_m: float


def _angle_step(dmg: DMG) -> float:
    res = dmg.meta.get("resolution", {}) if isinstance(dmg.meta, dict) else {}
    k = res.get("angle_samples")
    if k:
        return TWO_PI / int(k)
    step = res.get("angle_step_rad")
    return float(step) if step else math.radians(5.0)


def arc_samples(dmg: DMG, node: int) -> np.ndarray:
    """Angles (rad) sampled along a node's arc at the DMG's angle step, ends included, shape (m,)."""
    s, e = float(dmg.arc_start[node]), float(dmg.arc_end[node])
    L = float(arc_length(s, e))
    step = _angle_step(dmg)
    if dmg.arc_lengths[node] == 0.0 and _full_circle(dmg, node):
        L = TWO_PI - step
    m = max(int(round(L / step)), 0) + 1
    return wrap(s + np.linspace(0.0, L, m)) if m > 1 else np.array([float(wrap(s))])


def _full_circle(dmg: DMG, node: int) -> bool:
    # an arc (0, 2 pi) wraps to length 0; treat it as the full circle
    return bool(np.isclose(dmg.arc_end[node] - dmg.arc_start[node], TWO_PI))


def _obstacle_objects(obstacles) -> list:
    """FCL objects of obstacles: :class:`dmgplan.obstacles.Obstacle` (its ``objs``) or bare
    ``fcl.CollisionObject``."""
    out = []
    for ob in obstacles or ():
        objs = getattr(ob, "objs", None)
        out.extend(objs if objs is not None else [ob])
    return out


def gripper_clearance(dmg: DMG, node: int, thetas, tray, obstacles=None) -> np.ndarray:
    """Clearance (m) of the gripper at a node for several angles, shape (m,).

    The distance from the palm-attached boxes (palm and body) to the tray mesh, and from every box
    of the gripper (fingers included) to each obstacle, minimised; FCL distance queries on box
    primitives (a few microseconds each). Negative values mean a collision.

    Parameters
    ----------
    dmg : DMG
    node : int
    thetas : array_like, shape (m,)
        Orientation angles (rad).
    tray : Tray
        Its mesh and gripper model (``tray.config.gripper``).
    obstacles : sequence of Obstacle or fcl.CollisionObject, optional
    """
    import fcl

    from .frames import gripper_rotation

    th = np.atleast_1d(np.asarray(thetas, dtype=float))
    gripper = tray.config.gripper
    boxes = gripper.boxes_at(float(dmg.widths[node]))
    R = gripper_rotation(dmg.normals[node], th)  # (m, 3, 3)
    pos = dmg.positions[node]
    tray_obj = tray_object(tray.mesh)
    obs = _obstacle_objects(obstacles)
    req = fcl.DistanceRequest()
    out = np.full(len(th), np.inf)
    shapes = [(b.attach, fcl.Box(*map(float, s)), c) for b, (_, c, s) in zip(gripper.boxes, boxes)]
    for a, shape, c in shapes:
        centers = pos + np.einsum("mij,j->mi", R, c)
        targets = ([tray_obj] if a == "palm" else []) + obs
        if not targets:
            continue
        for i in range(len(th)):
            o = fcl.CollisionObject(shape, fcl.Transform(R[i], centers[i]))
            for t in targets:
                d = fcl.distance(o, t, req, fcl.DistanceResult())
                if d < out[i]:
                    out[i] = d
    return out


def target_angle(dmg: DMG, node: int, tray=None, obstacles=None, rule: str = "clearance") -> TargetAngle:
    """Gripper orientation at a target node (SPEC 5, last point; WB III-C.1).

    Any angle of the node's arc balances equally; the paper keeps the gripper farthest from the
    tray's edge.

    - ``clearance`` (default): among the arc sampled at the DMG's angle step (ends included), the
      angle of largest :func:`gripper_clearance` -- the palm's distance from the tray material and
      the gripper's from the obstacles. On a straight edge this is the direction normal to the edge.
      Ties (within 1e-6 m) go to the angle nearest the arc's middle.
    - ``middle``: the arc's middle (:func:`dmgplan.arcs.arc_middle`).

    Parameters
    ----------
    dmg : DMG
    node : int
    tray : Tray, optional
        Required by ``clearance``; without it ``middle`` is used (and reported).
    obstacles : sequence of Obstacle or fcl.CollisionObject, optional
        E.g. the other gripper at its pose, objects on the tray.
    rule : str
        ``clearance`` or ``middle``.

    Returns
    -------
    TargetAngle
        ``(angle, rule, clearance_m)``; ``rule`` says which rule was actually applied.
    """
    if rule not in ANGLE_RULES:
        raise InputError(f"unknown target-angle rule {rule!r}; choose one of {', '.join(ANGLE_RULES)}")
    node = dmg.node_id(node)
    full = _full_circle(dmg, node)
    mid = float(arc_middle(dmg.arc_start[node], dmg.arc_end[node])) if not full else float(wrap(dmg.arc_start[node] + math.pi))
    th = arc_samples(dmg, node)
    if rule == "middle" or tray is None or len(th) < 2:
        clr = float(gripper_clearance(dmg, node, [mid], tray, obstacles)[0]) if tray is not None else math.nan
        return TargetAngle(mid, "middle", clr)
    clr = gripper_clearance(dmg, node, th, tray, obstacles)
    best = np.nanmax(clr)
    ok = np.flatnonzero(clr >= best - 1e-6)
    off = np.abs(wrap(th[ok] - mid + math.pi) - math.pi)
    i = int(ok[np.argmin(off)])
    return TargetAngle(float(th[i]), "clearance", float(clr[i]))


# ---------------------------------------------------------------------------- near-optimal pairs
DEFAULT_TIE_TOL = 1e-6
"""Default cost slack per unit weight for :func:`least_motion_pair` (see there)."""

DEFAULT_MOTION_WEIGHT = 1e-2
"""Default weight (1/m^2, per unit of alpha + beta) of the sliding term in
:func:`least_motion_pair`."""


def least_motion_pair(problem: BalanceProblem, J_star: float, tol: float = DEFAULT_TIE_TOL,
                      motion_weight: float = DEFAULT_MOTION_WEIGHT, pair_costs: np.ndarray | None = None
                      ) -> tuple[int, int, float]:
    """Among node pairs as balanced as the optimum, the one needing the least sliding.

    Torque balancing has a whole family of optimal pairs (every grasp line through the COM), and a
    COM above the grasp plane adds the same constant to every pair, so the strict argmin over the
    DMG is decided by round-off among near-ties and jumps with millimetre changes of the COM. This
    minimises ``J + motion_weight * (alpha + beta) * D`` over the pairs with
    ``J <= J_star + tol * (alpha + beta)`` (by default ``|r_a|`` within about 1 mm, or
    ``r1' - r2'`` within about 0.003, of the optimum), where ``D`` (m^2) is the sum of squared
    distances of the grasp points from the start grasps (the smaller of the two assignments of the
    grippers, as Algorithm 1 may swap them). The regularised minimum moves smoothly with the COM.

    ``pair_costs`` (shape (n1, n2), e.g. :attr:`SolverResult.pair_costs` of the grid solver on the
    same problem) saves recomputing the costs.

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
    rows = max(1, _MAX_PAIRS_PER_CHUNK // max(len(c2), 1))
    best = (math.inf, -1, -1, math.inf)
    d1a = np.sum((P1 - s1) ** 2, axis=1)
    d1b = np.sum((P1 - s2) ** 2, axis=1)
    d2a = np.sum((P2 - s2) ** 2, axis=1)
    d2b = np.sum((P2 - s1) ** 2, axis=1)
    if pair_costs is not None and pair_costs.shape == (len(c1), len(c2)):
        rows = len(c1)
    else:
        pair_costs = None
    for a in range(0, len(c1), rows):
        J = pair_costs if pair_costs is not None else _pair_costs(P1[a:a + rows], P2, problem.p_com, w)
        motion = np.minimum(d1a[a:a + rows, None] + d2a[None, :], d1b[a:a + rows, None] + d2b[None, :])
        score = np.where(J <= slack, J + lam * motion, np.inf)
        k = int(np.argmin(score))
        i, j = divmod(k, len(c2))
        if score[i, j] < best[0]:
            best = (float(score[i, j]), a + i, j, float(J[i, j]))
    if best[1] < 0:
        raise InfeasibleError("no node pair reaches the optimum's cost; the optimum is not a DMG node pair")
    return int(c1[best[1]]), int(c2[best[2]]), best[3]
