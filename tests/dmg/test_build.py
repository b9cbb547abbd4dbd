"""DMG of the paper tray (dmgplan.dmg.build) against the authors' DMG and an independent analytic model.

The analytic model (used for the feasibility, corner and edge checks) is this file's own: the
plate is the box x in [-0.136, 0.164], y in [-0.1, 0.1], z in [0, 0.005] (dmg_tray.stl in metres);
a grasp on the top face at (x, y, 0.005) with angle theta puts the YuMi boxes (numbers copied by
hand from trays/grippers/yumi.yaml and checked against the loaded model) at rotated 2-D rectangles
with fixed z intervals, because the gripper's z axis is the plate normal +z. A box hits the plate
when its z interval overlaps [0, 0.005] and its 2-D rectangle overlaps the plate's rectangle
(separating-axis test on the 4 edge normals). Fingers lie above / below the plate by the 0.1 mm
clearance, so on a flat plate only the palm and the body decide.
Nothing here calls FCL, the probe points, or dmgplan's own frames.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree
from support import AUTHORS_DMG, TRAYS

from dmgplan.dmg.build import build_dmg
from dmgplan.errors import EmptyDmgError, InputError
from dmgplan.geometry.arcs import arc_contains, arc_middle, arcs_to_mask
from dmgplan.model.tray import Tray

REF = AUTHORS_DMG
X0, X1, Y0, Y1, Z0, Z1 = -0.136, 0.164, -0.100, 0.100, 0.0, 0.005
CLEAR = 1e-4
WIDTH = 0.005
REACH = 0.035  # palm near face: 0.050 - 0.030 / 2
# (cx, cy, cz, sx, sy, sz) of each box in the gripper frame for the 5 mm pinch, worked out by hand
# from yumi.yaml: finger1 pad at z = clearance, finger2 pad at z = -(width + clearance), palm and
# body centred on the mid-plane z = -width / 2
BOXES = [
    (0.015, 0.0, 0.004 + CLEAR, 0.040, 0.020, 0.008),
    (0.015, 0.0, -(WIDTH + CLEAR) - 0.004, 0.040, 0.020, 0.008),
    (0.050, 0.0, -WIDTH / 2, 0.030, 0.060, 0.070),
    (0.095, 0.0, -WIDTH / 2, 0.060, 0.050, 0.050),
]
TOUCH_TOL = 1e-6  # (m) poses whose analytic margin is below this count as "exactly touching"


# ---------------------------------------------------------------------- analytic model
def analytic_gap(xy, theta):
    """Signed clearance (m) between the gripper and the plate for grasps on the top face.

    Returns, per pose, the smallest over the boxes of the box's separation from the plate:
    positive = free (the largest separating gap over the 2-D SAT axes and the z axis), negative =
    overlap. Vectorised over poses (xy (N, 2), theta (N,)).
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    th = np.broadcast_to(np.asarray(theta, float), (len(xy),))
    u = np.stack([np.cos(th), np.sin(th)], axis=-1)  # gripper x in the plane
    v = np.stack([-np.sin(th), np.cos(th)], axis=-1)  # gripper y = z x x
    pc = np.array([(X0 + X1) / 2, (Y0 + Y1) / 2])
    ph = np.array([(X1 - X0) / 2, (Y1 - Y0) / 2])
    out = np.full(len(xy), np.inf)
    for cx, cy, cz, sx, sy, sz in BOXES:
        d = xy + cx * u + cy * v - pc
        gaps = []
        for n in (np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]), u, v):
            n = np.broadcast_to(n, d.shape)
            r_plate = np.abs(n[:, 0]) * ph[0] + np.abs(n[:, 1]) * ph[1]
            r_box = sx / 2 * np.abs(np.sum(n * u, axis=1)) + sy / 2 * np.abs(np.sum(n * v, axis=1))
            gaps.append(np.abs(np.sum(d * n, axis=1)) - r_plate - r_box)
        zlo, zhi = Z1 + cz - sz / 2, Z1 + cz + sz / 2
        gz = max(zlo, Z0) - min(zhi, Z1)  # > 0: the z intervals are apart
        out = np.minimum(out, np.maximum(np.max(gaps, axis=0), gz))
    return out


def lattice(step):
    """The lattice of spacing ``step`` centred on the plate's top face (as documented)."""
    axes = []
    for lo, hi in ((X0, X1), (Y0, Y1)):
        n = int(math.floor((hi - lo) / step + 1e-9))
        axes.append(lo + (hi - lo - (n - 1) * step) / 2 + step * np.arange(n))
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)


def rim_distance(xy):
    xy = np.asarray(xy, float).reshape(-1, 2)
    return np.min(np.stack([xy[:, 0] - X0, X1 - xy[:, 0], xy[:, 1] - Y0, Y1 - xy[:, 1]], axis=1), axis=1)


def dmg_masks_on(dmg, grid, k):
    """Feasible sampled angles per grid point according to the DMG (no node there: none)."""
    idx = {(round(x * 1e6), round(y * 1e6)): i for i, (x, y) in enumerate(grid)}
    masks = np.zeros((len(grid), k), dtype=bool)
    node_mask = arcs_to_mask(dmg.arc_start, dmg.arc_end, k)
    rows = np.array([idx[(round(x * 1e6), round(y * 1e6))] for x, y in dmg.positions[:, :2]])
    np.logical_or.at(masks, rows, node_mask)
    return masks, rows


def cyclic_run_count(mask):
    m = np.asarray(mask, bool)
    if m.all():
        return 1
    return int(np.sum(m & ~np.roll(m, 1)))


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def dmg20(tray):
    return build_dmg(tray, 0.020, math.radians(20))


@pytest.fixture(scope="module")
def timed_dmg5(tray):
    t0 = time.perf_counter()
    d = build_dmg(tray, 0.005, math.radians(5))
    return d, time.perf_counter() - t0


@pytest.fixture(scope="module")
def dmg5(timed_dmg5):
    return timed_dmg5[0]


@pytest.fixture(scope="module")
def authors_xy():
    rows = np.loadtxt(REF / "node_position_tray_13_20.txt")
    return rows[:, 2:4]


def test_hand_boxes_match_the_bundled_gripper(tray):
    """The analytic model's boxes are the loaded YuMi model's (else the model is out of date)."""
    got = tray.config.gripper.boxes_at(WIDTH)
    assert len(got) == len(BOXES)
    for (_, c, s), (cx, cy, cz, sx, sy, sz) in zip(got, BOXES):
        assert np.allclose(c, [cx, cy, cz], atol=1e-12) and np.allclose(s, [sx, sy, sz], atol=1e-12)
    assert tray.config.gripper.reach() == pytest.approx(REACH)
    assert np.allclose(tray.mesh.bounds, [[X0, Y0, Z0], [X1, Y1, Z1]], atol=1e-12)


def test_analytic_model_by_hand():
    """Spot checks of the model itself, worked out on paper."""
    # 10 mm from the left edge, pointing out (theta = 180): palm from x = -0.161 to -0.191, clear
    # by 25 mm of the rim at -0.136 (the palm's near face is 35 mm out)
    assert analytic_gap([[X0 + 0.010, 0.0]], [math.pi])[0] == pytest.approx(CLEAR)  # fingers decide
    # pointing in (theta = 0): the palm straddles the plate; the least penetration is along z,
    # the plate's whole thickness
    assert analytic_gap([[X0 + 0.010, 0.0]], [0.0])[0] == pytest.approx(-0.005)
    # 36 mm from the edge, pointing out: the palm's near face is 1 mm over the plate
    assert analytic_gap([[X0 + 0.036, 0.0]], [math.pi])[0] == pytest.approx(-0.001)
    # 34 mm: 1 mm clear (the fingers' 0.1 mm clearance is smaller and decides)
    assert analytic_gap([[X0 + 0.034, 0.0]], [math.pi])[0] == pytest.approx(CLEAR)


# ---------------------------------------------------------------------- comparison with the authors
def test_node_count_spacing_band_vs_authors(dmg20, authors_xy, tray):
    n_ref = len(authors_xy)
    assert n_ref == 84
    # the node count follows from the test's own analytic model: one node per run of free angles
    # at each lattice point (66 here, against the authors' 84 supervoxel nodes)
    _, _, free, *_ = _compare_with_analytic(dmg20, 0.020, 20)
    assert dmg20.n_nodes == sum(cyclic_run_count(m) for m in free)
    assert dmg20.n_components() == 1  # as theirs
    # grasps on the top face (one face for the symmetric gripper), pinching 5 mm
    assert np.allclose(dmg20.normals, [0, 0, 1]) and np.allclose(dmg20.positions[:, 2], Z1)
    assert np.allclose(dmg20.widths, WIDTH)
    # spacing: every point's nearest neighbour is exactly 20 mm away; theirs is about 20 mm
    pts = np.unique(dmg20.positions[:, :2], axis=0)
    d, _ = cKDTree(pts).query(pts, 2)
    assert np.allclose(d[:, 1], 0.020, atol=1e-9)
    ref = np.unique(authors_xy, axis=0)
    dr, _ = cKDTree(ref).query(ref, 2)
    assert abs(np.median(dr[:, 1]) - 0.020) < 0.002
    # the band: every node within reach (35 mm) of the rim; theirs within 34 mm
    rd = rim_distance(dmg20.positions[:, :2])
    ref_max = rim_distance(ref).max()
    assert ref_max == pytest.approx(0.034, abs=5e-4)
    assert rd.max() <= tray.config.gripper.reach() + 1e-9
    assert rd.max() >= ref_max - 0.020  # within one lattice step of theirs
    # 4 points carry two arcs, as their 4 corner supervoxels
    _, counts = np.unique(dmg20.point, return_counts=True)
    assert np.sum(counts == 2) == 4 and counts.max() == 2


def test_band_at_5mm(dmg5, authors_xy):
    """At the default 5 mm the band reaches 32.5 mm (lattice at 2.5 + 5 i mm), within 2 mm of theirs."""
    rd = rim_distance(dmg5.positions[:, :2])
    assert rd.max() == pytest.approx(0.0325, abs=1e-9)
    assert rd.max() <= REACH
    assert abs(rd.max() - rim_distance(authors_xy).max()) < 0.002
    assert rd.min() == pytest.approx(0.0025, abs=1e-9)
    assert dmg5.n_components() == 1


@pytest.mark.parametrize("name", ["dmg20", "dmg10", "dmg5"])
def test_arcs_point_out_over_the_nearest_edges(name, request):
    """The arc middle's direction has a positive component along the outward normal of the nearest
    rim edge; at corners (second-nearest edge also within reach) of one of the two nearest."""
    dmg = request.getfixturevalue(name)
    xy = dmg.positions[:, :2]
    dist = np.stack([xy[:, 0] - X0, X1 - xy[:, 0], xy[:, 1] - Y0, Y1 - xy[:, 1]], axis=1)
    outward = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], float)
    mid = arc_middle(dmg.arc_start, dmg.arc_end)
    direction = np.stack([np.cos(mid), np.sin(mid)], axis=1)  # n = +z: theta from +x, ccw
    dots = direction @ outward.T
    order = np.argsort(dist, axis=1)
    r = np.arange(len(xy))
    nearest, second = dots[r, order[:, 0]], dots[r, order[:, 1]]
    corner = dist[r, order[:, 1]] <= REACH
    ok = (nearest > 0) | (corner & (second > 0))
    assert ok.all(), np.flatnonzero(~ok)
    # and it is not trivial: away from the corners most arc middles point straight out (within
    # 1 degree), all within 60 degrees
    flat = ~corner
    assert flat.sum() > 10
    assert np.all(nearest[flat] > 0.5)
    assert np.mean(nearest[flat] > math.cos(math.radians(1))) > 0.75


# ---------------------------------------------------------------------- independent feasibility
def _compare_with_analytic(dmg, step, deg):
    k = round(360 / deg)
    grid = lattice(step)
    masks, rows = dmg_masks_on(dmg, grid, k)
    th = 2 * np.pi * np.arange(k) / k
    gap = analytic_gap(np.repeat(grid, k, axis=0), np.tile(th, len(grid))).reshape(len(grid), k)
    touching = np.abs(gap) < TOUCH_TOL
    free = gap > 0
    disagree = (free != masks) & ~touching
    return grid, masks, free, gap, touching, disagree, rows


def test_analytic_feasibility_5mm(dmg5):
    """Every (point, angle) pair of the 5 mm / 5 degree lattice: the DMG and the analytic model agree.

    All 60 x 40 lattice points x 72 angles = 172,800 pairs (a superset of any random sample), the
    points that are not DMG nodes included (the DMG then claims no feasible angle). Pairs whose
    analytic margin is within 1 um of touching would be excluded; there are none (the smallest
    margin is 20 um).
    """
    grid, masks, free, gap, touching, disagree, rows = _compare_with_analytic(dmg5, 0.005, 5)
    assert grid.shape == (2400, 2) and masks.shape == (2400, 72)
    # DMG points all lie on the independent lattice
    assert np.allclose(grid[rows], dmg5.positions[:, :2], atol=1e-9)
    assert touching.sum() == 0 and np.abs(gap).min() > 1e-5
    assert disagree.sum() == 0, np.argwhere(disagree)[:10]
    # a discriminating comparison: thousands of feasible and infeasible pairs
    assert free.sum() == masks.sum() == 16108
    assert (~free).sum() > 100000


def test_analytic_feasibility_random_sample_5mm(dmg5):
    """A random sample (fixed seed) of points anywhere on the plate's lattice and sampled angles,
    decided by the analytic model and looked up in the DMG's arcs through arc_contains."""
    rng = np.random.default_rng(1234)
    grid = lattice(0.005)
    pick = rng.integers(0, len(grid), 5000)
    kk = rng.integers(0, 72, 5000)
    th = 2 * np.pi * kk / 72
    free = analytic_gap(grid[pick], th) > 0
    key = {}
    for i, (x, y) in enumerate(dmg5.positions[:, :2]):
        key.setdefault((round(x * 1e6), round(y * 1e6)), []).append(i)
    claimed = np.array([
        any(arc_contains(dmg5.arc_start[i], dmg5.arc_end[i], t, 1e-9) for i in key.get((round(x * 1e6), round(y * 1e6)), []))
        for (x, y), t in zip(grid[pick], th)
    ])
    assert free.sum() > 200
    assert np.array_equal(free, claimed)


def test_analytic_feasibility_and_corner_splits_20mm(dmg20):
    grid, masks, free, gap, touching, disagree, rows = _compare_with_analytic(dmg20, 0.020, 20)
    assert touching.sum() == 0 and disagree.sum() == 0
    # corner points: the analytic model says which points have two separate arcs of free angles
    runs = np.array([cyclic_run_count(m) for m in free])
    two = {(round(x * 1000), round(y * 1000)) for x, y in grid[runs == 2]}
    assert two == {(-106, -70), (-106, 70), (134, -70), (134, 70)}
    # the DMG has one node per run, so exactly these points carry 2 nodes
    nodes_per_point = np.bincount(rows, minlength=len(grid))
    assert np.array_equal(nodes_per_point, runs)
    # e.g. at (-106, -70), 30 mm from both edges: 180 deg (out over the left edge) and 260 deg
    # (out over the bottom one; 280 deg swings the palm's corner over the plate)
    i = np.flatnonzero((np.round(dmg20.positions[:, 0] * 1000) == -106) & (np.round(dmg20.positions[:, 1] * 1000) == -70))
    arcs = sorted((round(math.degrees(dmg20.arc_start[j])), round(math.degrees(dmg20.arc_end[j]))) for j in i)
    assert arcs == [(180, 180), (260, 260)]


def test_corner_splits_5mm(dmg5):
    grid, masks, free, *_ , rows = _compare_with_analytic(dmg5, 0.005, 5)
    runs = np.array([cyclic_run_count(m) for m in free])
    assert np.array_equal(np.bincount(rows, minlength=len(grid)), runs)
    assert runs.max() == 2 and np.sum(runs == 2) == len(dmg5.positions) - len(np.unique(dmg5.point))
    # split points lie near the corners only: within reach of two edges
    xy = grid[runs == 2]
    d = np.sort(np.stack([xy[:, 0] - X0, X1 - xy[:, 0], xy[:, 1] - Y0, Y1 - xy[:, 1]], axis=1), axis=1)
    assert len(xy) > 4 and np.all(d[:, 1] <= REACH)


# ---------------------------------------------------------------------- the tall tray and grippers
def _gripper_file(tmp_path, max_opening):
    src = TRAYS / "grippers" / "yumi.yaml"
    d = yaml.safe_load(src.read_text())
    d["name"] = f"narrow{round(max_opening * 1000)}"
    d["max_opening"] = max_opening
    p = tmp_path / f"{d['name']}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_tall_tray_needs_a_wider_opening(tmp_path):
    narrow = _gripper_file(tmp_path, 0.010)
    tall = Tray.load("paper_tray_tall", gripper=narrow)
    with pytest.raises(EmptyDmgError) as exc:
        build_dmg(tall, 0.02, math.radians(20))
    msg = str(exc.value)
    assert "\n" not in msg
    assert "10 mm" in msg and "15 mm thick" in msg and "max_opening" in msg
    # the same narrow gripper pinches the 5 mm plate (needs 5 + 2 x 0.1 mm)
    thin = Tray.load("paper_tray", gripper=narrow)
    assert build_dmg(thin, 0.02, math.radians(20)).n_nodes > 0
    # and the default YuMi (50 mm) pinches the tall tray, 15 mm wide grasps on its top face
    d = build_dmg(Tray.load("paper_tray_tall"), 0.02, math.radians(20))
    assert d.n_nodes > 0
    assert np.allclose(d.widths, 0.015) and np.allclose(d.positions[:, 2], 0.015)


def test_opening_just_under_the_pinch_is_empty(tmp_path):
    # 5.1 mm opens wider than the plate but not by twice the 0.1 mm clearance
    g = _gripper_file(tmp_path, 0.0051)
    with pytest.raises(EmptyDmgError):
        build_dmg(Tray.load("paper_tray", gripper=g), 0.02, math.radians(20))


def test_bad_resolution_is_input_error(tray):
    for kw in ({"step": 0.0}, {"step": -0.01}, {"step": float("nan")}, {"step": 1.0},
               {"angle_step": math.radians(7)}, {"angle_step": 0.0}, {"slide_step": 0.0}):
        args = {"step": 0.02, "angle_step": math.radians(20), **kw}
        with pytest.raises(InputError):
            build_dmg(tray, **args)


# ---------------------------------------------------------------------- edges
def _slides_free(a, b, theta, slide_step=0.0025):
    """Whether each straight slide a[i] -> b[i] at angle theta[i] is free in the analytic model,
    sampled at both ends and at most ``slide_step`` apart; vectorised over slides."""
    a, b, theta = np.asarray(a, float), np.asarray(b, float), np.asarray(theta, float)
    n = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / slide_step - 1e-9).astype(int) + 1, 2)
    sid = np.repeat(np.arange(len(a)), n)
    s = np.concatenate([np.linspace(0.0, 1.0, m) for m in n])
    gap = analytic_gap(a[sid] + s[:, None] * (b[sid] - a[sid]), theta[sid])
    free = np.ones(len(a), dtype=bool)
    np.logical_and.at(free, sid, gap > 0)
    return free


@pytest.mark.parametrize("name, step, deg", [("dmg20", 0.02, 20), ("dmg10", 0.01, 10)])
def test_edges(name, step, deg, request):
    dmg = request.getfixturevalue(name)
    k = round(360 / deg)
    e = dmg.edges
    assert len(e) > 100
    assert np.all(e[:, 0] < e[:, 1]) and len({tuple(x) for x in e.tolist()}) == len(e)
    p = dmg.positions
    d = np.linalg.norm(p[e[:, 1]] - p[e[:, 0]], axis=1)
    # neighbours only: 1 or sqrt(2) lattice steps
    assert np.all(d <= step * math.sqrt(2) + 1e-9) and np.all(d >= step - 1e-9)
    assert np.allclose(dmg.lengths, d, atol=1e-12) and np.array_equal(dmg.base_costs, dmg.lengths)
    assert np.array_equal(dmg.component[e[:, 0]], dmg.component[e[:, 1]])
    assert np.allclose(dmg.normals[e[:, 0]], dmg.normals[e[:, 1]])
    # the edge's angle is a sampled angle on both arcs
    ang = dmg.edge_angles
    assert np.allclose(np.round(ang / (2 * np.pi / k)) * (2 * np.pi / k), ang, atol=1e-12)
    assert np.all(arc_contains(dmg.arc_start[e[:, 0]], dmg.arc_end[e[:, 0]], ang))
    assert np.all(arc_contains(dmg.arc_start[e[:, 1]], dmg.arc_end[e[:, 1]], ang))
    # the slide at the edge's angle is free in the analytic model
    assert np.all(_slides_free(p[e[:, 0], :2], p[e[:, 1], :2], ang))
    # completeness: every neighbouring node pair whose slide is free at every common sampled
    # angle is an edge (and on this plate no pair has a common angle with a blocked slide)
    masks = arcs_to_mask(dmg.arc_start, dmg.arc_end, k)
    th = 2 * np.pi * np.arange(k) / k
    edges = {tuple(x) for x in e.tolist()}
    pairs = np.sort(cKDTree(p).query_pairs(step * math.sqrt(2) + 1e-9, output_type="ndarray"), axis=1)
    common = masks[pairs[:, 0]] & masks[pairs[:, 1]]
    has = common.any(axis=1)
    assert not any(tuple(x) in edges for x in pairs[~has].tolist())
    pi, ki = np.nonzero(common)
    free = _slides_free(p[pairs[pi, 0], :2], p[pairs[pi, 1], :2], th[ki])
    all_free = np.ones(len(pairs), dtype=bool)
    np.logical_and.at(all_free, pi, free)
    any_free = np.zeros(len(pairs), dtype=bool)
    np.logical_or.at(any_free, pi, free)
    for x in pairs[has & all_free].tolist():
        assert tuple(x) in edges, x
    for x in pairs[has & ~any_free].tolist():
        assert tuple(x) not in edges, x
    assert int(np.sum(has)) == len(edges)
    assert np.all(all_free[has])
    assert dmg.n_components() == 1


# ---------------------------------------------------------------------- determinism and time
def _strip_time(d):
    d = dict(d)
    d["build"] = {k: v for k, v in d["build"].items() if k != "time_s"}
    return d


def test_determinism(tray, dmg20):
    again = build_dmg(tray, 0.020, math.radians(20))
    assert again.equals(dmg20) and dmg20.equals(again)
    assert np.array_equal(again.point, dmg20.point)
    assert _strip_time(again.to_dict()) == _strip_time(dmg20.to_dict())
    assert again.identity() == dmg20.identity()


def test_meta(dmg20, tray):
    m = dmg20.meta
    assert m["resolution"]["step_m"] == 0.02
    assert m["resolution"]["angle_step_rad"] == pytest.approx(math.radians(20))
    assert m["resolution"]["angle_samples"] == 18
    assert m["tray"]["sha256"] == tray.mesh.sha256 and m["tray"]["units"] == "mm"
    assert [b["name"] for b in m["gripper"]["boxes"]] == ["finger1", "finger2", "palm", "body"]
    assert m["build"]["time_s"] > 0
    assert m["build"]["poses"] == m["build"]["points"] * 18


def test_default_resolution_builds(timed_dmg5):
    # the build time is measured in benchmarks/bench_build.py, not asserted here (wall clock under -n 2)
    dmg, _ = timed_dmg5
    assert dmg.meta["resolution"]["angle_samples"] == 72
    assert dmg.n_nodes > 1000  # 1244 nodes, 4444 edges


def test_the_analytic_comparison_is_sensitive(tmp_path):
    """A palm 4 mm wider than the model's (64 mm instead of 60) must show up as disagreements."""
    src = TRAYS / "grippers" / "yumi.yaml"
    d = yaml.safe_load(src.read_text())
    d["boxes"][2]["size"][1] = 0.064
    p = tmp_path / "wide_palm.yaml"
    p.write_text(yaml.safe_dump(d))
    dmg = build_dmg(Tray.load("paper_tray", gripper=p), 0.01, math.radians(10))
    *_, touching, disagree, _ = _compare_with_analytic(dmg, 0.01, 10)
    assert disagree.sum() > 10
