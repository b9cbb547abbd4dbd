"""The DMG's compact JSON text written from its arrays (dmgplan.dmg.compact).

Oracles: the generic writer ``dumps_compact(dmg.to_dict())`` (the bytes ``dmgplan build`` wrote
before, another code path), and the values of the document rebuilt in the test from the arrays.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from dmgplan.core.jsonio import dumps_compact
from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.compact import dmg_compact_json
from dmgplan.dmg.graph import DMG
from dmgplan.model.tray import Tray


def _fields(d: DMG) -> dict:
    names = ("positions", "normals", "widths", "arc_start", "arc_end", "component", "point", "edges", "lengths",
             "edge_angles", "base_costs", "labels", "meta")
    return {k: getattr(d, k) for k in names}


@pytest.fixture(scope="module")
def built():
    return build_dmg(Tray.load("pybullet_tray"), 0.02, math.radians(20))


def _oracle_values(d: DMG) -> tuple[list, list]:
    """Nodes and edges as the document must hold them (rounded to 12 significant digits)."""
    r = lambda x: 0.0 if x == 0.0 else float(f"{x:.12g}")  # noqa: E731
    nodes = []
    for i in range(d.n_nodes):
        nd = {"arcs": [[r(d.arc_start[i]), r(d.arc_end[i])]], "component": int(d.component[i]), "id": i,
              "normal": [r(x) for x in d.normals[i]], "point": int(d.point[i]),
              "position": [r(x) for x in d.positions[i]], "width": r(d.widths[i])}
        if d.labels is not None:
            nd["label"] = d.labels[i]
        nodes.append(nd)
    edges = []
    for i, (u, v) in enumerate(d.edges):
        ed = {"cost": r(d.base_costs[i]) if np.isfinite(d.base_costs[i]) else "inf", "length": r(d.lengths[i]),
              "u": int(u), "v": int(v)}
        if np.isfinite(d.edge_angles[i]):
            ed["angle"] = r(d.edge_angles[i])
        edges.append(ed)
    return nodes, edges


@pytest.mark.parametrize("deterministic", [True, False])
def test_built_dmg_same_bytes_as_the_generic_writer(built, deterministic):
    text = dmg_compact_json(built, deterministic)
    assert text == dumps_compact(built.to_dict(), deterministic)
    doc = json.loads(text)
    assert (doc["nodes"], doc["edges"]) == _oracle_values(built)
    if deterministic:
        assert doc["build"]["time_s"] == 0.0


def test_labels_blocked_edges_unknown_angles_and_awkward_floats(built):
    """Labels (non-ASCII, long), "inf" and NaN costs, NaN angles, -0.0, tiny and large numbers."""
    rng = np.random.default_rng(7)
    f = _fields(built)
    n = built.n_nodes
    f["labels"] = ["sv:" + "é" * int(rng.integers(0, 80)) for _ in range(n)]
    cost = np.array(built.base_costs)
    cost[::5], cost[1::7], cost[2::9] = np.inf, np.nan, rng.random(len(cost[2::9])) * 1e7
    f["base_costs"] = cost
    ang = np.array(built.edge_angles)
    ang[::3] = np.nan
    f["edge_angles"] = ang
    pos = np.array(built.positions)
    pos[::4, 0], pos[1::4, 1], pos[2::4, 2] = -0.0, 1.2345678901234567e-17, -98765.43210987654
    f["positions"] = pos
    d = DMG(**f)
    text = dmg_compact_json(d)
    assert text == dumps_compact(d.to_dict())
    assert (json.loads(text)["nodes"], json.loads(text)["edges"]) == _oracle_values(d)
    assert '"cost": "inf"' in text and not re.search(r"[\[ ]-0\.0[,\]]", text)


def test_empty_and_edgeless():
    one = DMG(np.zeros((1, 3)), [[0.0, 0.0, 1.0]], [0.01], [0.0], [math.pi], [0], [0], np.zeros((0, 2), int),
              [], [], [], meta={"tray": {"name": "dot"}})
    assert dmg_compact_json(one) == dumps_compact(one.to_dict())
    assert '"edges": []' in dmg_compact_json(one)


def test_values_json_cannot_hold_are_refused_like_the_generic_writer(built):
    f = _fields(built)
    pos = np.array(built.positions)
    pos[3, 1] = np.nan
    f["positions"] = pos
    d = DMG(**f)
    with pytest.raises(ValueError, match="non-finite"):
        dumps_compact(d.to_dict())
    with pytest.raises(ValueError, match="non-finite"):
        dmg_compact_json(d)
