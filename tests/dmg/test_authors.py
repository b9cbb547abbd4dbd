"""Import of the authors' DMG text format (dmgplan.dmg.authors, ``dmgplan import-dmg``)."""

from __future__ import annotations

import heapq
import json
import logging
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from support import AUTHORS_DMG, DMGPLAN
from typer.testing import CliRunner

from dmgplan.dmg.authors import angle_step_degrees, detect_name, load_authors_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.dmg.search import PathSearch
from dmgplan.errors import DmgFormatError
from dmgplan.geometry.arcs import arc_contains, arc_intersection, arc_length, arc_middle
from dmgplan.geometry.frames import approach_direction

REF = AUTHORS_DMG  # the authors' DMG of the paper's tray, shipped with the tests

NAME = "tray_13_20"
STEP = math.radians(20.0)
# the plate of dmg_tray.stl, in metres
XMIN, XMAX, YMIN, YMAX = -0.136, 0.164, -0.1, 0.1
FINGER = 0.040


@pytest.fixture(scope="module")
def dmg() -> DMG:
    return load_authors_dmg(REF)


def _raw(kind: str) -> list[list[str]]:
    """Token lists of the non-empty lines of one reference file (independent of dmgplan.dmg.authors)."""
    text = (REF / f"{kind}_{NAME}.txt").read_text()
    return [ln.split() for ln in text.splitlines() if ln.strip()]


def _copy(tmp_path: Path) -> Path:
    dst = tmp_path / "ref"
    shutil.copytree(REF, dst)
    return dst


def _edit_line(path: Path, lineno: int, fn) -> None:
    lines = path.read_text().splitlines()
    lines[lineno - 1] = fn(lines[lineno - 1])
    path.write_text("\n".join(lines) + "\n")


# ---------------------------------------------------------------------- counts and structure
def test_counts(dmg):
    assert dmg.n_nodes == 84
    assert dmg.n_edges == 214
    assert dmg.n_components() == 1
    svs = [lab.split(":")[0] for lab in dmg.labels]
    assert len(set(svs)) == 80
    two = sorted(int(s) for s in set(svs) if svs.count(s) == 2)
    assert two == [35, 193, 625, 783]
    # nodes on one supervoxel share the point index and the position
    assert len(set(dmg.point.tolist())) == 80
    for s in two:
        i, j = dmg.node_id(f"{s}:0"), dmg.node_id(f"{s}:1")
        assert dmg.point[i] == dmg.point[j]
        assert np.array_equal(dmg.positions[i], dmg.positions[j])


def test_nodes_edges_meta(dmg):
    assert dmg.labels == sorted(dmg.labels, key=lambda s: tuple(map(int, s.split(":"))))
    assert np.all(dmg.widths == 0.0)
    assert np.allclose(np.linalg.norm(dmg.normals, axis=1), 1.0, atol=1e-12)
    assert np.all(dmg.normals @ np.array([0.0, 0.0, -1.0]) > 0.9999)
    # positions copied as given, at the plate mid-plane
    raw = {f"{r[0]}:{r[1]}": [float(v) for v in r[2:]] for r in _raw("node_position")}
    assert np.array_equal(dmg.positions, np.array([raw[lab] for lab in dmg.labels]))
    assert np.allclose(dmg.positions[:, 2], 0.0025, atol=1e-5)
    assert np.array_equal(dmg.grasp_points, dmg.positions)
    # edges: u < v, unique, length = cost = Euclidean distance, angle unknown
    assert np.all(dmg.edges[:, 0] < dmg.edges[:, 1])
    assert len({tuple(e) for e in dmg.edges.tolist()}) == dmg.n_edges
    d = np.linalg.norm(dmg.positions[dmg.edges[:, 0]] - dmg.positions[dmg.edges[:, 1]], axis=1)
    assert np.array_equal(dmg.lengths, d)
    assert np.array_equal(dmg.base_costs, dmg.lengths)
    assert np.all(np.isnan(dmg.edge_angles))
    assert dmg.meta["tray"]["format"] == "authors-13-20"
    assert dmg.meta["tray"]["source"] == str(REF)
    assert dmg.meta["build"]["imported"] is True
    assert dmg.meta["resolution"]["angle_step_rad"] == pytest.approx(STEP, abs=1e-15)
    assert 0.019 < dmg.meta["resolution"]["step_m"] < 0.026


# ---------------------------------------------------------------------- angle conversion
def test_left_edge_nodes_point_to_minus_x(dmg):
    left = [i for i in range(dmg.n_nodes) if dmg.positions[i, 0] < -0.12 and abs(dmg.positions[i, 1]) < 0.06]
    assert len(left) >= 5
    for i in left:
        assert float(arc_middle(dmg.arc_start[i], dmg.arc_end[i])) == pytest.approx(math.pi, abs=1e-5)
        x = approach_direction(dmg.normals[i], arc_middle(dmg.arc_start[i], dmg.arc_end[i]))
        assert x @ np.array([-1.0, 0.0, 0.0]) > 1 - 1e-6  # the normal is tilted by ~7e-4 rad
    # their 300..60 degrees (finger along -x +- 60) is our [120, 240] degrees about n = -z
    i = dmg.node_id("57:0")
    assert math.degrees(dmg.arc_start[i]) == pytest.approx(120.0, abs=1e-4)
    assert math.degrees(dmg.arc_end[i]) == pytest.approx(240.0, abs=1e-4)


def test_every_authors_angle_is_on_the_arc(dmg):
    """Each of their angles t maps onto the node's arc, with our x axis along (-cos t, sin t, 0)."""
    for row in _raw("node_angle"):
        i = dmg.node_id(f"{row[0]}:{row[1]}")
        ts = sorted({int(t) for t in row[2:]})
        # n ~ -z: CCW about -z from tray +x, so theta = t - 180 degrees
        theta = np.radians((np.array(ts) - 180.0) % 360.0)
        assert np.all(arc_contains(dmg.arc_start[i], dmg.arc_end[i], theta, tol=1e-5)), row
        assert float(arc_length(dmg.arc_start[i], dmg.arc_end[i])) == pytest.approx((len(ts) - 1) * STEP, abs=1e-5)
        t = np.radians(ts)
        theirs = np.stack([-np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
        ours = approach_direction(np.broadcast_to(dmg.normals[i], theirs.shape), theta)
        assert np.all(np.sum(ours * theirs, axis=1) > 1 - 1e-6)


def test_every_edge_joins_intersecting_arcs(dmg):
    """A DMG edge needs a common angle: after conversion the arcs of every edge still meet."""
    for u, v in dmg.edges:
        common = arc_intersection((dmg.arc_start[u], dmg.arc_end[u]), (dmg.arc_start[v], dmg.arc_end[v]), tol=1e-5)
        assert common, (dmg.labels[u], dmg.labels[v])


def test_upward_normal_reverses_the_sense(tmp_path, dmg):
    """With n = +z the same finger directions read theta = 180 - t: the arc must still hold them all."""
    d = _copy(tmp_path)
    (d / f"component_normal_{NAME}.txt").write_text("0 0 0 1\n")
    up = load_authors_dmg(d)
    assert np.allclose(up.normals, [0.0, 0.0, 1.0])
    for row in _raw("node_angle"):
        i = up.node_id(f"{row[0]}:{row[1]}")
        theta = np.radians((180.0 - np.array([int(t) for t in row[2:]])) % 360.0)
        assert np.all(arc_contains(up.arc_start[i], up.arc_end[i], theta, tol=1e-9)), row
    assert np.allclose(up.arc_lengths, dmg.arc_lengths, atol=1e-5)
    # the gripper x axis at the arc middle is the same physical direction for either normal
    a = approach_direction(up.normals, arc_middle(up.arc_start, up.arc_end))
    b = approach_direction(dmg.normals, arc_middle(dmg.arc_start, dmg.arc_end))
    assert np.all(np.sum(a[:, :2] * b[:, :2], axis=1) > 1 - 1e-6)


def _exit_distance(p, d):
    """Distance along the unit 2D direction d from p (inside the plate) to the plate's rim."""
    ts = []
    for k, (lo, hi) in enumerate(((XMIN, XMAX), (YMIN, YMAX))):
        if d[k] > 1e-12:
            ts.append((hi - p[k]) / d[k])
        elif d[k] < -1e-12:
            ts.append((lo - p[k]) / d[k])
    return min(ts)


def test_arcs_point_out_over_the_nearest_edges(dmg):
    """The arc middle points out over an edge within finger reach, or over the corner of two such edges.

    Tolerance: one angle step (20 degrees) plus 1 degree; at corners the 20-degree samples cannot
    centre the arc on the bisector exactly.
    """
    outward = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "bottom": (0.0, -1.0), "top": (0.0, 1.0)}
    corners = [("left", "bottom"), ("left", "top"), ("right", "bottom"), ("right", "top")]
    tol = math.radians(21.0)
    worst = 0.0
    for i in range(dmg.n_nodes):
        x, y = dmg.positions[i, :2]
        dist = {"left": x - XMIN, "right": XMAX - x, "bottom": y - YMIN, "top": YMAX - y}
        assert min(dist.values()) > 0  # inside the plate
        assert min(dist.values()) <= 0.034 + 1e-3  # within the 34 mm band (finger 40 mm)
        near = [e for e, v in dist.items() if v <= FINGER]
        cands = [np.array(outward[e]) for e in near]
        cands += [(np.array(outward[a]) + outward[b]) / math.sqrt(2) for a, b in corners if a in near and b in near]
        mid = arc_middle(dmg.arc_start[i], dmg.arc_end[i])
        d3 = approach_direction(dmg.normals[i], mid)
        d = d3[:2] / np.linalg.norm(d3[:2])
        dev = min(math.acos(np.clip(d @ c, -1, 1)) for c in cands)
        worst = max(worst, dev)
        assert dev <= tol, (dmg.labels[i], math.degrees(dev))
        # and the palm side really is over the rim: the ray leaves the plate within finger reach
        assert _exit_distance((x, y), d) <= FINGER, dmg.labels[i]
    assert worst > 0  # corners are not exact


# ---------------------------------------------------------------------- round trip and path
def test_round_trip(dmg, tmp_path):
    again = DMG.from_dict(dmg.to_dict())
    assert again.equals(dmg) and dmg.equals(again)
    assert again.labels == dmg.labels
    assert np.all(np.isnan(again.edge_angles))
    assert again.meta["tray"] == dmg.meta["tray"]
    path = dmg.save(tmp_path / "ref.dmg.json")
    loaded = DMG.load(path)
    assert loaded.equals(dmg)
    assert loaded.meta["build"] == {"imported": True}


def _dijkstra_raw(src: str, dst: str) -> float:
    """Shortest path cost over the raw text files: own parsing, own heap Dijkstra."""
    pos = {f"{r[0]}:{r[1]}": np.array([float(v) for v in r[2:5]]) for r in _raw("node_position")}
    adj: dict[str, set[str]] = {k: set() for k in pos}
    for r in _raw("graph"):
        a = f"{r[0]}:{r[1]}"
        for j in range(2, len(r), 2):
            b = f"{r[j]}:{r[j + 1]}"
            adj[a].add(b)
            adj[b].add(a)
    best = {src: 0.0}
    heap = [(0.0, src)]
    done = set()
    while heap:
        c, a = heapq.heappop(heap)
        if a in done:
            continue
        if a == dst:
            return c
        done.add(a)
        for b in adj[a]:
            nc = c + math.sqrt(float(np.sum((pos[a] - pos[b]) ** 2)))
            if nc < best.get(b, math.inf):
                best[b] = nc
                heapq.heappush(heap, (nc, b))
    return math.inf


def test_shortest_path_matches_independent_dijkstra(dmg):
    s, t = dmg.node_id("1:0"), dmg.node_id("795:0")
    path, cost = PathSearch(dmg).shortest_path(s, t)
    expected = _dijkstra_raw("1:0", "795:0")
    assert cost == pytest.approx(expected, abs=1e-12)
    assert cost == pytest.approx(0.4430341031128968, abs=1e-12)
    assert path[0] == s and path[-1] == t
    assert dmg.path_length(path) == pytest.approx(cost, abs=1e-12)
    # a straight line is a lower bound
    assert cost >= np.linalg.norm(dmg.positions[t] - dmg.positions[s])


# ---------------------------------------------------------------------- helpers
def test_angle_step_and_name():
    assert angle_step_degrees([[0, 20, 40], [300, 340]]) == 20
    assert angle_step_degrees([[0, 30], [45]]) == 15
    assert angle_step_degrees([[90], [90]]) == 360
    assert detect_name(REF) == NAME
    assert load_authors_dmg(REF, name=NAME).n_nodes == 84


# ---------------------------------------------------------------------- malformed input
def _missing_file(d: Path):
    (d / f"node_angle_{NAME}.txt").unlink()


def _bad_number(d: Path):
    _edit_line(d / f"node_position_{NAME}.txt", 3, lambda s: s.replace("-0.0779922", "-0.07x9922"))


def _edge_to_missing_node(d: Path):
    _edit_line(d / f"graph_{NAME}.txt", 1, lambda s: s.rstrip() + " 999 0")


def _odd_graph_fields(d: Path):
    _edit_line(d / f"graph_{NAME}.txt", 2, lambda s: s.rstrip() + " 7")


def _node_missing_in_component_file(d: Path):
    p = d / f"node_component_{NAME}.txt"
    p.write_text("".join(ln + "\n" for ln in p.read_text().splitlines() if not ln.startswith("9 0 ")))


def _two_runs(d: Path):
    _edit_line(d / f"node_angle_{NAME}.txt", 8, lambda s: "35 0 0 100")


def _unknown_component(d: Path):
    _edit_line(d / f"node_component_{NAME}.txt", 4, lambda s: "11 0 3")


def _graph_node_unknown(d: Path):
    with open(d / f"graph_{NAME}.txt", "a") as fh:
        fh.write("1234 0 1 0\n")


def _duplicate_node(d: Path):
    with open(d / f"node_position_{NAME}.txt", "a") as fh:
        fh.write("1 0 0 0 0\n")


def _no_graph(d: Path):
    (d / f"graph_{NAME}.txt").unlink()


def _self_loop(d: Path):
    _edit_line(d / f"graph_{NAME}.txt", 1, lambda s: s.rstrip() + " 1 0")


def _no_angles(d: Path):
    _edit_line(d / f"node_angle_{NAME}.txt", 5, lambda s: "15 0")


@pytest.mark.parametrize(
    "corrupt, match",
    [
        (_missing_file, rf"node_angle_{NAME}\.txt: missing"),
        (_bad_number, rf"node_position_{NAME}\.txt:3: field 3 .*'-0\.07x9922'"),
        (_edge_to_missing_node, rf"graph_{NAME}\.txt:1: neighbour 999:0 of node 1:0 is not in the node files"),
        (_odd_graph_fields, rf"graph_{NAME}\.txt:2: .*even number of fields"),
        (_node_missing_in_component_file, rf"node_component_{NAME}\.txt: no line for node 9:0"),
        (_two_runs, rf"node_angle_{NAME}\.txt:8: .*node 35:0 form 2 separate runs"),
        (_unknown_component, rf"node_component_{NAME}\.txt:4: component 3 of node 11:0 has no normal"),
        (_graph_node_unknown, rf"graph_{NAME}\.txt:85: node 1234:0 is not in the node files"),
        (_duplicate_node, rf"node_position_{NAME}\.txt:85: node 1:0 listed twice"),
        (_no_graph, r"no graph_<name>\.txt file"),
        (_self_loop, rf"graph_{NAME}\.txt:1: node 1:0 lists itself"),
        (_no_angles, rf"node_angle_{NAME}\.txt:5: .*at least one angle"),
    ],
)
def test_malformed_folder(tmp_path, corrupt, match):
    d = _copy(tmp_path)
    corrupt(d)
    with pytest.raises(DmgFormatError, match=match) as info:
        load_authors_dmg(d)
    assert "\n" not in str(info.value)
    assert info.value.exit_code == 2


def test_not_a_folder_and_several_names(tmp_path):
    with pytest.raises(DmgFormatError, match="not a folder"):
        load_authors_dmg(tmp_path / "nope")
    d = _copy(tmp_path)
    shutil.copy(d / f"graph_{NAME}.txt", d / "graph_other.txt")
    with pytest.raises(DmgFormatError, match="several DMGs"):
        load_authors_dmg(d)
    assert load_authors_dmg(d, name=NAME).n_nodes == 84
    with pytest.raises(DmgFormatError, match="node_angle_other.txt: missing"):
        load_authors_dmg(d, name="other")


class _Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def test_asymmetric_adjacency_warns_and_symmetrises(tmp_path):
    d = _copy(tmp_path)
    # line 1 is "1 0 5 0 19 0 35 0 35 1": drop 1:0 -> 5:0 (5:0 still lists 1:0)
    _edit_line(d / f"graph_{NAME}.txt", 1, lambda s: "1 0 19 0 35 0 35 1")
    log = logging.getLogger("dmgplan")
    h = _Collect()
    log.addHandler(h)
    try:
        got = load_authors_dmg(d)
    finally:
        log.removeHandler(h)
    assert any("not symmetric" in m and "1 pair" in m for m in h.messages), h.messages
    assert got.n_edges == 214
    got.edge_index(got.node_id("1:0"), got.node_id("5:0"))  # present


# ---------------------------------------------------------------------- CLI
def test_cli_import_to_file(tmp_path, dmg):
    out = tmp_path / "ref.dmg.json"
    r = CliRunner().invoke(app, ["import-dmg", str(REF), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "84 nodes" in lines[0] and "214 edges" in lines[0] and "1 component" in lines[0]
    assert DMG.load(out).equals(dmg)


def test_cli_import_to_stdout_quiet(dmg):
    r = CliRunner().invoke(app, ["import-dmg", str(REF), "--quiet"])
    assert r.exit_code == 0, r.output
    assert r.stderr == ""
    assert DMG.from_dict(json.loads(r.stdout)).equals(dmg)


def test_cli_bad_folder(tmp_path):
    d = _copy(tmp_path)
    _edge_to_missing_node(d)
    r = CliRunner().invoke(app, ["import-dmg", str(d)])
    assert r.exit_code == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: ") and "999:0" in lines[0]


def test_cli_subprocess(tmp_path, dmg):
    out = tmp_path / "ref.dmg.json"
    p = subprocess.run([DMGPLAN, "import-dmg", str(REF), "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "84 nodes" in p.stderr
    assert DMG.load(out).equals(dmg)

    bad = _copy(tmp_path)
    (bad / f"node_position_{NAME}.txt").unlink()
    p = subprocess.run([DMGPLAN, "import-dmg", str(bad), "--out", str(tmp_path / "x.json")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1
    assert p.stderr.startswith("dmgplan: error: ") and "Traceback" not in p.stderr
    assert not (tmp_path / "x.json").exists()
