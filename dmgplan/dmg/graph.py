"""The Dexterous Manipulation Graph: data, graph queries, JSON round trip.

A node is ``<p_n, A_n>``: a contact point on the tray surface with its outward normal, the local
width of the pinch (distance to the opposite contact, for the other finger) and one contiguous arc
``A_n`` of feasible gripper orientations (see :mod:`dmgplan.geometry.frames` for the angle convention).
An edge joins two nodes of the same smooth surface region whose points are neighbours and whose arcs
intersect, when the straight slide between them is collision-free at a common angle
(the edge's ``angle``). Its ``length`` is the translation (m) plus ``rotation_weight`` times the
rotation (rad) if a weight was chosen; its ``cost`` equals the length unless obstacles raised it.

This module holds the data; :mod:`dmgplan.dmg.build` builds it, :mod:`dmgplan.dmg.obstacles` raises costs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import DmgFormatError, InfeasibleError, InputError, UnreachableError
from dmgplan.geometry.arcs import arc_length
from dmgplan.geometry.vectors import row_norms
from dmgplan.io import schemas
from dmgplan.io.jsonio import read_json, write_json

SCHEMA = schemas.DMG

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


@dataclass
class DMG:
    """A Dexterous Manipulation Graph.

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
        Costs without obstacles (normally equal to ``lengths``).
    costs : ndarray, shape (E,)
        Current costs (raised by obstacles; ``inf`` = blocked).
    labels : list of str or None
        Per-node labels (``"sv:ac"`` for imported DMGs).
    meta : dict
        ``tray``, ``resolution``, ``gripper``, ``build``, ``components`` descriptions.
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
    costs: np.ndarray | None = None
    labels: list[str] | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.positions = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        self.normals = np.asarray(self.normals, dtype=float).reshape(-1, 3)
        n = len(self.positions)
        self.widths = np.asarray(self.widths, dtype=float).reshape(n)
        self.arc_start = np.asarray(self.arc_start, dtype=float).reshape(n)
        self.arc_end = np.asarray(self.arc_end, dtype=float).reshape(n)
        self.component = np.asarray(self.component, dtype=int).reshape(n)
        self.point = np.asarray(self.point, dtype=int).reshape(n)
        self.edges = np.asarray(self.edges, dtype=int).reshape(-1, 2)
        e = len(self.edges)
        self.lengths = np.asarray(self.lengths, dtype=float).reshape(e)
        self.edge_angles = np.asarray(self.edge_angles, dtype=float).reshape(e)
        self.base_costs = np.asarray(self.base_costs, dtype=float).reshape(e)
        self.costs = self.base_costs.copy() if self.costs is None else np.asarray(self.costs, float).reshape(e)
        self._graph = None  # networkx.Graph, built on demand
        self._adj: tuple[list[int], list[int], np.ndarray] | None = None  # (indptr, indices, arc_edge)
        self._arc_weights: list[float] | None = None
        self._edge_index: dict[tuple[int, int], int] | None = None
        self._resolution: tuple[Any, Any, Resolution] | None = None  # (meta's entry, its copy, parsed)

    # ------------------------------------------------------------------ basic queries
    @property
    def resolution(self) -> Resolution:
        """The sampling resolution recorded in ``meta`` (:class:`Resolution`).

        Parsed once and kept while ``meta["resolution"]`` is the same object with the same
        contents (the planner asks for it thousands of times per batch).
        """
        res = self.meta.get("resolution") if isinstance(self.meta, dict) else None
        hit = getattr(self, "_resolution", None)
        if hit is not None and hit[0] is res and hit[1] == res:
            return hit[2]
        parsed = Resolution.from_meta(self.meta)
        self._resolution = (res, dict(res) if isinstance(res, dict) else res, parsed)
        return parsed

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

    def n_components(self) -> int:
        """Number of connected components of the graph (blocked edges left out, as in :meth:`graph`)."""
        if not self.n_nodes:
            return 0
        from dmgplan.geometry.graphs import connected_components

        open_ = np.isfinite(self.costs)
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
            self._edge_index = {(int(a), int(b)): i for i, (a, b) in enumerate(self.edges)}
        a, b = (u, v) if u < v else (v, u)
        return self._edge_index[(int(a), int(b))]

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

    # ------------------------------------------------------------------ graph
    def graph(self):
        """The networkx graph with the current costs as edge attribute ``cost`` (cached).

        Blocked edges (infinite cost) are left out.
        """
        if self._graph is None:
            import networkx as nx

            g = nx.Graph()
            g.add_nodes_from(range(self.n_nodes))
            for i, (u, v) in enumerate(self.edges):
                if np.isfinite(self.costs[i]):
                    g.add_edge(int(u), int(v), cost=float(self.costs[i]), index=i)
            self._graph = g
        return self._graph

    def set_costs(self, costs: np.ndarray) -> None:
        """Replace the current edge costs (shape (E,)).

        The arc weights used by :meth:`shortest_path` and the networkx view are rebuilt on demand.
        """
        self.costs = np.asarray(costs, dtype=float).copy()
        self._graph = None
        self._arc_weights = None

    def _arcs(self) -> tuple[list[int], list[int], list[float]]:
        """The compressed adjacency (:func:`dmgplan.geometry.graphs.adjacency`, cached: its structure
        is fixed) and the current arc weights (blocked edges infinite, zero costs raised to 1e-300)."""
        from dmgplan.geometry.graphs import adjacency

        if self._adj is None:
            indptr, indices, arc_edge = adjacency(self.n_nodes, self.edges)
            self._adj = (indptr.tolist(), indices.tolist(), arc_edge)  # lists: what the heap loop reads
        if self._arc_weights is None:
            self._arc_weights = np.maximum(self.costs, 1e-300)[self._adj[2]].tolist()
        return self._adj[0], self._adj[1], self._arc_weights

    def shortest_path(self, source: int, target: int) -> tuple[list[int], float]:
        """Dijkstra shortest path on the current costs (blocked edges left out).

        Returns the node list (``[source]`` for a null path) and its total cost.
        Raises :class:`UnreachableError` when the target is not reachable.
        """
        source, target = int(source), int(target)
        if source == target:
            return [source], 0.0
        dist, pred = self.shortest_path_tree(source)
        return self.tree_path(source, target, dist, pred)

    def shortest_path_tree(self, source: int) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from ``source`` to every node on the current costs: distances (N,) and
        predecessors (N,) (-9999 for the source and where unreachable;
        :func:`dmgplan.geometry.graphs.dijkstra`)."""
        from dmgplan.geometry.graphs import dijkstra

        indptr, indices, w = self._arcs()
        return dijkstra(indptr, indices, w, int(source))

    def tree_path(self, source: int, target: int, dist: np.ndarray, pred: np.ndarray) -> tuple[list[int], float]:
        """The path ``source -> target`` read off a shortest-path tree from ``source``
        (:meth:`shortest_path_tree`) and its cost; :class:`UnreachableError` when unreachable."""
        source, target = int(source), int(target)
        if source == target:
            return [source], 0.0
        if not np.isfinite(dist[target]):
            same = self.component[source] == self.component[target]
            why = (
                "every path is blocked by obstacles" if same
                else f"it lies in component {self.component[target]}, the start in component {self.component[source]}"
            )
            raise UnreachableError(f"node {target} cannot be reached from node {source}: {why}")
        path = [target]
        while path[-1] != source:
            path.append(int(pred[path[-1]]))
        path.reverse()
        return path, float(dist[target])

    def path_edges(self, path: list[int]) -> np.ndarray:
        """Edge rows of consecutive node pairs of a path, shape (len(path) - 1,)."""
        return np.array([self.edge_index(a, b) for a, b in zip(path[:-1], path[1:])], dtype=int)

    def path_length(self, path: list[int]) -> float:
        """Sum of edge lengths (no obstacle penalties) along a path (m)."""
        return float(self.lengths[self.path_edges(path)].sum()) if len(path) > 1 else 0.0

    def components_summary(self) -> list[dict[str, Any]]:
        """Per component: id, node count and mean normal."""
        out = []
        for c in np.unique(self.component):
            m = self.component == c
            nrm = self.normals[m].mean(axis=0)
            nrm = nrm / max(np.linalg.norm(nrm), 1e-12)
            out.append({"id": int(c), "nodes": int(m.sum()), "normal": nrm.tolist()})
        return out

    def identity(self) -> str:
        """Short content hash of everything a plan depends on (:func:`dmgplan.dmg.identity.dmg_identity`)."""
        from dmgplan.dmg.identity import dmg_identity

        return dmg_identity(self)

    def copy(self) -> DMG:
        """A deep copy (obstacle state included in :attr:`costs`)."""
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        fields = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in fields.items()}
        fields["labels"] = list(self.labels) if self.labels is not None else None
        fields["meta"] = _deepcopy_meta(self.meta)
        return DMG(**fields)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict in the ``dmgplan.dmg/1`` format (see docs/dmg.md)."""
        nodes = []
        for i in range(self.n_nodes):
            nd = {
                "id": i,
                "position": self.positions[i].tolist(),
                "normal": self.normals[i].tolist(),
                "width": float(self.widths[i]),
                "arcs": [[float(self.arc_start[i]), float(self.arc_end[i])]],
                "component": int(self.component[i]),
                "point": int(self.point[i]),
            }
            if self.labels is not None:
                nd["label"] = self.labels[i]
            nodes.append(nd)
        edges = []
        for i, (u, v) in enumerate(self.edges):
            ed = {"u": int(u), "v": int(v), "length": float(self.lengths[i]), "cost": _cost_json(self.base_costs[i])}
            if np.isfinite(self.edge_angles[i]):
                ed["angle"] = float(self.edge_angles[i])
            edges.append(ed)
        meta = _deepcopy_meta(self.meta)
        return {
            "schema": SCHEMA,
            "tray": meta.get("tray", {}),
            "resolution": meta.get("resolution", {}),
            "gripper": meta.get("gripper", {}),
            "build": meta.get("build", {}),
            "components": self.components_summary(),
            "nodes": nodes,
            "edges": edges,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "DMG") -> DMG:
        """Build a DMG from a ``dmgplan.dmg/1`` dict, checking its consistency.

        Raises :class:`DmgFormatError` naming the first problem found.
        """
        if not isinstance(d, dict) or "schema" not in d:
            raise DmgFormatError(f"{source}: not a dmgplan DMG (no 'schema' key); build one with 'dmgplan build'")
        if d["schema"] != SCHEMA:
            raise DmgFormatError(f"{source}: unknown schema {d['schema']!r}, this dmgplan reads {SCHEMA!r}; rebuild the DMG")
        try:
            nodes = d["nodes"]
            edges = d["edges"]
            n = len(nodes)
            ids = [int(nd["id"]) for nd in nodes]
            if ids != list(range(n)):
                raise DmgFormatError(f"{source}: node ids must be 0..{n - 1} in order")
            for nd in nodes:
                if not isinstance(nd["arcs"], list):
                    raise DmgFormatError(f"{source}: node {nd['id']}: 'arcs' must be a list of [start, end] pairs (rad), "
                                         f"got {type(nd['arcs']).__name__}")
                if len(nd["arcs"]) != 1:
                    raise DmgFormatError(f"{source}: node {nd['id']} has {len(nd['arcs'])} arcs; dmgplan nodes carry one arc each")
            pos = np.array([nd["position"] for nd in nodes], dtype=float).reshape(n, 3)
            nrm = np.array([nd["normal"] for nd in nodes], dtype=float).reshape(n, 3)
            wid = np.array([nd.get("width", 0.0) for nd in nodes], dtype=float)
            arcs = np.array([nd["arcs"][0] for nd in nodes], dtype=float).reshape(n, 2)
            comp = np.array([nd["component"] for nd in nodes], dtype=int)
            point = np.array([nd.get("point", nd["id"]) for nd in nodes], dtype=int)
            labels = [str(nd["label"]) for nd in nodes] if nodes and all("label" in nd for nd in nodes) else None
            uv = np.array([[e["u"], e["v"]] for e in edges], dtype=int).reshape(-1, 2)
            length = np.array([e["length"] for e in edges], dtype=float)
            cost = np.array([_cost_from_json(e.get("cost", e["length"])) for e in edges], dtype=float)
            ang = np.array([e.get("angle", math.nan) for e in edges], dtype=float)
        except DmgFormatError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise DmgFormatError(f"{source}: malformed DMG ({type(exc).__name__}: {exc}); rebuild it with 'dmgplan build'") from exc
        for name, arr in (("position", pos), ("normal", nrm), ("arcs", arcs), ("edge length", length)):
            if not np.all(np.isfinite(arr)):
                raise DmgFormatError(f"{source}: non-finite {name} values")
        if len(uv):
            bad = np.flatnonzero((uv < 0).any(axis=1) | (uv >= n).any(axis=1))
            if bad.size:
                e = edges[int(bad[0])]
                raise DmgFormatError(f"{source}: edge {int(bad[0])} ({e['u']}-{e['v']}) names a node that does not exist (nodes 0..{n - 1})")
            if np.any(uv[:, 0] == uv[:, 1]):
                raise DmgFormatError(f"{source}: edge {int(np.flatnonzero(uv[:, 0] == uv[:, 1])[0])} is a self-loop")
            if np.any(length < 0):
                raise DmgFormatError(f"{source}: negative edge length")
            if np.any(cost < 0) or np.any(np.isnan(cost)):
                k = int(np.flatnonzero(~(cost >= 0))[0])
                raise DmgFormatError(f"{source}: edge {k}: edge cost {edges[k].get('cost')!r} must be >= 0 (or \"inf\": blocked)")
            uv = np.sort(uv, axis=1)
        bad_n = np.flatnonzero(np.abs(np.linalg.norm(nrm, axis=1) - 1.0) > 1e-6)
        if bad_n.size:
            raise DmgFormatError(f"{source}: node {int(bad_n[0])}: normal {nrm[bad_n[0]].tolist()} is not a unit vector")
        if np.any(~(wid >= 0)):
            k = int(np.flatnonzero(~(wid >= 0))[0])
            raise DmgFormatError(f"{source}: node {k}: width {wid[k]!r} must be a finite number >= 0 (m)")
        meta = {k: d.get(k, {}) for k in ("tray", "resolution", "gripper", "build")}
        return cls(pos, nrm, wid, arcs[:, 0], arcs[:, 1], comp, point, uv, length, ang, cost, None, labels, meta)

    def save(self, path: str | Path) -> Path:
        """Write the DMG as JSON (atomically)."""
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> DMG:
        """Read a DMG JSON file written by :meth:`save`."""
        return cls.from_dict(read_json(path), source=str(path))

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


def _cost_json(c: float):
    return float(c) if np.isfinite(c) else "inf"


def _cost_from_json(c) -> float:
    if c == "inf":
        return math.inf
    return float(c)


def _deepcopy_meta(meta):
    import copy

    return copy.deepcopy(meta)
