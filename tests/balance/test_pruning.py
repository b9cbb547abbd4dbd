"""The pruned grid of Problem 1 finds exactly the full grid's pair, against a brute force written here.

Each case draws grasp points on a tray-like rim (with a few duplicated points, so that degenerate
pairs occur) and random COMs, level and tilted forces (fixed seeds). The brute force computes
``J = alpha (2 s - 1)^2 + beta |r_a x f_hat|^2 + gamma c(|p_r|)`` of every pair from the foot of the
COM on the grasp line; the pruned grid must return the full grid's pair and cost bit for bit
(``dmgplan.balance.cost.pair_grid``, which evaluates every pair), and that pair must be the brute
force's optimum up to round-off.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dmgplan.balance.pruning as pruning
from dmgplan.balance.cost import pair_grid
from dmgplan.balance.pruning import pairs_within, pruned_grid
from dmgplan.balance.tiebreak import pair_error_matrices
from dmgplan.balance.weights import BalanceWeights


def _rim(rng, n: int, z: float = 0.005) -> np.ndarray:
    """``n`` points on a rounded rectangle's rim (about 0.28 m x 0.18 m, m), jittered, with duplicates."""
    t = rng.uniform(0, 2 * np.pi, n)
    x = 0.14 * np.sign(np.cos(t)) * np.abs(np.cos(t)) ** 0.3 + 0.014
    y = 0.09 * np.sign(np.sin(t)) * np.abs(np.sin(t)) ** 0.3
    P = np.stack([x, y, np.full(n, z)], axis=1) + rng.normal(0, 0.002, (n, 3)) * [1, 1, 0.2]
    P[rng.integers(0, n, max(1, n // 50))] = P[rng.integers(0, n, max(1, n // 50))]
    return P


def _brute_cost(P1, P2, c, w: BalanceWeights, f_dir) -> np.ndarray:
    """``J`` of every pair (n1, n2) from the foot of the COM on each grasp line (inf for p1 == p2)."""
    J = np.full((len(P1), len(P2)), np.inf)
    u = None if f_dir is None else np.asarray(f_dir, float) / np.linalg.norm(f_dir)
    for i, p1 in enumerate(P1):
        d = P2 - p1
        L2 = np.sum(d * d, axis=1)
        ok = L2 > 0
        s = np.where(ok, (d @ (c - p1)) / np.where(ok, L2, 1.0), 0.0)
        r = c - (p1 + s[:, None] * d)          # the COM's offset from the grasp line
        tor = np.sum(r * r, axis=1) if u is None else np.sum(np.cross(r, u) ** 2, axis=1)
        sep = np.sqrt(L2)
        if w.penalty == "continuous":
            pen = np.where(sep < w.d_min, (w.d_min - sep) ** 2, 0.0)
        else:
            pen = np.where(sep > w.d_min, 0.0, np.sum((d - w.d_min) ** 2, axis=1))
        J[i, ok] = (w.alpha * (2 * s - 1) ** 2 + w.beta * tor + w.gamma * pen)[ok]
    return J


CASES = [
    ("torque", "continuous", 300, 300),
    ("force", "continuous", 120, 150),
    ("both", "continuous", 150, 120),
    ("torque", "paper", 200, 180),
]


@pytest.fixture(autouse=True)
def _always_prune(monkeypatch):
    """The bounds on every grid here (small grids are evaluated whole otherwise)."""
    monkeypatch.setattr(pruning, "PRUNE_MIN_PAIRS", 0)


@pytest.mark.parametrize("mode,penalty,n1,n2", CASES)
def test_pruned_grid_is_the_full_grids_pair(mode, penalty, n1, n2):
    rng = np.random.default_rng(7)
    w = BalanceWeights.preset(mode, penalty=penalty)
    P1, P2 = _rim(rng, n1), _rim(rng, n2)
    for k in range(12):
        c = np.array([rng.uniform(-0.12, 0.15), rng.uniform(-0.09, 0.09), rng.uniform(0.0, 0.05)])
        f = np.array([0.0, 0.0, -9.80665]) if k % 3 else rng.normal(size=3)
        full = pair_grid(P1, P2, c, w, f)
        got = pruned_grid(P1, P2, c, w, f)
        assert got == full[:4]
        Jb = _brute_cost(P1, P2, c, w, f)
        i, j, J = got[:3]
        assert math.isclose(Jb[i, j], J, rel_tol=1e-9, abs_tol=1e-12)  # the code's |r_a|^2 cancels: ~1e-15
        assert Jb[i, j] <= Jb.min() + 1e-12


def test_exact_ties_go_to_the_first_pair_in_row_major_order():
    """Points on a lattice of binary fractions around a COM on a symmetry axis: many pairs cost the
    same to the last bit; the pruned grid takes the same first one as the full grid."""
    g = np.arange(-8, 9) / 64.0
    ring = np.array([(x, y, 0.0) for x in g for y in (-0.125, 0.125)] + [(x, 0.0, 0.0) for x in (-0.125, 0.125)])
    w = BalanceWeights.preset("torque", d_min=0.1)
    for c in ([0.0, 0.0, 0.0], [0.0, 0.0, 0.03125], [0.0625, 0.0, 0.0]):
        full = pair_grid(ring, ring, np.array(c), w, [0.0, 0.0, -1.0])
        assert pruned_grid(ring, ring, np.array(c), w, [0.0, 0.0, -1.0]) == full[:4]


def test_several_chunks_of_pairs():
    """More than 2^20 pairs: the grid works in row chunks and keeps the first of equal pairs across them."""
    rng = np.random.default_rng(3)
    P1, P2 = _rim(rng, 1100), _rim(rng, 1000)
    w = BalanceWeights.preset("torque")
    for _ in range(2):
        c = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.07, 0.07), 0.02])
        full = pair_grid(P1, P2, c, w, [0.0, 0.0, -9.8])
        got = pruned_grid(P1, P2, c, w, [0.0, 0.0, -9.8])
        assert full[3] == got[3] == 2
        assert got == full[:4]


def test_no_finite_pair_gives_the_full_grids_answer():
    P = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert pruned_grid(P, P, [0.1, 0.0, 0.0], BalanceWeights.preset("torque"), [0, 0, -1]) == (0, 0, math.inf, 1)


def _random_load(rng, k: int) -> tuple[np.ndarray, np.ndarray]:
    """A COM (m) over the tray and a force (N): gravity on 0.6 + k / 10 kg for odd ``k``, else a random one."""
    c = np.array([rng.uniform(-0.12, 0.15), rng.uniform(-0.09, 0.09), rng.uniform(0.0, 0.05)])
    f = np.array([0.0, 0.0, -9.80665 * (0.6 + k / 10)]) if k % 2 else rng.normal(size=3) * 5
    return c, f


def _pairs_within_match_the_matrices(P1, P2, c, f, slack, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pairs_within with bounds ``slack`` (N m, N) above the best errors, checked against the full error
    matrices: exactly their pairs within the bounds, in row-major order, with their torque errors."""
    T, F = pair_error_matrices(P1, P2, c, f)
    t_max = float(np.min(T)) + slack[0]
    f_max = float(np.min(F[np.isfinite(F)])) + slack[1]
    ii, jj, tt = pairs_within(P1, P2, c, f, t_max, f_max, w)
    want = np.flatnonzero(((T <= t_max) & (F <= f_max)).ravel())
    assert np.array_equal(ii * len(P2) + jj, want)
    assert np.array_equal(tt, T[ii, jj])
    return ii, jj, tt


@pytest.mark.parametrize("slack", [(1e-3, 0.05), (2e-2, 0.5), (0.0, 10.0)])
def test_pairs_within_are_exactly_those_of_the_full_error_matrices(slack):
    rng = np.random.default_rng(11)
    P1, P2 = _rim(rng, 250), _rim(rng, 260)
    w = BalanceWeights.preset("torque")
    for k in range(8):
        c, f = _random_load(rng, k)
        ii, jj, tt = _pairs_within_match_the_matrices(P1, P2, c, f, slack, w)
        # an independent torque error: |f| times the COM's distance from the grasp line across f
        u = f / np.linalg.norm(f)
        d = P2[jj] - P1[ii]
        s = np.sum(d * (c - P1[ii]), axis=1) / np.sum(d * d, axis=1)
        r = c - (P1[ii] + s[:, None] * d)
        np.testing.assert_allclose(tt, np.linalg.norm(f) * np.linalg.norm(np.cross(r, u), axis=1), atol=1e-9)


def test_the_bounds_skip_most_pairs(monkeypatch):
    """On a rim of 300 x 300 points under a level force most tiles are ruled out (else the tests above
    would pass without pruning anything)."""
    seen = []
    real = pruning._cost
    monkeypatch.setattr(pruning, "_cost", lambda ch, r, c, f, w: seen.append(len(r)) or real(ch, r, c, f, w))
    rng = np.random.default_rng(5)
    P1, P2 = _rim(rng, 300), _rim(rng, 300)
    for _ in range(5):
        c = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.07, 0.07), 0.02])
        pruned_grid(P1, P2, c, BalanceWeights.preset("torque"), [0.0, 0.0, -9.8])
    assert sum(seen) < 0.25 * 5 * 300 * 300


@pytest.mark.parametrize("slack", [(1e-3, 0.05), (0.0, 10.0), (math.inf, math.inf)])
def test_pairs_within_after_the_whole_grid_reads_its_values_and_finds_the_same_pairs(slack):
    """A grid evaluated whole (as the solver does for a small problem) keeps its geometry; the
    tie-break's pairs of the same COM read it and are still exactly those of the full error matrices."""
    from dmgplan.balance.cost import kept_geometry, pair_cost_matrix

    rng = np.random.default_rng(13)
    P1, P2 = _rim(rng, 240), _rim(rng, 230)
    w = BalanceWeights.preset("torque")
    for k in range(6):
        c, f = _random_load(rng, k)
        J = pair_cost_matrix(P1, P2, c, w, f)
        assert kept_geometry(P1, P2, c, f) is not None and kept_geometry(P1, P2, c + 1e-9, f) is None
        np.testing.assert_array_equal(J, pair_cost_matrix(P1, P2, c, w, f))  # keeping changes no cost
        _pairs_within_match_the_matrices(P1, P2, c, f, slack, w)


def _recursive_parts(P, idx, size, out):
    """The cutting rule written recursively for the test: widest axis, stable order along it, cut
    after size * ceil(parts / 2) points, first half first."""
    if len(idx) <= size:
        out.append(idx.tolist())
        return
    pts = P[idx]
    axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
    srt = idx[np.argsort(pts[:, axis], kind="stable")]
    half = size * ((-(-len(srt) // size) + 1) // 2)
    _recursive_parts(P, srt[:half], size, out)
    _recursive_parts(P, srt[half:], size, out)


@pytest.mark.parametrize("seed", range(6))
def test_blocks_are_the_parts_of_the_recursive_cutting_in_its_order(seed):
    rng = np.random.default_rng(40 + seed)
    n = int(rng.integers(0, 400))
    P = np.round(rng.uniform(-0.1, 0.1, (n, 3)), 2 + seed % 3)  # rounded: equal coordinates, ties
    size = int(rng.integers(1, 12))
    want: list = []
    _recursive_parts(P, np.arange(n), size, want)
    order, starts = pruning._split(P, size)
    got = [order[a:b].tolist() for a, b in zip(starts[:-1], starts[1:])]
    assert got == want
