"""Property-based tests (hypothesis): the wrench model, arc arithmetic, JSON round trips, the planner.

Each property is stated against an independent model: the wrench model against the geometry of the
grasp line (distances, the lever rule), arcs against a densely sampled circle and against rotations
of the whole configuration (tests/geometry/test_arcs.py checks grid arcs against a brute-force set model;
here the arcs have arbitrary float end points), DMG JSON against a second round trip, and the
planner against the DMG's edges and the discrete optimum of Problem 1. Runs are derandomized.
"""

from __future__ import annotations

import copy
import json
import math
import os
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmgplan.core.jsonio import dumps
from dmgplan.dmg.graph import DMG
from dmgplan.geometry.arcs import (
    TWO_PI,
    arc_contains,
    arc_intersection,
    arc_length,
    arc_middle,
    arc_union,
    arcs_to_mask,
    runs_on_circle,
    wrap,
)
from dmgplan.mechanics.wrench import com_offset, grasp_wrenches, gravity_force, stick_projections

FAST = settings(max_examples=150, deadline=None, derandomize=True)

coord = st.floats(-0.5, 0.5, allow_nan=False, allow_infinity=False)
point2 = st.tuples(coord, coord)
mass = st.floats(0.01, 5.0)


def _distinct(p1, p2, min_gap=0.02):
    return math.dist(p1, p2) >= min_gap


# ---------------------------------------------------------------------------------------- wrench model
@FAST
@given(point2, point2, st.tuples(coord, coord, coord), st.tuples(coord, coord, coord).filter(lambda f: np.linalg.norm(f) > 1e-3),
       st.floats(-0.05, 0.05))
def test_forces_sum_to_f_com_and_projections_to_one(p1, p2, pc, f, z):
    if not _distinct(p1, p2):
        return
    a, b = np.array([*p1, z]), np.array([*p2, -z])
    w = grasp_wrenches(a, b, np.array(pc), np.array(f))
    np.testing.assert_allclose(w.f1 + w.f2, f, atol=1e-9 * (1 + np.abs(f).max()) * (1 + abs(w.r1p)))
    assert w.r1p + w.r2p == pytest.approx(1.0, abs=1e-9)
    # both arms carry the same torque (rigid grasps), and tau_e is that torque
    np.testing.assert_allclose(w.tau_e, w.tau)


@FAST
@given(point2, point2, point2, mass)
def test_torque_is_weight_times_distance_to_the_grasp_line(p1, p2, pc, m):
    """Grasps and COM in the tray plane, gravity along -z: |tau| = m g dist(COM, grasp line), so the
    torque is zero exactly when the COM lies on the line."""
    if not _distinct(p1, p2):
        return
    a, b, c = (np.array([*p, 0.0]) for p in (p1, p2, pc))
    f = gravity_force(m)
    w = grasp_wrenches(a, b, c, f)
    d = b - a
    dist = abs(d[0] * (c - a)[1] - d[1] * (c - a)[0]) / np.linalg.norm(d)
    assert w.torque == pytest.approx(np.linalg.norm(f) * dist, abs=1e-9)
    np.testing.assert_allclose(np.linalg.norm(com_offset(a, b, c)), dist, atol=1e-12)


@FAST
@given(point2, point2, st.floats(-3.0, 3.0), st.floats(-0.2, 0.2), mass)
def test_com_on_the_line_gives_no_torque_off_it_some(p1, p2, t, off, m):
    if not _distinct(p1, p2):
        return
    a, b = np.array([*p1, 0.0]), np.array([*p2, 0.0])
    d = b - a
    normal = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d)
    on = a + t * d
    w_on = grasp_wrenches(a, b, on, gravity_force(m))
    assert w_on.torque == pytest.approx(0.0, abs=1e-9)
    if abs(off) > 1e-4:
        w_off = grasp_wrenches(a, b, on + off * normal, gravity_force(m))
        assert w_off.torque > 0.5 * m * 9.80665 * abs(off)


@FAST
@given(point2, point2, st.floats(-3.0, 4.0), st.floats(-0.1, 0.1), mass)
def test_lever_effect_outside_the_segment(p1, p2, t, off, m):
    """Inside the segment each arm carries a share in [0, 1] of the weight; outside it one share is
    negative and the other exceeds 1: that arm carries more than the whole weight."""
    if not _distinct(p1, p2):
        return
    a, b = np.array([*p1, 0.0]), np.array([*p2, 0.0])
    d = b - a
    normal = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d)
    c = a + t * d + off * normal  # the offset does not change the projection
    r1p, r2p = stick_projections(a, b, c)
    assert r1p == pytest.approx(t, abs=1e-9)
    f = gravity_force(m)
    w = grasp_wrenches(a, b, c, f)
    weight = np.linalg.norm(f)
    if 1e-6 < t < 1 - 1e-6:
        assert 0 <= 1 - r1p <= 1 and 0 <= 1 - r2p <= 1
        assert w.force1 <= weight + 1e-9 and w.force2 <= weight + 1e-9
    elif t < -1e-6 or t > 1 + 1e-6:
        shares = sorted([1 - r1p, 1 - r2p])
        assert shares[0] < 0 and shares[1] > 1
        assert max(w.force1, w.force2) > weight
        # force imbalance f_e = f2 - f1 = (r1' - r2') f_com, larger than the weight
        assert w.force_error > weight


# ---------------------------------------------------------------------------------------- arcs
angle = st.floats(0.0, TWO_PI, allow_nan=False, exclude_max=True)


def _not_ambiguous(a) -> bool:
    """Equal ends are a point; ends closer than 1e-6 rad but not equal are either a point or the whole
    circle depending on round-off (below float resolution at 2 pi), so they are left out."""
    gap = abs(math.remainder(a[1] - a[0], TWO_PI))
    return a[0] == a[1] or gap > 1e-6


arc = st.tuples(angle, angle).filter(_not_ambiguous)
N_SAMPLES = 7200
THETA = TWO_PI * (np.arange(N_SAMPLES) + 0.5) / N_SAMPLES  # never exactly on an end point of a grid
MARGIN = 1e-6


def _on(a, theta):
    """Sampled-circle model of an arc: theta is on [s, e] when its ccw offset from s is <= the length."""
    return np.mod(theta - a[0], TWO_PI) <= np.mod(a[1] - a[0], TWO_PI)


def _near_end(theta, arcs):
    """Samples within MARGIN of an end point of any arc (where float round-off may decide)."""
    near = np.zeros(theta.shape, bool)
    for s, e in arcs:
        for v in (s, e):
            near |= np.abs(np.mod(theta - v + np.pi, TWO_PI) - np.pi) < MARGIN
    return near


def _covered(pieces, theta):
    if pieces == [(0.0, TWO_PI)]:
        return np.ones(theta.shape, bool)
    out = np.zeros(theta.shape, bool)
    for p in pieces:
        out |= _on(p, theta)
    return out


@FAST
@given(arc, arc)
def test_intersection_matches_the_sampled_circle(a, b):
    pieces = arc_intersection(a, b)
    want = _on(a, THETA) & _on(b, THETA)
    got = _covered(pieces, THETA)
    ok = ~_near_end(THETA, [a, b])
    assert np.array_equal(got[ok], want[ok])
    # every piece lies in both arcs (its middle and its ends)
    for p in pieces:
        for th in (p[0], p[1], arc_middle(*p)):
            assert arc_contains(*a, th, tol=1e-9) and arc_contains(*b, th, tol=1e-9)
        assert arc_length(*p) <= min(arc_length(*a), arc_length(*b)) + 1e-9


@FAST
@given(st.lists(arc, min_size=1, max_size=5))
def test_union_matches_the_sampled_circle_and_is_idempotent(arcs):
    out = arc_union(arcs)
    want = np.zeros(THETA.shape, bool)
    for a in arcs:
        want |= _on(a, THETA)
    got = _covered(out, THETA)
    ok = ~_near_end(THETA, arcs)
    assert np.array_equal(got[ok], want[ok])
    # a union of the union (or of the union with its inputs) is the union
    again = arc_union(out) if out != [(0.0, TWO_PI)] else out
    assert _covered(again, THETA)[ok].tolist() == got[ok].tolist()
    assert np.array_equal(_covered(arc_union(out + list(arcs)), THETA)[ok], got[ok])
    if out != [(0.0, TWO_PI)]:
        total = sum(float(arc_length(*p)) for p in out)
        assert total <= sum(float(arc_length(*a)) for a in arcs) + 1e-9


@FAST
@given(arc, arc, angle)
def test_intersection_commutes_with_rotation(a, b, phi):
    """Rotating both arcs by phi rotates their intersection: wrap-around is not special."""
    rot = [(float(wrap(s + phi)), float(wrap(e + phi))) for s, e in (a, b)]
    base = arc_intersection(a, b)
    turned = arc_intersection(*rot)
    theta = THETA
    ok = ~_near_end(theta, rot)
    want = _covered([(float(wrap(s + phi)), float(wrap(e + phi))) for s, e in base], theta)
    assert np.array_equal(_covered(turned, theta)[ok], want[ok])
    # and it commutes
    assert np.array_equal(_covered(arc_intersection(b, a), THETA)[~_near_end(THETA, [a, b])],
                          _covered(base, THETA)[~_near_end(THETA, [a, b])])


@FAST
@given(arc)
def test_arc_algebra_identities(a):
    s, e = a
    assert abs(math.remainder(float(wrap(s + arc_length(s, e))) - e, TWO_PI)) < 1e-9  # s + length = e
    assert arc_contains(s, e, s) and arc_contains(s, e, e) and arc_contains(s, e, arc_middle(s, e))
    assert arc_length(s, arc_middle(s, e)) == pytest.approx(arc_length(s, e) / 2, abs=1e-9)
    # an arc intersected with itself is itself
    same = arc_intersection(a, a)
    assert len(same) == 1 and np.array_equal(_covered(same, THETA)[~_near_end(THETA, [a])],
                                             _on(a, THETA)[~_near_end(THETA, [a])])


@FAST
@given(st.integers(1, 72).flatmap(lambda k: st.lists(st.booleans(), min_size=k, max_size=k)))
def test_mask_runs_arcs_mask_round_trip(mask):
    """Sampled feasibility mask -> cyclic runs -> arcs in radians -> mask again, exactly."""
    k = len(mask)
    runs = runs_on_circle(mask)
    if not runs:
        assert not any(mask)
        return
    starts = np.array([TWO_PI * f / k for f, _ in runs])
    ends = np.array([TWO_PI * last / k for _, last in runs])
    back = arcs_to_mask(starts, ends, k).any(axis=0)
    assert back.tolist() == list(mask)
    # the runs are disjoint and cover the mask
    assert sum((last - f) % k + 1 for f, last in runs) == sum(mask)


# ---------------------------------------------------------------------------------------- JSON round trips
def _unit(v):
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    return v / n if n > 1e-3 else np.array([0.0, 0.0, 1.0])


@st.composite
def dmgs(draw):
    n = draw(st.integers(0, 8))
    fl = st.floats(-0.3, 0.3, allow_nan=False)
    pos = np.array([[draw(fl), draw(fl), draw(st.floats(0, 0.01))] for _ in range(n)]).reshape(n, 3)
    nrm = np.array([_unit([draw(fl), draw(fl), draw(fl)]) for _ in range(n)]).reshape(n, 3)
    arcs = np.array([[draw(angle), draw(angle)] for _ in range(n)]).reshape(n, 2)
    comp = np.array([draw(st.integers(0, 2)) for _ in range(n)], dtype=int)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=12)) if pairs else []
    edges = np.array(sorted(chosen), dtype=int).reshape(-1, 2)
    lengths = np.array([np.linalg.norm(pos[u] - pos[v]) for u, v in edges])
    costs = np.array([draw(st.sampled_from([1.0, 1.0, 1000.0, math.inf])) for _ in edges]) * lengths
    costs[np.isnan(costs)] = 0.0
    angles = np.array([draw(st.one_of(st.just(math.nan), angle)) for _ in edges])
    labels = [f"{i}:0" for i in range(n)] if n and draw(st.booleans()) else None  # [] reads back as None
    widths = np.array([draw(st.floats(0, 0.01)) for _ in range(n)])
    meta = {"tray": {"name": "prop", "units": "mm"}, "resolution": {"step_m": 0.01}, "gripper": {},
            "build": {"time_s": draw(st.floats(0, 10))}}
    return DMG(pos, nrm, widths, arcs[:, 0], arcs[:, 1], comp, np.arange(n), edges, lengths, angles, costs,
               labels, meta)


@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(dmgs())
def test_dmg_json_round_trip(d):
    doc = d.to_dict()
    back = DMG.from_dict(json.loads(dumps(doc, indent=1)))
    assert back.equals(d, tol=1e-9)
    assert np.array_equal(np.isinf(back.base_costs), np.isinf(d.base_costs))
    # writing what was read gives the same nodes and edges, byte for byte; the derived component
    # normals (means of the rounded node normals) may move in the last digit once, then stay
    again = back.to_dict()
    for key in ("nodes", "edges", "tray", "resolution", "build"):
        assert dumps(again[key]) == dumps(doc[key])
    text = dumps(again, indent=1)
    assert dumps(DMG.from_dict(json.loads(text)).to_dict(), indent=1) == text
    # and the dict itself round-trips without JSON
    assert DMG.from_dict(copy.deepcopy(doc)).equals(d, tol=0.0)


json_value = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=False, allow_infinity=False),
              st.text(max_size=5)),
    lambda kids: st.one_of(st.lists(kids, max_size=4), st.dictionaries(st.text(max_size=4), kids, max_size=4)),
    max_leaves=20,
)


def _shuffled(obj, rng):
    """The same document with every dict's insertion order permuted and numbers as numpy scalars."""
    if isinstance(obj, dict):
        items = list(obj.items())
        rng.shuffle(items)
        return {k: _shuffled(v, rng) for k, v in items}
    if isinstance(obj, list):
        return [_shuffled(v, rng) for v in obj]
    if isinstance(obj, float):
        return np.float64(obj)
    if isinstance(obj, int) and not isinstance(obj, bool):
        return np.int64(obj)
    return obj


@FAST
@given(json_value, st.integers(0, 2**31 - 1))
def test_dumps_is_deterministic_and_a_fixed_point(doc, seed):
    text = dumps(doc, indent=1)
    assert dumps(_shuffled(doc, np.random.default_rng(seed)), indent=1) == text
    assert dumps(json.loads(text), indent=1) == text
    assert dumps(doc) == dumps(json.loads(dumps(doc)))


@FAST
@given(st.floats(0, 1e4), st.floats(-1e3, 1e3))
def test_deterministic_mode_zeroes_timings_only(t, other):
    doc = {"time_s": t, "build": {"time_s": t, "nodes": 3}, "compute_time_s": t, "solvers": [{"time_s": t, "J": other}],
           "duration_s": other, "times": [t], "time_step": other}
    with mock.patch.dict(os.environ, {"DMGPLAN_DETERMINISTIC": "1"}):
        out = json.loads(dumps(doc))
    plain = json.loads(dumps(doc))
    assert out["time_s"] == out["build"]["time_s"] == out["compute_time_s"] == out["solvers"][0]["time_s"] == 0.0
    for key in ("duration_s", "times", "time_step"):
        assert out[key] == plain[key]
    assert out["build"]["nodes"] == 3 and out["solvers"][0]["J"] == plain["solvers"][0]["J"]
    assert plain["time_s"] == json.loads(dumps(t))


# ---------------------------------------------------------------------------------------- planner invariants
@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner

    with mock.patch.dict(os.environ, {"DMGPLAN_CACHE": str(tmp_path_factory.mktemp("prop-cache"))}):
        t = Tray.load("paper_tray")
        dmg, _ = load_or_build(t, 0.02, math.radians(20))
    return Planner(t, dmg)


def _brute_force_J(gp1, gp2, pc, f, w) -> float:
    """Least WB eq. 10 cost over every pair (the test's own formulas: r1' = (pc - p1).p_r / |p_r|^2,
    torque term |r_a x f_hat|^2, penalty of WB eq. 11 or its continuous form)."""
    p1, p2 = gp1[:, None, :], gp2[None, :, :]
    pr = p2 - p1
    nn = np.sum(pr * pr, axis=-1)
    r1 = np.sum((pc - p1) * pr, axis=-1) / nn
    ra = (pc - p1) - r1[..., None] * pr
    u = f / np.linalg.norm(f)
    tq = np.sum(np.cross(ra, u) ** 2, axis=-1)
    n = np.sqrt(nn)
    if w.penalty == "paper":
        c = np.where(n > w.d_min, 0.0, np.sum((pr - w.d_min) ** 2, axis=-1))
    else:
        c = np.where(n < w.d_min, (w.d_min - n) ** 2, 0.0)
    J = w.alpha * (2 * r1 - 1) ** 2 + w.beta * tq + w.gamma * c
    return float(np.min(np.where(nn > 0, J, np.inf)))



@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(-0.12, 0.15), st.floats(-0.09, 0.09), st.floats(0.0, 0.4), st.sampled_from(["torque", "force", "both"]))
def test_plan_paths_are_walks_and_cost_is_the_brute_force_optimum(planner, x, y, m, mode):
    from dmgplan.balance.weights import BalanceWeights
    from dmgplan.planning.planner import Planner, PlanOptions

    planner = Planner(planner.tray, planner.dmg, options=PlanOptions(mode=mode))
    w = BalanceWeights.preset(mode)
    plan = planner.plan((x, y), m)
    d = planner.dmg
    starts = {int(g): s["node"] for g, s in plan["start"].items()}
    targets = {int(g): s["node"] for g, s in plan["targets"].items()}
    assert sorted(p["gripper"] for p in plan["paths"]) == [1, 2]
    assert [p["gripper"] for p in plan["paths"]] == plan["order"]
    for p in plan["paths"]:
        nodes = p["nodes"]
        assert nodes[0] == starts[p["gripper"]] and nodes[-1] == targets[p["gripper"]]
        for u, v in zip(nodes[:-1], nodes[1:]):
            d.edge_index(u, v)  # KeyError if (u, v) is not an edge
        assert p["length_m"] == pytest.approx(d.path_length(nodes), abs=1e-9)
        assert np.allclose(p["positions"], d.positions[nodes])
    # against a brute force over every pair of candidates, found here: grasp points in the plan's
    # (rectangular) regions and in the start nodes' components
    gp = d.grasp_points
    cand = {}
    for g in (1, 2):
        poly = np.asarray(plan["regions"][str(g)]["polygon"])
        inside = ((gp[:, 0] >= poly[:, 0].min() - 1e-12) & (gp[:, 0] <= poly[:, 0].max() + 1e-12)
                  & (gp[:, 1] >= poly[:, 1].min() - 1e-12) & (gp[:, 1] <= poly[:, 1].max() + 1e-12))
        cand[g] = gp[inside & (d.component == d.component[starts[g]])]
    jb = _brute_force_J(cand[1], cand[2], np.asarray(plan["com"]), np.asarray(plan["f_com_N"]), w)
    assert plan["solver"]["result"]["J"] == pytest.approx(jb, rel=1e-9, abs=1e-12)  # the discrete optimum
    # the tie-break stays within its slacks of the optimum pair's errors
    tie = plan["solver"]["tie_break"]
    assert plan["balance"]["after"]["J"] >= jb - 1e-12
    assert plan["balance"]["after"]["torque_error_Nm"] <= tie["optimum_torque_error_Nm"] + tie["slack"]["torque_Nm"] + 1e-12
    assert plan["balance"]["after"]["force_error_N"] <= tie["optimum_force_error_N"] + tie["slack"]["force_N"] + 1e-12
    t = [s["t"] for s in plan["trajectory"]["samples"]]
    assert all(b >= a for a, b in zip(t[:-1], t[1:]))
