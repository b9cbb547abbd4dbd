"""DMG data, JSON round trip and path search (dmgplan.dmg.graph, dmgplan.dmg.serial, dmgplan.dmg.search)."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import pickle

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from support import AUTHORS_DMG

from dmgplan.core.jsonio import dumps
from dmgplan.dmg.authors import load_authors_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.search import PathSearch
from dmgplan.dmg.serial import SCHEMA
from dmgplan.errors import DmgFormatError, InputError, UnreachableError

REF = AUTHORS_DMG


@pytest.fixture(scope="module")
def authors():
    return load_authors_dmg(REF)


def small_dmg(n_extra_component=True):
    """A hand-made DMG: a square 0-1-2-3 with a diagonal 0-2, and (optionally) a pair 4-5 apart."""
    pos = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    edges = [[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]]
    comp = [0, 0, 0, 0]
    if n_extra_component:
        pos += [[5, 5, 0], [6, 5, 0]]
        edges += [[4, 5]]
        comp += [1, 1]
    pos = np.array(pos, float)
    e = np.array(edges)
    length = np.linalg.norm(pos[e[:, 1]] - pos[e[:, 0]], axis=1)
    n = len(pos)
    return DMG(pos, np.tile([0, 0, 1.0], (n, 1)), np.full(n, 0.005), np.zeros(n), np.full(n, 1.0), comp,
               np.arange(n), e, length, np.full(len(e), 0.5), length.copy(),
               meta={"tray": {"name": "hand"}, "resolution": {"step_m": 1.0}})


# ---------------------------------------------------------------------- round trip
def test_round_trip_built(dmg10, tmp_path):
    f = dmg10.save(tmp_path / "a.dmg.json")
    again = DMG.load(f)
    assert again.equals(dmg10) and dmg10.equals(again)
    assert np.array_equal(again.point, dmg10.point)
    assert np.allclose(again.base_costs, dmg10.base_costs, rtol=1e-11, atol=0)  # 12 significant digits in JSON
    # the JSON form is a fixed point: save(load(save(d))) is byte-identical and to_dict equal
    g = again.save(tmp_path / "b.dmg.json")
    assert f.read_bytes() == g.read_bytes()
    assert DMG.load(g).to_dict() == again.to_dict()
    # the file's contents are what docs/dmg.md promises
    d = json.loads(f.read_text())
    assert d["schema"] == SCHEMA == "dmgplan.dmg/1"
    assert {"tray", "resolution", "gripper", "build", "components", "nodes", "edges"} <= set(d)
    nd = d["nodes"][0]
    assert {"id", "position", "normal", "arcs", "component"} <= set(nd)
    assert len(nd["arcs"]) == 1 and len(nd["arcs"][0]) == 2
    assert {"u", "v", "length", "cost"} <= set(d["edges"][0])
    assert d["tray"]["sha256"] and d["resolution"]["step_m"] == 0.01
    assert d["gripper"]["boxes"][0]["center"] and d["gripper"]["boxes"][0]["size"]


def test_round_trip_to_dict_equal(dmg10):
    d = dmg10.to_dict()
    again = DMG.from_dict(json.loads(dumps(d)))
    assert again.equals(dmg10)
    assert json.loads(dumps(again.to_dict())) == json.loads(dumps(d))


def test_round_trip_labels_and_nan_angles(authors, tmp_path):
    f = authors.save(tmp_path / "ref.dmg.json")
    again = DMG.load(f)
    assert again.equals(authors) and again.labels == authors.labels
    assert np.all(np.isnan(again.edge_angles))
    assert again.node_id("795:0") == authors.node_id("795:0")


def test_round_trip_infinite_cost(tmp_path):
    d = small_dmg()
    f = _with_base_costs(d, _blocked(d.base_costs, [1])).save(tmp_path / "inf.dmg.json")
    assert json.loads(f.read_text())["edges"][1]["cost"] == "inf"
    again = DMG.load(f)
    assert math.isinf(again.base_costs[1]) and again.equals(_with_base_costs(d, _blocked(d.base_costs, [1])))


def _blocked(costs, rows):
    c = np.array(costs)
    c[rows] = math.inf
    return c


def _with_base_costs(d, costs):
    return dataclasses.replace(d, base_costs=costs)


def test_equals_detects_differences(dmg10):
    assert dataclasses.replace(dmg10).equals(dmg10)
    arc_end = np.array(dmg10.arc_end)
    arc_end[3] += 1e-6
    assert not dataclasses.replace(dmg10, arc_end=arc_end).equals(dmg10)
    comp = np.array(dmg10.component)
    comp[0] += 1
    assert not dataclasses.replace(dmg10, component=comp).equals(dmg10)


# ---------------------------------------------------------------------- format errors
def _base():
    return small_dmg().to_dict()


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: d.update(schema="dmgplan.dmg/2"), "unknown schema"),
        (lambda d: d.pop("schema"), "no 'schema' key"),
        (lambda d: d["edges"].append({"u": 0, "v": 9, "length": 1.0, "cost": 1.0}), "names a node that does not exist"),
        (lambda d: d["edges"].append({"u": -1, "v": 2, "length": 1.0, "cost": 1.0}), "does not exist"),
        (lambda d: d["edges"].append({"u": 2, "v": 2, "length": 1.0, "cost": 1.0}), "self-loop"),
        (lambda d: d["edges"][0].update(length=-1.0), "negative edge length"),
        (lambda d: d["nodes"][1].update(position=[float("nan"), 0, 0]), "non-finite position"),
        (lambda d: d["nodes"][1].update(normal=[0, float("inf"), 1]), "non-finite normal"),
        (lambda d: d["nodes"][2].update(arcs=[[0.0, float("nan")]]), "non-finite arcs"),
        (lambda d: d["edges"][0].update(length=float("inf")), "non-finite edge length"),
        (lambda d: d["nodes"][1].update(id=7), "node ids must be"),
        (lambda d: d["nodes"][0].update(arcs=[[0, 1], [2, 3]]), "2 arcs"),
        (lambda d: d["nodes"][0].pop("position"), "malformed"),
        (lambda d: d["nodes"][0].update(position=[0, 0]), "malformed"),
        (lambda d: d["edges"][0].pop("u"), "malformed"),
        (lambda d: d.update(nodes=None), "malformed"),
    ],
)
def test_format_errors(edit, match):
    d = _base()
    edit(d)
    with pytest.raises(DmgFormatError, match=match) as exc:
        DMG.from_dict(d, source="x.json")
    assert "\n" not in str(exc.value) and "x.json" in str(exc.value)


def test_format_errors_from_files(tmp_path):
    d = _base()
    d["nodes"][0]["position"] = [float("nan"), 0.0, 0.0]
    f = tmp_path / "nan.json"
    f.write_text(json.dumps(d))  # python writes the NaN literal, which json.loads accepts
    assert "NaN" in f.read_text()
    with pytest.raises(DmgFormatError, match="non-finite"):
        DMG.load(f)
    g = tmp_path / "list.json"
    g.write_text("[1, 2]")
    with pytest.raises(DmgFormatError):
        DMG.load(g)
    h = tmp_path / "broken.json"
    h.write_text('{"schema": "dmgplan.dmg/1", "nodes": [')
    with pytest.raises(InputError, match="not valid JSON"):
        DMG.load(h)
    with pytest.raises(InputError, match="not found"):
        DMG.load(tmp_path / "none.json")


# ---------------------------------------------------------------------- node references
def test_node_id(authors):
    d = small_dmg()
    assert d.node_id(3) == 3 and d.node_id(np.int64(2)) == 2 and d.node_id("4") == 4 and d.node_id(" 5 ") == 5
    for bad in (6, -1, "6", "-1"):
        with pytest.raises(InputError, match="out of range"):
            d.node_id(bad)
    with pytest.raises(InputError, match="no node with label"):
        d.node_id("1:0")  # no labels on a built DMG
    # by label on the imported DMG; ids as strings still work
    i = authors.node_id("1:0")
    assert authors.labels[i] == "1:0"
    assert authors.node_id("35:1") == authors.labels.index("35:1")
    assert authors.node_id(str(i)) == i
    with pytest.raises(InputError, match="no node with label '9999:0'"):
        authors.node_id("9999:0")


# ---------------------------------------------------------------------- shortest paths
def _scipy_dist(dmg, costs=None):
    e = dmg.edges
    costs = dmg.base_costs if costs is None else costs
    ok = np.isfinite(costs)
    m = coo_matrix((costs[ok], (e[ok, 0], e[ok, 1])), shape=(dmg.n_nodes, dmg.n_nodes)).tocsr()
    return dijkstra(m, directed=False)


def _check_path(dmg, path, cost, s, t, costs=None):
    costs = dmg.base_costs if costs is None else costs
    assert path[0] == s and path[-1] == t
    rows = dmg.path_edges(path)  # KeyError if a step is not an edge
    assert cost == pytest.approx(float(costs[rows].sum()), rel=1e-12)
    assert len(set(path)) == len(path)


def test_shortest_path_vs_scipy(dmg10):
    dist = _scipy_dist(dmg10)
    rng = np.random.default_rng(99)
    search = PathSearch(dmg10)
    for s, t in rng.integers(0, dmg10.n_nodes, size=(60, 2)):
        s, t = int(s), int(t)
        path, cost = search.shortest_path(s, t)
        assert cost == pytest.approx(dist[s, t], rel=1e-12, abs=1e-15)
        _check_path(dmg10, path, cost, s, t)
        assert dmg10.path_length(path) == pytest.approx(cost)


def test_shortest_path_with_changed_costs_vs_scipy(dmg10):
    d = dmg10
    PathSearch(d).graph()  # a search on the base costs first: another cost array is another search
    rng = np.random.default_rng(5)
    costs = d.base_costs * rng.uniform(1, 50, d.n_edges)
    costs[rng.random(d.n_edges) < 0.05] = np.inf
    search = PathSearch(d, costs)
    dist = _scipy_dist(d, costs)
    for s, t in rng.integers(0, d.n_nodes, size=(40, 2)):
        s, t = int(s), int(t)
        if not np.isfinite(dist[s, t]):
            with pytest.raises(UnreachableError):
                search.shortest_path(s, t)
            continue
        path, cost = search.shortest_path(s, t)
        assert cost == pytest.approx(dist[s, t], rel=1e-12)
        _check_path(d, path, cost, s, t, costs)
    # the DMG's own costs give the answers of the base costs
    assert PathSearch(d).shortest_path(0, d.n_nodes - 1)[1] == pytest.approx(_scipy_dist(dmg10)[0, d.n_nodes - 1])


def test_shortest_path_by_hand():
    d = small_dmg()
    path, cost = PathSearch(d).shortest_path(0, 2)
    assert path == [0, 2] and cost == pytest.approx(math.sqrt(2))
    # make the diagonal expensive: around the square (length 2)
    c = d.base_costs.copy()
    c[4] = 10.0
    path, cost = PathSearch(d, c).shortest_path(0, 2)
    assert cost == pytest.approx(2.0) and path in ([0, 1, 2], [0, 3, 2])


def test_null_path():
    d = small_dmg()
    assert PathSearch(d).shortest_path(3, 3) == ([3], 0.0)
    assert d.path_length([3]) == 0.0


def test_unreachable():
    d = small_dmg()
    with pytest.raises(UnreachableError, match="component 1") as exc:
        PathSearch(d).shortest_path(0, 5)
    assert "node 5" in str(exc.value) and "node 0" in str(exc.value)
    # same component, but every edge of node 3 blocked
    c = _blocked(d.base_costs, [2, 3])
    with pytest.raises(UnreachableError, match="blocked"):
        PathSearch(d, c).shortest_path(0, 3)
    assert PathSearch(d, c).n_components() == 3  # blocked edges are left out of the graph
    assert d.n_components(c) == 3 and d.n_components() == 2


def test_queries(dmg10):
    assert dmg10.grasp_points.shape == (dmg10.n_nodes, 3)
    assert np.allclose(dmg10.grasp_points[:, 2], 0.0025)  # the plate's mid-plane
    # nearest node to a grasp point on the left band: one of the nodes at that point, largest arc
    i = dmg10.nearest_node([-0.131, 0.0])
    assert np.allclose(dmg10.positions[i, :2], [-0.131, 0.005]) or np.allclose(dmg10.positions[i, :2], [-0.131, -0.005])
    summary = dmg10.components_summary()
    assert len(summary) == 1 and summary[0]["nodes"] == dmg10.n_nodes
    assert np.allclose(summary[0]["normal"], [0, 0, 1])
    assert len(dmg10.identity()) == 16 and dmg10.identity() == pickle.loads(pickle.dumps(dmg10)).identity()


def test_a_dmg_cannot_be_changed_and_keeps_no_reference_to_what_it_was_made_from(dmg10):
    arrays = {f.name: getattr(dmg10, f.name) for f in dataclasses.fields(DMG) if f.name not in ("labels", "meta")}
    for name, a in arrays.items():
        assert not a.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            a[0] = a[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        dmg10.base_costs = np.zeros(dmg10.n_edges)
    # the caller's arrays and meta are copied, not frozen or shared
    lengths = np.array([1.0, 2.0])
    meta = {"tray": {"name": "hand"}}
    d = DMG(np.zeros((2, 3)), np.tile([0, 0, 1.0], (2, 1)), [0, 0], [0, 0], [1, 1], [0, 0], [0, 1], [[0, 1]], lengths[:1],
            [0.0], lengths[:1], None, meta)
    assert lengths.flags.writeable and d.meta == meta and d.meta is not meta and d.meta["tray"] is not meta["tray"]
    lengths[0] = 5.0
    assert d.lengths[0] == 1.0 and d.base_costs[0] == 1.0
    # a pickled DMG comes back read-only too (worker processes)
    again = pickle.loads(pickle.dumps(dmg10))
    assert again.equals(dmg10) and not again.base_costs.flags.writeable


def test_constructor_shapes():
    d = small_dmg(n_extra_component=False)
    assert d.n_nodes == 4 and d.n_edges == 5
    assert np.allclose(d.arc_lengths, 1.0)
    with pytest.raises(ValueError):
        DMG(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(3), np.zeros(2), np.zeros(2), [0, 0], [0, 1],
            np.zeros((0, 2)), [], [], [])
    _ = copy.deepcopy(d.meta)


def test_component_count_leaves_blocked_edges_out_as_networkx_counts_them(dmg10):
    import networkx as nx

    d = dmg10
    assert d.n_components() == nx.number_connected_components(PathSearch(d).graph()) == 1
    # block the edges crossing x = -50 mm, and the first 7 edges: the graph falls apart
    costs = d.base_costs.copy()
    x = d.grasp_points[:, 0]
    cut = (x[d.edges[:, 0]] < -0.05) != (x[d.edges[:, 1]] < -0.05)
    costs[cut] = np.inf
    costs[:7] = np.inf
    g = nx.Graph()
    g.add_nodes_from(range(d.n_nodes))
    g.add_edges_from(map(tuple, d.edges[np.isfinite(costs)].tolist()))
    search = PathSearch(d, costs)
    assert search.n_components() == nx.number_connected_components(g) == nx.number_connected_components(search.graph()) >= 2


@pytest.mark.parametrize("which", ["hand", "built"])
def test_edge_rows_are_found_in_either_order_and_a_non_edge_is_refused(which, dmg10):
    dmg = small_dmg() if which == "hand" else dmg10  # the hand-made one lists its edges out of order
    table = {(min(u, v), max(u, v)): k for k, (u, v) in enumerate(dmg.edges.tolist())}
    rng = np.random.default_rng(5)
    for k in rng.permutation(dmg.n_edges)[:200].tolist():
        u, v = dmg.edges[k].tolist()
        assert dmg.edge_index(u, v) == dmg.edge_index(v, u) == table[(min(u, v), max(u, v))] == k
    pairs = dmg.edges[rng.integers(0, dmg.n_edges, 50)]
    flip = rng.random(50) < 0.5
    u, v = np.where(flip, pairs[:, 1], pairs[:, 0]), np.where(flip, pairs[:, 0], pairs[:, 1])
    assert dmg.edge_rows(u, v).tolist() == [table[(min(a, b), max(a, b))] for a, b in zip(u.tolist(), v.tolist())]
    missing = next((a, b) for a in range(dmg.n_nodes) for b in range(a + 1, dmg.n_nodes) if (a, b) not in table)
    with pytest.raises(KeyError):
        dmg.edge_index(*missing)
    with pytest.raises(KeyError):
        dmg.edge_rows([dmg.edges[0, 0], missing[1]], [dmg.edges[0, 1], missing[0]])
    with pytest.raises(KeyError):
        dmg.edge_index(0, dmg.n_nodes)  # no such node
