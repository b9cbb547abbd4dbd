"""Arcs on the circle (dmgplan.geometry.arcs), checked by hand and against a brute-force model.

The brute-force model: arcs with end points on a grid of K angles ``2 pi j / K`` are the sets of
half-grid points ``j / 2`` (j = 0 .. 2K - 1) met by walking counter-clockwise from the start to the
end, one half-step at a time. With integer end points, two closed arcs are equal as point sets
exactly when they meet the same half-grid points, so set algebra on these finite sets is an
independent oracle for intersection, union and masks. Hypothesis runs derandomized (fixed seed).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmgplan.geometry.arcs import (
    TWO_PI,
    arc_contains,
    arc_intersection,
    arc_length,
    arc_middle,
    arc_union,
    arcs_to_mask,
    run_mask,
    runs_on_circle,
    wrap,
)

K = 24  # grid of the brute-force model: 15 degree units
D = TWO_PI / K


def _rad(j):
    return float(wrap(j * D))


def _walk(s: int, e: int) -> frozenset[int]:
    """Half-grid points (in half-units, 0 .. 2K-1) of the arc from grid index s to e, ccw."""
    out = {2 * s % (2 * K)}
    j = 2 * s
    while j % (2 * K) != (2 * e) % (2 * K):
        j += 1
        out.add(j % (2 * K))
    return frozenset(out)


def _grid_of(arc) -> frozenset[int]:
    """Half-grid points on an arc returned by dmgplan (float end points), via its own contains.

    Returned end points must lie on the half grid (to 1e-9 rad); the full circle sentinel
    ``(0, 2 pi)`` of arc_union means every point.
    """
    s, e = arc
    if s == 0.0 and e == TWO_PI:
        return frozenset(range(2 * K))
    for v in (s, e):
        assert abs(v * 2 / D - round(v * 2 / D)) < 1e-7, arc
    si, ei = round(s * 2 / D), round(e * 2 / D)
    out = {si % (2 * K)}
    j = si
    while j % (2 * K) != ei % (2 * K):
        j += 1
        out.add(j % (2 * K))
    return frozenset(out)


grid_arc = st.tuples(st.integers(0, K - 1), st.integers(0, K - 1))


# ---------------------------------------------------------------------- wrap, length, contains
def test_wrap_by_hand():
    assert wrap(0.0) == 0.0
    assert wrap(TWO_PI) == 0.0
    assert wrap(-math.pi / 2) == pytest.approx(1.5 * math.pi)
    assert wrap(7 * math.pi) == pytest.approx(math.pi)
    assert isinstance(wrap(1.0), float)
    # tiny negative numbers: np.mod gives 2 pi in floating point, wrap must give 0
    assert wrap(-1e-18) == 0.0
    a = wrap(np.array([-1e-18, -TWO_PI, 3 * TWO_PI + 0.25, -0.25]))
    assert np.all((a >= 0) & (a < TWO_PI))
    assert np.allclose(a, [0.0, 0.0, 0.25, TWO_PI - 0.25])


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_range_and_congruence(x):
    w = wrap(x)
    assert 0.0 <= w < TWO_PI
    assert math.isclose(math.cos(w), math.cos(x), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(x), abs_tol=1e-9)


def test_length_and_middle_by_hand():
    r = math.radians
    assert arc_length(r(10), r(50)) == pytest.approx(r(40))
    assert arc_length(r(350), r(10)) == pytest.approx(r(20))  # wraps through 0
    assert arc_length(r(30), r(30)) == 0.0  # one sample, zero length
    assert arc_middle(r(350), r(10)) == pytest.approx(0.0, abs=1e-12) or arc_middle(r(350), r(10)) == pytest.approx(TWO_PI)
    assert arc_middle(r(300), r(100)) == pytest.approx(r(20))
    assert arc_middle(r(90), r(90)) == pytest.approx(r(90))


def test_contains_with_wrap_around():
    r = math.radians
    s, e = r(350), r(10)
    inside = [350, 355, 359.9, 0, 5, 10]
    outside = [11, 20, 180, 349, 340]
    assert np.all(arc_contains(s, e, np.radians(inside)))
    assert not np.any(arc_contains(s, e, np.radians(outside)))
    # the non-wrapping arc with the same end points is the complement (plus the ends)
    assert np.all(arc_contains(e, s, np.radians([10, 20, 180, 340, 350])))
    assert not np.any(arc_contains(e, s, np.radians([355, 0, 5])))
    # tol widens the arc on both ends
    assert not arc_contains(r(10), r(20), r(20.5))
    assert arc_contains(r(10), r(20), r(20.5), tol=r(1))
    assert arc_contains(r(10), r(20), r(9.5), tol=r(1))
    # a zero-length arc holds its own angle, also given as theta + 2 pi
    assert arc_contains(1.0, 1.0, 1.0 + TWO_PI)
    assert not arc_contains(1.0, 1.0, 1.01)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(grid_arc, st.integers(0, 2 * K - 1))
def test_contains_matches_brute_force(arc, j):
    s, e = arc
    expected = j in _walk(s, e)
    assert bool(arc_contains(_rad(s), _rad(e), j * D / 2)) == expected
    # same angle seen through another turn
    assert bool(arc_contains(_rad(s) + TWO_PI, _rad(e) - TWO_PI, j * D / 2 + 2 * TWO_PI)) == expected


# ---------------------------------------------------------------------- intersection
def test_intersection_by_hand():
    r = math.radians

    def deg(pieces):
        return sorted((round(math.degrees(a), 6) % 360, round(math.degrees(b), 6) % 360) for a, b in pieces)

    assert deg(arc_intersection((r(10), r(50)), (r(30), r(90)))) == [(30, 50)]
    assert deg(arc_intersection((r(10), r(50)), (r(60), r(90)))) == []
    # across 0
    assert deg(arc_intersection((r(340), r(20)), (r(0), r(90)))) == [(0, 20)]
    # touching at one point: a zero-length piece
    assert deg(arc_intersection((r(10), r(50)), (r(50), r(90)))) == [(50, 50)]
    # two long arcs meet in two pieces
    assert deg(arc_intersection((r(0), r(270)), (r(180), r(90)))) == [(0, 90), (180, 270)]
    # containment
    assert deg(arc_intersection((r(300), r(100)), (r(10), r(20)))) == [(10, 20)]
    # identical arcs
    assert deg(arc_intersection((r(200), r(100)), (r(200), r(100)))) == [(200, 100)]


@settings(max_examples=400, deadline=None, derandomize=True)
@given(grid_arc, grid_arc)
def test_intersection_matches_brute_force(a, b):
    pieces = arc_intersection((_rad(a[0]), _rad(a[1])), (_rad(b[0]), _rad(b[1])))
    expected = _walk(*a) & _walk(*b)
    assert len(pieces) <= 2
    got = frozenset().union(*[_grid_of(p) for p in pieces]) if pieces else frozenset()
    assert got == expected
    # pieces are disjoint point sets
    if len(pieces) == 2:
        assert not (_grid_of(pieces[0]) & _grid_of(pieces[1]))
    # symmetric
    other = arc_intersection((_rad(b[0]), _rad(b[1])), (_rad(a[0]), _rad(a[1])))
    assert (frozenset().union(*[_grid_of(p) for p in other]) if other else frozenset()) == expected


# ---------------------------------------------------------------------- union
def test_union_by_hand():
    r = math.radians

    def deg(arcs):
        return [(round(math.degrees(a), 6), round(math.degrees(b), 6)) for a, b in arcs]

    assert arc_union([]) == []
    assert deg(arc_union([(r(10), r(50)), (r(40), r(90))])) == [(10, 90)]
    assert deg(arc_union([(r(40), r(90)), (r(10), r(50)), (r(200), r(210))])) == [(10, 90), (200, 210)]
    # touching arcs merge
    assert deg(arc_union([(r(10), r(50)), (r(50), r(60))])) == [(10, 60)]
    # a wrapping arc merges with one starting after 0
    assert deg(arc_union([(r(330), r(20)), (r(10), r(40))])) == [(330, 40)]
    # the last sorted interval runs past 2 pi onto the first one
    assert sorted(deg(arc_union([(r(5), r(30)), (r(100), r(120)), (r(300), r(10))]))) == [(100, 120), (300, 30)]
    # a nearly full wrapping arc swallows the points it covers (regression: it left a duplicate
    # piece (15, 15) inside (30, 15))
    assert deg(arc_union([(0.0, 0.0), (r(15), r(15)), (r(30), r(15))])) == [(30, 15)]
    # full circle
    assert arc_union([(0.0, r(200)), (r(180), r(10))]) == [(0.0, TWO_PI)]
    assert arc_union([(r(0), r(120)), (r(120), r(240)), (r(240), r(0))]) == [(0.0, TWO_PI)]


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(grid_arc, min_size=1, max_size=6))
def test_union_matches_brute_force(arcs):
    out = arc_union([(_rad(s), _rad(e)) for s, e in arcs])
    expected = frozenset().union(*[_walk(s, e) for s, e in arcs])
    sets = [_grid_of(p) for p in out]
    assert frozenset().union(*sets) == expected
    if expected == frozenset(range(2 * K)):
        assert out == [(0.0, TWO_PI)]
    else:
        # disjoint pieces that do not even touch (touching ones are merged); (the order is not
        # checked: a piece wrapping through 0 comes first)
        for i in range(len(sets)):
            for j in range(i + 1, len(sets)):
                assert not (sets[i] & sets[j])
        assert all(0.0 <= p[0] < TWO_PI and 0.0 <= p[1] < TWO_PI for p in out)
        # a piece's neighbours on the half grid are uncovered: the pieces are maximal
        for p in out:
            si, ei = round(p[0] * 2 / D), round(p[1] * 2 / D)
            assert (si - 1) % (2 * K) not in expected and (ei + 1) % (2 * K) not in expected


# ---------------------------------------------------------------------- runs and masks
def _brute_runs(mask):
    k = len(mask)
    if not any(mask):
        return []
    if all(mask):
        return [(0, k - 1)]
    runs = []
    for i in range(k):
        if mask[i] and not mask[i - 1]:
            j = i
            while mask[(j + 1) % k]:
                j = (j + 1) % k
            runs.append((i, j))
    return sorted(runs)


def test_runs_by_hand():
    assert runs_on_circle([]) == []
    assert runs_on_circle([False] * 5) == []
    assert runs_on_circle([True] * 5) == [(0, 4)]
    assert runs_on_circle([1, 1, 0, 0, 1, 0, 1]) == [(4, 4), (6, 1)]  # (6, 1) wraps through 0
    assert runs_on_circle([0, 1, 1, 0]) == [(1, 2)]


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(st.booleans(), min_size=1, max_size=40))
def test_runs_match_brute_force(mask):
    runs = runs_on_circle(mask)
    assert runs == _brute_runs(mask)
    k = len(mask)
    # run_mask rebuilds the mask from the runs
    rebuilt = np.zeros(k, dtype=bool)
    for a, b in runs:
        rebuilt |= run_mask(a, b, k)
    assert np.array_equal(rebuilt, np.asarray(mask, dtype=bool))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.lists(grid_arc, min_size=1, max_size=8))
def test_arcs_to_mask_matches_brute_force(arcs):
    s = np.array([_rad(a) for a, _ in arcs])
    e = np.array([_rad(b) for _, b in arcs])
    m = arcs_to_mask(s, e, K)
    assert m.shape == (len(arcs), K)
    for row, (a, b) in zip(m, arcs):
        expected = {j // 2 for j in _walk(a, b) if j % 2 == 0}
        assert set(np.flatnonzero(row).tolist()) == expected


def test_arcs_to_mask_float_noise_and_coarser_grid():
    # angles computed as k * step carry float noise: the default tol (1e-6) keeps the end samples
    k = 72
    step = TWO_PI / k
    m = arcs_to_mask([70 * step - 1e-12], [3 * step + 1e-12], k)[0]
    assert set(np.flatnonzero(m).tolist()) == {70, 71, 0, 1, 2, 3}
    # an arc between two samples of a coarser grid holds none of them
    assert not arcs_to_mask([0.01], [0.02], 8).any()
    # the DMG's full arc (first sample to last) holds every sample
    assert arcs_to_mask([0.0], [TWO_PI - step], k).all()


def test_full_circle_by_hand():
    """The stored full circle, the builder's form of it (every one of K samples free: (0, (K - 1) step))
    and one sample short of it."""
    from dmgplan.geometry.arcs import full_circle

    step = 2 * np.pi / 36
    assert full_circle(0.0, 2 * np.pi, step)
    assert full_circle(1.0, 1.0 + 2 * np.pi, step)
    assert full_circle(0.0, 35 * step, step)
    assert not full_circle(0.0, 34 * step, step)
    assert full_circle(10 * step, 9 * step, step)  # wraps through 0: all 36 samples
    assert not full_circle(10 * step, 8 * step, step)
