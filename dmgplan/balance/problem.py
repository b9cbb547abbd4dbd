"""An instance of WB Problem 1: tray, DMG, COM, weights and each gripper's candidate nodes.

A gripper's candidates are the nodes whose grasp point lies in its region ``g_i`` and in the
component of its start node (a finger cannot leave its component). Grasp points are the middle of
each pinch, :attr:`dmgplan.dmg.graph.DMG.grasp_points` (m, tray frame).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import InitVar, dataclass, field, replace
from typing import Any

import numpy as np

from dmgplan.balance.cost import cost
from dmgplan.balance.weights import BalanceWeights
from dmgplan.dmg.graph import DMG
from dmgplan.errors import InfeasibleError, InputError, check_mass, mass_error
from dmgplan.geometry.polygons import Region
from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force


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
    check_mass(tray_mass, "the tray's mass", positive=True)
    for m in om:
        check_mass(m, "an object's mass")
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
        if isinstance(m, bool) or not isinstance(m, (int, float, np.floating, np.integer)):
            raise mass_error("the total mass", m, positive=True)
        self.mass_total = check_mass(m, "the total mass", positive=True)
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
        if np.linalg.norm(self.dmg.grasp_point(self.start[1]) - self.dmg.grasp_point(self.start[2])) < 1e-9:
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
            (:attr:`Tray.mid_plane_z`). See :func:`combined_com`.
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
            c = np.array([c[0], c[1], tray.mid_plane_z])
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
        mf = check_mass(m, "the total mass", positive=True)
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
        p1, p2 = self.dmg.grasp_point(int(node1)), self.dmg.grasp_point(int(node2))
        w = grasp_wrenches(p1, p2, self.p_com, self.f_com)
        t = float(w.torque)
        return {
            "J": float(cost(p1, p2, self.p_com, self.weights, self.f_com)),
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
    """Largest distance (m) from a start point to its snapped node: 3 node spacings (:attr:`DMG.node_spacing`), at least 25 mm."""
    return max(0.025, 3.0 * dmg.node_spacing)
