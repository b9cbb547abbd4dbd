"""The DMG's wire format: ``dmgplan.dmg/1`` JSON (docs/dmg.md), written and read with its checks.

:func:`dmg_to_dict` writes the document of a :class:`~dmgplan.dmg.graph.DMG`; :func:`dmg_fields`
checks a document and returns the constructor fields of the DMG it describes
(:meth:`DMG.from_dict <dmgplan.dmg.graph.DMG.from_dict>` and :meth:`DMG.load
<dmgplan.dmg.graph.DMG.load>` build it). Costs are written as numbers, ``"inf"`` for a blocked edge.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core import schemas
from dmgplan.core.jsonio import read_json, write_json
from dmgplan.errors import DmgFormatError

SCHEMA = schemas.DMG


def dmg_to_dict(dmg) -> dict[str, Any]:
    """JSON-ready dict in the ``dmgplan.dmg/1`` format (see docs/dmg.md) of a DMG."""
    nodes = []
    for i in range(dmg.n_nodes):
        nd = {
            "id": i,
            "position": dmg.positions[i].tolist(),
            "normal": dmg.normals[i].tolist(),
            "width": float(dmg.widths[i]),
            "arcs": [[float(dmg.arc_start[i]), float(dmg.arc_end[i])]],
            "component": int(dmg.component[i]),
            "point": int(dmg.point[i]),
        }
        if dmg.labels is not None:
            nd["label"] = dmg.labels[i]
        nodes.append(nd)
    edges = []
    for i, (u, v) in enumerate(dmg.edges):
        ed = {"u": int(u), "v": int(v), "length": float(dmg.lengths[i]), "cost": _cost_json(dmg.base_costs[i])}
        if np.isfinite(dmg.edge_angles[i]):
            ed["angle"] = float(dmg.edge_angles[i])
        edges.append(ed)
    return {**dmg_head(dmg), "nodes": nodes, "edges": edges}


def dmg_head(dmg) -> dict[str, Any]:
    """Everything of :func:`dmg_to_dict` but the nodes and edges (schema, tray, resolution, gripper,
    build, components); a copy, never the DMG's own meta."""
    meta = copy.deepcopy(dmg.meta)
    return {
        "schema": SCHEMA,
        "tray": meta.get("tray", {}),
        "resolution": meta.get("resolution", {}),
        "gripper": meta.get("gripper", {}),
        "build": meta.get("build", {}),
        "components": dmg.components_summary(),
    }


def _parse(d: dict[str, Any], source: str) -> dict[str, Any]:
    """The arrays of a document (no consistency checks yet); DmgFormatError when it is malformed."""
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
        return {
            "pos": np.array([nd["position"] for nd in nodes], dtype=float).reshape(n, 3),
            "nrm": np.array([nd["normal"] for nd in nodes], dtype=float).reshape(n, 3),
            "wid": np.array([nd.get("width", 0.0) for nd in nodes], dtype=float),
            "arcs": np.array([nd["arcs"][0] for nd in nodes], dtype=float).reshape(n, 2),
            "comp": np.array([nd["component"] for nd in nodes], dtype=int),
            "point": np.array([nd.get("point", nd["id"]) for nd in nodes], dtype=int),
            "labels": [str(nd["label"]) for nd in nodes] if nodes and all("label" in nd for nd in nodes) else None,
            "uv": np.array([[e["u"], e["v"]] for e in edges], dtype=int).reshape(-1, 2),
            "length": np.array([e["length"] for e in edges], dtype=float),
            "cost": np.array([_cost_from_json(e.get("cost", e["length"])) for e in edges], dtype=float),
            "ang": np.array([e.get("angle", math.nan) for e in edges], dtype=float),
        }
    except DmgFormatError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise DmgFormatError(f"{source}: malformed DMG ({type(exc).__name__}: {exc}); rebuild it with 'dmgplan build'") from exc


def _check(a: dict[str, Any], edges: list, source: str) -> None:
    """Consistency of the parsed arrays: finite values, edges between existing nodes, unit normals."""
    n = len(a["pos"])
    for name, key in (("position", "pos"), ("normal", "nrm"), ("arcs", "arcs"), ("edge length", "length")):
        if not np.all(np.isfinite(a[key])):
            raise DmgFormatError(f"{source}: non-finite {name} values")
    uv, length, cost = a["uv"], a["length"], a["cost"]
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
    nrm, wid = a["nrm"], a["wid"]
    bad_n = np.flatnonzero(np.abs(np.linalg.norm(nrm, axis=1) - 1.0) > 1e-6)
    if bad_n.size:
        raise DmgFormatError(f"{source}: node {int(bad_n[0])}: normal {nrm[bad_n[0]].tolist()} is not a unit vector")
    if np.any(~(wid >= 0)):
        k = int(np.flatnonzero(~(wid >= 0))[0])
        raise DmgFormatError(f"{source}: node {k}: width {wid[k]!r} must be a finite number >= 0 (m)")


def dmg_fields(d: dict[str, Any], source: str = "DMG") -> dict[str, Any]:
    """Check a ``dmgplan.dmg/1`` dict and return the :class:`~dmgplan.dmg.graph.DMG` constructor's fields.

    Raises :class:`DmgFormatError` naming the first problem found (``source`` names the document).
    """
    a = _parse(d, source)
    _check(a, d["edges"], source)
    uv = np.sort(a["uv"], axis=1) if len(a["uv"]) else a["uv"]
    meta = {k: d.get(k, {}) for k in ("tray", "resolution", "gripper", "build")}
    return {"positions": a["pos"], "normals": a["nrm"], "widths": a["wid"], "arc_start": a["arcs"][:, 0],
            "arc_end": a["arcs"][:, 1], "component": a["comp"], "point": a["point"], "edges": uv,
            "lengths": a["length"], "edge_angles": a["ang"], "base_costs": a["cost"], "labels": a["labels"],
            "meta": meta}


def read_dmg_fields(path: str | Path) -> dict[str, Any]:
    """:func:`dmg_fields` of a DMG JSON file."""
    return dmg_fields(read_json(path), source=str(path))


def write_dmg(path: str | Path, doc: dict[str, Any]) -> Path:
    """Write a DMG document (:func:`dmg_to_dict`) as JSON, atomically."""
    return write_json(path, doc)


def _cost_json(c: float):
    return float(c) if np.isfinite(c) else "inf"


def _cost_from_json(c) -> float:
    if c == "inf":
        return math.inf
    return float(c)
