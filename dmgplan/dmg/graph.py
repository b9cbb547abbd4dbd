"""The Dexterous Manipulation Graph: its data and the queries on it.

A node is ``<p_n, A_n>``: a contact point on the tray surface with its outward normal, the local
width of the pinch (distance to the opposite contact, for the other finger) and one contiguous arc
``A_n`` of feasible gripper orientations (see :mod:`dmgplan.geometry.frames` for the angle convention).
An edge joins two nodes of the same smooth surface region whose points are neighbours and whose arcs
intersect, when the straight slide between them is collision-free at a common angle
(the edge's ``angle``). Its ``length`` is the translation (m) plus ``rotation_weight`` times the
rotation (rad) if a weight was chosen; its ``cost`` equals the length unless obstacles raised it.

A DMG is immutable: its arrays are read-only, and nothing that uses it writes to it. Obstacles raise
edge costs in an overlay (:class:`dmgplan.dmg.overlay.ObstacleSet`) that is handed to the path search
(:class:`dmgplan.dmg.search.PathSearch`). :mod:`dmgplan.dmg.build` builds a DMG,
:mod:`dmgplan.dmg.serial` reads and writes it as JSON.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.dmg import serial
from dmgplan.errors import InfeasibleError, InputError
from dmgplan.geometry.arcs import arc_length
from dmgplan.geometry.vectors import row_norms, sorted_unique

DEFAULT_ANGLE_STEP = math.radians(5.0)
"""Angle step (rad) assumed for a DMG whose file records none."""

DEFAULT_SLIDE_STEP = 0.0025
"""Spacing (m) of the collision samples along an edge when the DMG records none."""


@dataclass(frozen=True)
class Resolution:
    """The sampling resolution a DMG was built (or imported) with, read from its ``meta``.

    Attributes
    ----------
    step_m : float or None
        Spacing of the contact-point lattice (m).
    angle_step_rad : float or None
        Spacing of the sampled gripper orientations (rad).
    angle_samples_recorded : int or None
        Number ``K`` of sampled orientations (``2 pi / angle_step``), when recorded.
    slide_step_m : float or None
        Spacing of the collision samples along an edge (m).
    """

    step_m: float | None = None
    angle_step_rad: float | None = None
    angle_samples_recorded: int | None = None
    slide_step_m: float | None = None

    @classmethod
    def from_meta(cls, meta: Any) -> Resolution:
        """Read ``meta["resolution"]``; missing or empty values become None."""
        res = meta.get("resolution") if isinstance(meta, dict) else None
        res = res if isinstance(res, dict) else {}

        def num(key, kind=float):
            v = res.get(key)
            return kind(v) if v else None
        return cls(num("step_m"), num("angle_step_rad"), num("angle_samples", int), num("slide_step_m"))

    @property
    def angle_step(self) -> float:
        """Angle step (rad): ``2 pi / K`` when ``K`` is recorded, else the recorded step, else 5 deg."""
        if self.angle_samples_recorded:
            return 2.0 * math.pi / self.angle_samples_recorded
        return self.angle_step_rad or DEFAULT_ANGLE_STEP

    @property
    def angle_samples(self) -> int:
        """Number ``K`` of sampled orientations: as recorded, else ``round(2 pi / angle_step)``."""
        return self.angle_samples_recorded or int(round(2.0 * math.pi / (self.angle_step_rad or DEFAULT_ANGLE_STEP)))

    @property
    def slide_step(self) -> float:
        """Collision-sample spacing along an edge (m), :data:`DEFAULT_SLIDE_STEP` if unrecorded."""
        return self.slide_step_m or DEFAULT_SLIDE_STEP


def interpolate_contact(p0, p1, n0, n1, w0, w1, s):
    """Contact point, unit normal and pinch width at fractions ``s`` of straight slides.

    The one interpolation of a finger sliding from ``(p0, n0, w0)`` to ``(p1, n1, w1)``: position and
    width linear in ``s``, the normal linear then renormalised (the build, the obstacle checks, the
    gait's limit checks and the trajectory all sample slides with it).

    Parameters
    ----------
    p0, p1, n0, n1 : array_like, shape (..., 3)
        End points (m) and end unit normals; they broadcast with ``s[..., None]``.
    w0, w1 : array_like, shape (...)
        End widths (m).
    s : array_like, shape (...)
        Fractions in [0, 1].

    Returns
    -------
    points : ndarray, shape (..., 3)
    normals : ndarray, shape (..., 3)
    widths : ndarray, shape (...)
    """
    s = np.asarray(s, dtype=float)
    points = p0 + s[..., None] * (p1 - p0)
    nn = n0 + s[..., None] * (n1 - n0)
    normals = nn / row_norms(nn, keepdims=True)  # = np.linalg.norm(nn, axis=-1, keepdims=True)
    widths = w0 + s * (w1 - w0)
    return points, normals, widths


_FLOAT_FIELDS = ("positions", "normals", "widths", "arc_start", "arc_end", "lengths", "edge_angles", "base_costs")


def _frozen(a, dtype, shape) -> np.ndarray:
    """A read-only copy of ``a`` with ``dtype`` and ``shape`` (the caller's array is left as it is)."""
    out = np.array(a, dtype=dtype).reshape(shape)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class DMG:
    """A Dexterous Manipulation Graph (immutable: every array is read-only).

    Attributes
    ----------
    positions : ndarray, shape (N, 3)
        Contact points (m, tray frame).
    normals : ndarray, shape (N, 3)
        Outward unit surface normals at the contacts.
    widths : ndarray, shape (N,)
        Pinch width (m): distance from the contact to the opposite contact along ``-normal``.
        The grasp point used by the wrench model is ``position - normal * width / 2``.
    arc_start, arc_end : ndarray, shape (N,)
        Each node's arc of feasible orientations (rad, counter-clockwise, may wrap).
    component : ndarray of int, shape (N,)
        Connected component (one per smooth region piece).
    point : ndarray of int, shape (N,)
        Index of the sampled contact point; nodes at one point (several arcs) share it.
    edges : ndarray of int, shape (E, 2)
        Undirected edges ``(u, v)`` with ``u < v``.
    lengths : ndarray, shape (E,)
        Edge lengths (m, plus the rotation term if any).
    edge_angles : ndarray, shape (E,)
        Angle (rad) at which the slide was checked; NaN when unknown (imported DMGs).
    base_costs : ndarray, shape (E,)
        Edge costs without obstacles (normally equal to ``lengths``; ``inf`` = blocked). Obstacles
        raise costs in an :class:`dmgplan.dmg.overlay.ObstacleSet`, never here.
    labels : list of str or None
        Per-node labels (``"sv:ac"`` for imported DMGs).
    meta : dict
        ``tray``, ``resolution``, ``gripper``, ``build``, ``components`` descriptions (a private copy
        of the one given; read it, do not change it).
    """

    positions: np.ndarray
    normals: np.ndarray
    widths: np.ndarray
    arc_start: np.ndarray
    arc_end: np.ndarray
    component: np.ndarray
    point: np.ndarray
    edges: np.ndarray
    lengths: np.ndarray
    edge_angles: np.ndarray
    base_costs: np.ndarray
    labels: list[str] | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        put = object.__setattr__
        n = len(np.asarray(self.positions).reshape(-1, 3))
        e = len(np.asarray(self.edges).reshape(-1, 2))
        shapes = {"positions": (n, 3), "normals": (n, 3), "widths": (n,), "arc_start": (n,), "arc_end": (n,),
                  "component": (n,), "point": (n,), "edges": (e, 2), "lengths": (e,), "edge_angles": (e,),
                  "base_costs": (e,)}
        for name, shape in shapes.items():
            put(self, name, _frozen(getattr(self, name), float if name in _FLOAT_FIELDS else int, shape))
        put(self, "labels", list(self.labels) if self.labels is not None else None)
        put(self, "meta", copy.deepcopy(self.meta) if isinstance(self.meta, dict) else {})
        put(self, "_resolution", Resolution.from_meta(self.meta))
        put(self, "_adj", None)  # (indptr, indices, arc_edge), built on demand
        put(self, "_edge_index", None)

    def __reduce__(self):
        """Pickled as its fields (rebuilt read-only; caches are not sent)."""
        return (DMG, tuple(getattr(self, f.name) for f in dataclasses.fields(self)))

    # ------------------------------------------------------------------ basic queries
    @property
    def resolution(self) -> Resolution:
        """The sampling resolution recorded in ``meta`` (:class:`Resolution`), parsed once."""
        return self._resolution

    @property
    def node_spacing(self) -> float:
        """Typical distance between neighbouring nodes (m): the lattice step, else the median edge
        length, else 10 mm."""
        step = self.resolution.step_m
        if step:
            return step
        return float(np.median(self.lengths)) if self.n_edges else 0.01

    def edge_samples(self, edges, s):
        """:func:`interpolate_contact` along edges ``edges[i]`` (from ``u`` to ``v``) at fractions ``s``.

        Parameters
        ----------
        edges : array_like of int, shape (...)
            Edge indices, broadcast with ``s``.
        s : array_like, shape (...)
            Fractions in [0, 1] from ``edges[:, 0]`` to ``edges[:, 1]``.
        """
        e = np.asarray(edges, dtype=int)
        u, v = self.edges[e, 0], self.edges[e, 1]
        P, N, W = self.positions, self.normals, self.widths
        return interpolate_contact(P[u], P[v], N[u], N[v], W[u], W[v], s)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.positions)

    @property
    def n_edges(self) -> int:
        """Number of undirected edges."""
        return len(self.edges)

    @property
    def grasp_points(self) -> np.ndarray:
        """Grasp points (m), shape (N, 3): the middle of each pinch, ``p - n w / 2``."""
        return self.positions - self.normals * self.widths[:, None] / 2.0

    def grasp_point(self, node: int) -> np.ndarray:
        """The grasp point (m), shape (3,), of one node: :attr:`grasp_points` ``[node]`` (the same
        operations) without computing every node's."""
        return self.positions[node] - self.normals[node] * self.widths[node] / 2.0

    @property
    def arc_lengths(self) -> np.ndarray:
        """Arc lengths (rad), shape (N,)."""
        return arc_length(self.arc_start, self.arc_end)

    def n_components(self, costs=None) -> int:
        """Number of connected components of the graph, blocked edges (infinite cost) left out.

        ``costs`` (shape (E,)): edge costs to count with, default :attr:`base_costs`.
        """
        if not self.n_nodes:
            return 0
        from dmgplan.geometry.graphs import connected_components

        open_ = np.isfinite(self.base_costs if costs is None else costs)
        return connected_components(self.n_nodes, self.edges[open_, 0], self.edges[open_, 1])[0]

    def node_id(self, ref: int | str) -> int:
        """Resolve a node reference: an integer id, a string of digits, or a label ``"sv:ac"``.

        Raises :class:`InputError` when no node matches.
        """
        if isinstance(ref, (int, np.integer)):
            i = int(ref)
        elif isinstance(ref, str) and ref.strip().lstrip("-").isdigit():
            i = int(ref.strip())
        else:
            if self.labels is not None and ref in self.labels:
                return self.labels.index(ref)
            raise InputError(f"no node with label {ref!r}; give a node id (0..{self.n_nodes - 1}) or a label like '1:0'")
        if not 0 <= i < self.n_nodes:
            raise InputError(f"node id {i} out of range: this DMG has nodes 0..{self.n_nodes - 1}")
        return i

    def edge_index(self, u: int, v: int) -> int:
        """Row of edge ``(u, v)`` in :attr:`edges` (either order); KeyError if absent."""
        if self._edge_index is None:
            object.__setattr__(self, "_edge_index", {(int(a), int(b)): i for i, (a, b) in enumerate(self.edges)})
        a, b = (u, v) if u < v else (v, u)
        return self._edge_index[(int(a), int(b))]

    def adjacency(self) -> tuple[list[int], list[int], np.ndarray]:
        """The compressed adjacency (:func:`dmgplan.geometry.graphs.adjacency`; built once): ``indptr``
        and ``indices`` as lists (what the Dijkstra loop reads) and ``arc_edge`` (2E,), the edge of each arc."""
        if self._adj is None:
            from dmgplan.geometry.graphs import adjacency

            indptr, indices, arc_edge = adjacency(self.n_nodes, self.edges)
            object.__setattr__(self, "_adj", (indptr.tolist(), indices.tolist(), arc_edge))
        return self._adj

    def nearest_node(self, position, normal=None, candidates=None) -> int:
        """Node whose contact point (or grasp point) is closest to ``position`` (m).

        Parameters
        ----------
        position : array_like, shape (3,) or (2,)
            A point in the tray frame; a 2-vector is compared in x, y only.
        normal : array_like, shape (3,), optional
            When given, only nodes whose normal is within 30 degrees of it are considered.
        candidates : array_like of int, optional
            Restrict to these node ids.
        """
        if self.n_nodes == 0:
            raise InfeasibleError("the DMG has no nodes")
        idx = np.arange(self.n_nodes) if candidates is None else np.asarray(candidates, dtype=int)
        if normal is not None:
            nrm = np.asarray(normal, float)
            nrm = nrm / np.linalg.norm(nrm)
            idx = idx[self.normals[idx] @ nrm > math.cos(math.radians(30))]
        if idx.size == 0:
            raise InfeasibleError("no DMG node matches the requested surface normal")
        p = np.asarray(position, dtype=float)
        k = p.size
        d = np.linalg.norm(self.grasp_points[idx, :k] - p[None, :k], axis=1)
        # ties (within 1e-9 m, so that round-off -- e.g. a DMG reloaded from JSON -- cannot change
        # the answer): largest arc (within 1e-9 rad), then smallest id (deterministic)
        best = idx[d <= d.min() + 1e-9]
        arcs = self.arc_lengths[best]
        return int(best[np.flatnonzero(arcs >= arcs.max() - 1e-9)[0]])

    # ------------------------------------------------------------------ paths
    def path_edges(self, path: list[int]) -> np.ndarray:
        """Edge rows of consecutive node pairs of a path, shape (len(path) - 1,)."""
        return np.array([self.edge_index(a, b) for a, b in zip(path[:-1], path[1:])], dtype=int)

    def path_length(self, path: list[int]) -> float:
        """Sum of edge lengths (no obstacle penalties) along a path (m)."""
        return float(self.lengths[self.path_edges(path)].sum()) if len(path) > 1 else 0.0

    def components_summary(self) -> list[dict[str, Any]]:
        """Per component: id, node count and mean normal."""
        out = []
        for c in sorted_unique(self.component):
            m = self.component == c
            nrm = self.normals[m].mean(axis=0)
            nrm = nrm / max(np.linalg.norm(nrm), 1e-12)
            out.append({"id": int(c), "nodes": int(m.sum()), "normal": nrm.tolist()})
        return out

    def identity(self) -> str:
        """Short content hash of everything a plan depends on (:func:`dmgplan.dmg.identity.dmg_identity`)."""
        from dmgplan.dmg.identity import dmg_identity

        return dmg_identity(self)

    def equals(self, other: DMG, tol: float = 1e-9) -> bool:
        """Structural equality within ``tol`` (used by round-trip tests)."""
        if self.n_nodes != other.n_nodes or self.n_edges != other.n_edges:
            return False
        pairs = [
            (self.positions, other.positions), (self.normals, other.normals), (self.widths, other.widths),
            (self.arc_start, other.arc_start), (self.arc_end, other.arc_end), (self.lengths, other.lengths),
            (self.base_costs, other.base_costs),
        ]
        ok = all(np.allclose(a, b, atol=tol, rtol=0) for a, b in pairs)
        ok &= np.array_equal(self.component, other.component) and np.array_equal(self.edges, other.edges)
        ok &= np.allclose(self.edge_angles, other.edge_angles, atol=tol, equal_nan=True)
        return bool(ok and self.labels == other.labels)

    # ------------------------------------------------------------------ JSON (dmgplan.dmg.serial)
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict in the ``dmgplan.dmg/1`` format (:func:`dmgplan.dmg.serial.dmg_to_dict`)."""
        return serial.dmg_to_dict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "DMG") -> DMG:
        """A DMG from a ``dmgplan.dmg/1`` dict, checked (:func:`dmgplan.dmg.serial.dmg_fields`).

        Raises :class:`~dmgplan.errors.DmgFormatError` naming the first problem found.
        """
        return cls(**serial.dmg_fields(d, source))

    def save(self, path: str | Path) -> Path:
        """Write the DMG as JSON (atomically)."""
        return serial.write_dmg(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> DMG:
        """Read a DMG JSON file written by :meth:`save`."""
        return cls(**serial.read_dmg_fields(path))
