"""Import of the authors' DMG text format (the C++ DMG package of the wrench-balancing paper).

The authors' code writes a DMG as five space-separated text files in one folder, all named
``<kind>_<name>.txt`` (``name`` is e.g. ``tray_13_20``: tray, supervoxel seed 13 mm, angle step 20
degrees):

- ``graph_<name>.txt``: ``sv ac (nbr_sv nbr_ac)*``, the adjacency list of the nodes;
- ``node_angle_<name>.txt``: ``sv ac t1 ... tk``, the feasible gripper angles in integer degrees;
- ``node_component_<name>.txt``: ``sv ac component``;
- ``component_normal_<name>.txt``: ``component nx ny nz``;
- ``node_position_<name>.txt``: ``sv ac x y z`` in metres.

A node is the pair ``(sv, ac)``: supervoxel ``sv`` and the index ``ac`` of one contiguous arc of
feasible angles at it. Their angle ``t`` means that the finger points along ``(-cos t, sin t, 0)``
in the tray frame; that direction, from the contact out towards the palm, is our gripper x axis, so
our angle is ``theta = angle_of_direction(n, (-cos t, sin t, 0))`` with ``n`` the node's component
normal (see :mod:`dmgplan.geometry.frames`). For ``n = (0, 0, -1)`` this is ``theta = t - pi``.

What the conversion keeps and loses:

- positions are copied as given; they are the *grasp points* at the plate's mid-plane (each node
  pinches the plate between the two fingers), not points on a face. The pinch width is not in the
  files, so nodes get ``width = 0.0`` and ``position`` is then also the grasp point
  (:attr:`dmgplan.dmg.graph.DMG.grasp_points`);
- normals are the (normalised) component normals;
- each node's feasible angles must form one contiguous run of the angle grid (step = gcd of the
  angle differences found in the file); the arc runs from the first to the last feasible sample;
- edges: length = Euclidean distance between the node positions, cost = length, no checked slide
  angle (NaN);
- labels are ``"sv:ac"``, so ``dmg.node_id("1:0")`` finds a node by the authors' indices.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import reduce
from pathlib import Path

import numpy as np

from dmgplan.dmg.graph import DMG
from dmgplan.errors import DmgFormatError
from dmgplan.geometry.arcs import runs_on_circle, wrap
from dmgplan.geometry.frames import angle_of_direction

LOG = logging.getLogger("dmgplan")

FORMAT = "authors-13-20"
"""Value of ``meta["tray"]["format"]`` of an imported DMG."""

KINDS = ("graph", "node_angle", "node_component", "component_normal", "node_position")
"""The five file kinds; the files are ``<kind>_<name>.txt``."""

NodeKey = tuple[int, int]


@dataclass
class _Line:
    path: Path
    lineno: int
    tokens: list[str]

    def where(self) -> str:
        return f"{self.path}:{self.lineno}"


def detect_name(folder: str | Path) -> str:
    """The ``<name>`` of the authors' files in ``folder``, from its single ``graph_<name>.txt``.

    Parameters
    ----------
    folder : str or Path
        Folder holding the five text files.

    Returns
    -------
    str
        The name, e.g. ``"tray_13_20"``.

    Raises
    ------
    DmgFormatError
        When the folder does not exist, holds no ``graph_*.txt`` or several of them.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DmgFormatError(f"{folder}: not a folder; give the folder that holds the authors' graph_*.txt and node_*.txt files")
    graphs = sorted(p.name for p in folder.glob("graph_*.txt") if p.is_file())
    if not graphs:
        raise DmgFormatError(f"{folder}: no graph_<name>.txt file; this is not a folder of the authors' DMG text files")
    if len(graphs) > 1:
        names = ", ".join(g[len("graph_"):-len(".txt")] for g in graphs)
        raise DmgFormatError(f"{folder}: several DMGs in this folder ({names}); choose one by its name", param="name")
    return graphs[0][len("graph_"):-len(".txt")]


def load_authors_dmg(folder: str | Path, name: str | None = None) -> DMG:
    """Read a DMG written by the authors' C++ code (five ``*_<name>.txt`` files).

    Parameters
    ----------
    folder : str or Path
        Folder holding ``graph_<name>.txt``, ``node_angle_<name>.txt``, ``node_component_<name>.txt``,
        ``component_normal_<name>.txt`` and ``node_position_<name>.txt``.
    name : str, optional
        The files' common suffix (``"tray_13_20"``); detected from the folder's single
        ``graph_*.txt`` when omitted.

    Returns
    -------
    DMG
        Nodes sorted by ``(sv, ac)`` with labels ``"sv:ac"``, arcs in our angle convention, widths
        0 (positions are the authors' mid-plane grasp points), edges with length = cost = Euclidean
        distance and NaN angle. ``meta`` records the source folder and format, the angle step and
        the median edge length, and ``build.imported = True``.

    Raises
    ------
    DmgFormatError
        For a missing file, a malformed line (file and line number in the message), a node missing
        from one of the node files, an adjacency to an unknown node, a self-loop, a component without
        a normal, a node whose angles are not one contiguous run. An asymmetric adjacency is only
        logged as a warning (logger ``"dmgplan"``) and made symmetric.

    Notes
    -----
    The authors' finger direction for angle ``t`` (degrees) is ``(-cos t, sin t, 0)`` in the tray
    frame; it is our gripper x axis (contact towards palm), so our angle is
    ``angle_of_direction(n, (-cos t, sin t, 0))`` for the node's component normal ``n``.
    """
    folder = Path(folder)
    if name is None:
        name = detect_name(folder)
    elif not folder.is_dir():
        raise DmgFormatError(f"{folder}: not a folder; give the folder that holds the authors' graph_*.txt and node_*.txt files")
    paths = {k: folder / f"{k}_{name}.txt" for k in KINDS}
    for p in paths.values():
        if not p.is_file():
            raise DmgFormatError(f"{p}: missing; the authors' DMG needs all of " + ", ".join(f"{kk}_{name}.txt" for kk in KINDS))

    normals = _read_normals(paths["component_normal"])
    keys, positions, comps, angles, angle_where = _read_nodes(paths, normals)
    index = {k: i for i, k in enumerate(keys)}
    edges = _read_edges(paths["graph"], index, paths["node_position"].name)
    # ---- geometry
    pos = np.array([positions[k] for k in keys]).reshape(-1, 3)
    comp = np.array([comps[k] for k in keys], dtype=int)
    nrm = np.array([normals[c] for c in comp]).reshape(-1, 3)
    lengths = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1) if len(edges) else np.zeros(0)

    arc_start, arc_end, step = _arcs(keys, angles, angle_where, nrm)

    labels = [_label(k) for k in keys]
    svs = sorted({k[0] for k in keys})
    point = np.array([svs.index(k[0]) for k in keys], dtype=int)
    step_m = float(np.round(np.median(lengths), 4)) if len(lengths) else 0.0
    meta = {
        "tray": {"source": str(folder), "format": FORMAT, "name": name},
        "resolution": {"angle_step_rad": math.radians(step), "step_m": step_m},
        "gripper": {},
        "build": {"imported": True},
    }
    LOG.debug("imported %s: %d nodes on %d supervoxels, %d edges, angle step %d degrees",
             folder, len(keys), len(svs), len(edges), step)
    return DMG(
        positions=pos, normals=nrm, widths=np.zeros(len(keys)), arc_start=arc_start, arc_end=arc_end,
        component=comp, point=point, edges=edges, lengths=lengths, edge_angles=np.full(len(edges), np.nan),
        base_costs=lengths.copy(), labels=labels, meta=meta,
    )



def _read_normals(path: Path) -> dict[int, np.ndarray]:
    """Unit normal per component id from ``component_normal_<name>.txt``."""
    normals: dict[int, np.ndarray] = {}
    for ln in _lines(path):
        _count(ln, 4, "component nx ny nz")
        c = _int(ln, 0, "component")
        v = np.array([_float(ln, i, "normal component") for i in (1, 2, 3)])
        nv = float(np.linalg.norm(v))
        if nv < 1e-9:
            raise DmgFormatError(f"{ln.where()}: component {c} has a zero normal")
        if c in normals:
            raise DmgFormatError(f"{ln.where()}: component {c} listed twice")
        normals[c] = v / nv
    return normals


def _read_nodes(paths: dict[str, Path], normals: dict[int, np.ndarray]):
    """Positions, components and integer-degree angles per node ``(sv, ac)``, checked against each
    other; returns ``(keys, positions, comps, angles, angle_where)`` with ``keys`` sorted."""
    positions: dict[NodeKey, np.ndarray] = {}
    for ln in _lines(paths["node_position"]):
        _count(ln, 5, "sv ac x y z")
        key = _key(ln)
        _unique(ln, key, positions)
        positions[key] = np.array([_float(ln, i, "coordinate") for i in (2, 3, 4)])
    comps: dict[NodeKey, int] = {}
    for ln in _lines(paths["node_component"]):
        _count(ln, 3, "sv ac component")
        key = _key(ln)
        _unique(ln, key, comps)
        c = _int(ln, 2, "component")
        if c not in normals:
            raise DmgFormatError(f"{ln.where()}: component {c} of node {_label(key)} has no normal in {paths['component_normal'].name}")
        comps[key] = c
    angles: dict[NodeKey, list[int]] = {}
    angle_where: dict[NodeKey, str] = {}
    for ln in _lines(paths["node_angle"]):
        if len(ln.tokens) < 3:
            raise DmgFormatError(f"{ln.where()}: expected 'sv ac theta1 ... thetak' with at least one angle, got {len(ln.tokens)} fields")
        key = _key(ln)
        _unique(ln, key, angles)
        degs = sorted({_int(ln, i, "angle (integer degrees)") % 360 for i in range(2, len(ln.tokens))})
        angles[key] = degs
        angle_where[key] = ln.where()

    keys = sorted(positions)
    for other, fname in ((comps, paths["node_component"]), (angles, paths["node_angle"])):
        missing = [k for k in keys if k not in other]
        extra = sorted(k for k in other if k not in positions)
        if missing:
            raise DmgFormatError(f"{fname}: no line for node {_label(missing[0])} (listed in {paths['node_position'].name})")
        if extra:
            raise DmgFormatError(f"{fname}: node {_label(extra[0])} is not in {paths['node_position'].name}")
    if not keys:
        raise DmgFormatError(f"{paths['node_position']}: no nodes")
    return keys, positions, comps, angles, angle_where


def _read_edges(path: Path, index: dict, node_file: str) -> np.ndarray:
    """Undirected edges (E, 2) of node indices from ``graph_<name>.txt`` (made symmetric)."""
    adj: dict[NodeKey, set[NodeKey]] = {}
    for ln in _lines(path):
        if len(ln.tokens) < 2 or len(ln.tokens) % 2:
            raise DmgFormatError(f"{ln.where()}: expected 'sv ac (nbr_sv nbr_ac)*' (an even number of fields), got {len(ln.tokens)}")
        key = _key(ln)
        if key not in index:
            raise DmgFormatError(f"{ln.where()}: node {_label(key)} is not in the node files ({node_file})")
        if key in adj:
            raise DmgFormatError(f"{ln.where()}: node {_label(key)} listed twice")
        nbrs: set[NodeKey] = set()
        for j in range(2, len(ln.tokens), 2):
            nb = (_int(ln, j, "neighbour sv"), _int(ln, j + 1, "neighbour ac"))
            if nb not in index:
                raise DmgFormatError(f"{ln.where()}: neighbour {_label(nb)} of node {_label(key)} is not in the node files ({node_file})")
            if nb == key:
                raise DmgFormatError(f"{ln.where()}: node {_label(key)} lists itself as a neighbour")
            nbrs.add(nb)
        adj[key] = nbrs
    lonely = [k for k in index if k not in adj]
    if lonely:
        LOG.warning("%s: %d node(s) without an adjacency line (e.g. %s); they keep only the edges other lines give them",
                    path, len(lonely), _label(lonely[0]))
    one_way = sorted((a, b) for a, nb in adj.items() for b in nb if a not in adj.get(b, ()))
    if one_way:
        a, b = one_way[0]
        LOG.warning("%s: adjacency is not symmetric for %d pair(s) (e.g. %s lists %s but not the reverse); made symmetric",
                    path, len(one_way), _label(a), _label(b))
    pairs = sorted({tuple(sorted((index[a], index[b]))) for a, nb in adj.items() for b in nb})
    edges = np.array(pairs, dtype=int).reshape(-1, 2)
    return edges


def _arcs(keys, angles, angle_where, nrm: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Each node's arc ``(arc_start, arc_end)`` (rad, our convention) and the angle step (degrees)."""
    step = angle_step_degrees(angles.values())
    k_samples = 360 // step
    arc_start = np.empty(len(keys))
    arc_end = np.empty(len(keys))
    for i, key in enumerate(keys):
        degs = angles[key]
        mask = np.zeros(k_samples, dtype=bool)
        mask[[d // step for d in degs]] = True
        runs = runs_on_circle(mask)
        if len(runs) != 1:
            txt = "; ".join(f"{a * step}..{b * step}" for a, b in runs)
            raise DmgFormatError(f"{angle_where[key]}: the angles of node {_label(key)} form {len(runs)} separate runs ({txt} degrees, "
                                 f"step {step}); each authors' node must hold one contiguous arc")
        first, last = runs[0]
        t_first, t_last = authors_to_theta(nrm[i], [first * step, last * step])
        if first == last:
            arc_start[i] = arc_end[i] = t_first
            continue
        # the conversion keeps or reverses the sense of rotation depending on the normal
        t_next = float(authors_to_theta(nrm[i], [(first * step + step) % 360])[0])
        if wrap(t_next - t_first) < math.pi:
            arc_start[i], arc_end[i] = t_first, t_last
        else:
            arc_start[i], arc_end[i] = t_last, t_first
    return arc_start, arc_end, step


def authors_direction(t_deg) -> np.ndarray:
    """The authors' finger direction ``(-cos t, sin t, 0)`` for angles ``t`` in degrees, shape (..., 3)."""
    t = np.radians(np.asarray(t_deg, dtype=float))
    return np.stack([-np.cos(t), np.sin(t), np.zeros_like(t)], axis=-1)


def authors_to_theta(normal, t_deg) -> np.ndarray:
    """Our orientation angles (rad, ``[0, 2 pi)``) of the authors' angles ``t_deg`` (degrees) at ``normal``.

    Parameters
    ----------
    normal : array_like, shape (3,)
        The node's unit outward normal.
    t_deg : array_like
        The authors' angles in degrees.

    Returns
    -------
    ndarray
        ``angle_of_direction(normal, (-cos t, sin t, 0))``, same shape as ``t_deg``.
    """
    d = authors_direction(t_deg)
    return np.asarray(angle_of_direction(np.broadcast_to(np.asarray(normal, float), d.shape), d), dtype=float)


def angle_step_degrees(angle_lists) -> int:
    """The angle grid step (integer degrees): gcd of 360 and all differences between angles.

    Parameters
    ----------
    angle_lists : iterable of list of int
        Feasible angles (degrees, in ``[0, 360)``) per node.

    Returns
    -------
    int
        A divisor of 360 (360 when only one distinct angle occurs).
    """
    values = sorted({a for lst in angle_lists for a in lst})
    diffs = [b - a for a, b in zip(values[:-1], values[1:], strict=True)]
    return reduce(math.gcd, diffs, 360)


# ---------------------------------------------------------------------- parsing helpers
def _lines(path: Path):
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise DmgFormatError(f"{path}: not a text file ({exc.reason})") from exc
    except OSError as exc:
        raise DmgFormatError(f"{path}: cannot read ({exc.strerror})") from exc
    for i, raw in enumerate(text.splitlines(), start=1):
        tokens = raw.split()
        if tokens:
            yield _Line(path, i, tokens)


def _count(ln: _Line, n: int, fmt: str) -> None:
    if len(ln.tokens) != n:
        raise DmgFormatError(f"{ln.where()}: expected {n} fields '{fmt}', got {len(ln.tokens)}")


def _int(ln: _Line, i: int, what: str) -> int:
    try:
        return int(ln.tokens[i])
    except ValueError:
        raise DmgFormatError(f"{ln.where()}: field {i + 1} ({what}) is {ln.tokens[i]!r}, expected an integer") from None


def _float(ln: _Line, i: int, what: str) -> float:
    try:
        x = float(ln.tokens[i])
    except ValueError:
        raise DmgFormatError(f"{ln.where()}: field {i + 1} ({what}) is {ln.tokens[i]!r}, expected a number") from None
    if not math.isfinite(x):
        raise DmgFormatError(f"{ln.where()}: field {i + 1} ({what}) is {ln.tokens[i]!r}, expected a finite number")
    return x


def _key(ln: _Line) -> NodeKey:
    return _int(ln, 0, "sv"), _int(ln, 1, "ac")


def _unique(ln: _Line, key: NodeKey, seen: dict) -> None:
    if key in seen:
        raise DmgFormatError(f"{ln.where()}: node {_label(key)} listed twice")


def _label(key: NodeKey) -> str:
    return f"{key[0]}:{key[1]}"
