"""A DMG's document as compact JSON text, written straight from its arrays.

:func:`dmg_compact_json` returns the same text, byte for byte, as
``dumps_compact(dmg_to_dict(dmg))`` (:func:`dmgplan.core.jsonio.dumps_compact`,
:func:`dmgplan.dmg.serial.dmg_to_dict`): keys sorted, floats rounded to
:data:`~dmgplan.core.jsonio.FLOAT_DIGITS` significant digits, an edge on one line when it fits in
the layout's width, a node (its arcs are an array of arrays) one line per key. It skips the document's per-value Python objects: each distinct
float of an array is rounded and printed once (``np.unique``) and the lines are assembled from
those strings, so writing a 2 mm DMG (7,548 nodes, 28,860 edges) takes a few tens of ms instead of
about a second. The small parts (tray, resolution, gripper, build, components) go through
:func:`~dmgplan.core.jsonio.dumps_compact` itself.
"""

from __future__ import annotations

import json

import numpy as np

from dmgplan.core.jsonio import FLOAT_DIGITS, dumps_compact
from dmgplan.dmg.serial import dmg_head, dmg_to_dict

WIDTH = 160
"""Line width of :func:`~dmgplan.core.jsonio.dumps_compact`'s layout (its default)."""

_LEVEL = 2
"""Indentation of a node or an edge record in the document (top-level key, then its list)."""


def dmg_compact_json(dmg, deterministic: bool | None = None) -> str:
    """``dumps_compact(dmg_to_dict(dmg), deterministic)``, computed from the DMG's arrays.

    Parameters
    ----------
    dmg : DMG
        The graph (:class:`dmgplan.dmg.graph.DMG`); not modified.
    deterministic : bool, optional
        Write the build's timing as 0.0 (as :func:`~dmgplan.core.jsonio.dumps_compact`).

    Returns
    -------
    str
        The document's text, without a trailing newline. A DMG with a value JSON cannot hold
        (NaN or infinite positions, normals, widths, arcs or lengths) goes through the generic
        encoder, which refuses it with the same error.
    """
    floats = (dmg.positions, dmg.normals, dmg.widths, dmg.arc_start, dmg.arc_end, dmg.lengths)
    if not all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in floats):
        return dumps_compact(dmg_to_dict(dmg), deterministic)
    text = dumps_compact({**dmg_head(dmg), "nodes": [], "edges": []}, deterministic)
    if dmg.n_nodes:
        text = text.replace('\n "nodes": [],\n', '\n "nodes": ' + _block(_node_lines(dmg)) + ",\n", 1)
    if dmg.n_edges:
        text = text.replace('\n "edges": [],\n', '\n "edges": ' + _block(_edge_lines(dmg)) + ",\n", 1)
    return text


def _block(records: list[str]) -> str:
    """A list of records laid out one per line at :data:`_LEVEL`."""
    pad = " " * _LEVEL
    return "[\n" + ",\n".join(pad + r for r in records) + "\n" + " " * (_LEVEL - 1) + "]"


def _strings(a) -> list[str]:
    """JSON text of each float of ``a`` (any shape, flattened), rounded as the JSON writer rounds."""
    a = np.asarray(a, dtype=float).ravel()
    if not a.size:
        return []
    values, inverse = np.unique(a, return_inverse=True)
    text = np.array([repr(0.0 if x == 0.0 else float(f"{x:.{FLOAT_DIGITS}g}")) for x in values.tolist()], dtype=object)
    return text[inverse.ravel()].tolist()


def _record(pairs: list[tuple[str, str]]) -> str:
    """One record (sorted keys, values already as JSON text) one key a line, as the layout writes a
    record that is not flat or does not fit on one line."""
    inner = " " * (_LEVEL + 1)
    return "{\n" + ",\n".join(f'{inner}"{k}": {v}' for k, v in pairs) + "\n" + " " * _LEVEL + "}"


def _node_lines(dmg) -> list[str]:
    """The node records (keys: arcs, component, id, label, normal, point, position, width), one key a
    line: the arcs are an array of arrays, so a node is never written on one line."""
    pos, nrm = _strings(dmg.positions), _strings(dmg.normals)
    wid, a0, a1 = _strings(dmg.widths), _strings(dmg.arc_start), _strings(dmg.arc_end)
    comp = np.asarray(dmg.component).tolist()
    point = np.asarray(dmg.point).tolist()
    labels = dmg.labels
    out = []
    for i in range(dmg.n_nodes):
        pairs = [("arcs", f"[[{a0[i]}, {a1[i]}]]"), ("component", str(int(comp[i]))), ("id", str(i))]
        if labels is not None:
            pairs.append(("label", json.dumps(labels[i])))
        j = 3 * i
        pairs += [("normal", f"[{nrm[j]}, {nrm[j + 1]}, {nrm[j + 2]}]"), ("point", str(int(point[i]))),
                  ("position", f"[{pos[j]}, {pos[j + 1]}, {pos[j + 2]}]"), ("width", wid[i])]
        out.append(_record(pairs))
    return out


def _edge_lines(dmg) -> list[str]:
    """The edge records (keys: angle when finite, cost (``"inf"`` when not finite: blocked), length,
    u, v), each on one line when it fits in :data:`WIDTH` at :data:`_LEVEL`."""
    ang = np.asarray(dmg.edge_angles, dtype=float)
    has_angle = np.isfinite(ang).tolist()
    angles = _strings(np.where(np.isfinite(ang), ang, 0.0))
    costs = np.asarray(dmg.base_costs, dtype=float)
    finite = np.isfinite(costs)
    cost = np.array(_strings(np.where(finite, costs, 0.0)), dtype=object)
    cost[~finite] = '"inf"'
    cost = cost.tolist()
    length = _strings(dmg.lengths)
    uv = np.asarray(dmg.edges).reshape(-1, 2).tolist()
    fits = WIDTH - _LEVEL
    out = []
    for i, (u, v) in enumerate(uv):
        if has_angle[i]:
            line = f'{{"angle": {angles[i]}, "cost": {cost[i]}, "length": {length[i]}, "u": {int(u)}, "v": {int(v)}}}'
        else:
            line = f'{{"cost": {cost[i]}, "length": {length[i]}, "u": {int(u)}, "v": {int(v)}}}'
        if len(line) > fits:
            pairs = [("cost", cost[i]), ("length", length[i]), ("u", str(int(u))), ("v", str(int(v)))]
            line = _record(([("angle", angles[i])] if has_angle[i] else []) + pairs)
        out.append(line)
    return out
