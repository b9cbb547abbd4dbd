"""The graph kernels (dmgplan.geometry.graphs) against independent computations written here:
scipy's components, brute-force pair distances, and a Bellman-Ford relaxation."""

from __future__ import annotations

import numpy as np
import pytest

from dmgplan.geometry.graphs import (
    UNREACHABLE,
    DijkstraTree,
    adjacency,
    connected_components,
    dijkstra,
    radius_pairs,
)


def _bfs_components(n, i, j):
    """Components by breadth-first search, numbered by their smallest node (written for the test)."""
    nbr = [[] for _ in range(n)]
    for a, b in zip(i, j):
        nbr[a].append(b)
        nbr[b].append(a)
    lab = [-1] * n
    k = 0
    for s in range(n):
        if lab[s] >= 0:
            continue
        lab[s] = k
        todo = [s]
        while todo:
            u = todo.pop()
            for v in nbr[u]:
                if lab[v] < 0:
                    lab[v] = k
                    todo.append(v)
        k += 1
    return k, np.array(lab)


@pytest.mark.parametrize("seed", range(12))
def test_components_match_a_breadth_first_search_and_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    e = int(rng.integers(0, 2 * n))
    i, j = rng.integers(0, n, e), rng.integers(0, n, e)
    k, lab = connected_components(n, i, j)
    k0, lab0 = _bfs_components(n, i, j)
    assert k == k0 and np.array_equal(lab, lab0)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components as scipy_cc

    ks, labs = scipy_cc(coo_matrix((np.ones(e), (i, j)), shape=(n, n)), directed=False)
    assert k == ks and np.array_equal(lab, labs)


def test_components_of_a_long_chain_and_of_no_edges():
    n = 5000
    order = np.random.default_rng(3).permutation(n)  # a chain visiting the nodes in random order
    k, lab = connected_components(n, order[:-1], order[1:])
    assert k == 1 and not lab.any()
    k, lab = connected_components(4, [], [])
    assert k == 4 and lab.tolist() == [0, 1, 2, 3]
    k, lab = connected_components(5, [4, 1], [3, 1])  # a self loop joins nothing
    assert k == 4 and lab.tolist() == [0, 1, 2, 3, 3]


@pytest.mark.parametrize("seed", range(10))
def test_radius_pairs_are_exactly_the_pairs_within_the_radius(seed):
    rng = np.random.default_rng(100 + seed)
    n, d = int(rng.integers(0, 300)), int(rng.integers(1, 4))
    p = rng.random((n, d)) * rng.uniform(0.01, 0.3)
    r = rng.uniform(1e-3, 0.05)
    got = radius_pairs(p, r)
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    a, b = np.nonzero(np.triu(dist <= r, k=1))  # row-major: sorted by a, then b
    assert np.array_equal(got, np.stack([a, b], axis=1).reshape(-1, 2))


def test_radius_pairs_on_a_lattice_take_the_diagonals_only_when_the_radius_reaches_them():
    x, y = np.meshgrid(np.arange(4) * 0.005, np.arange(3) * 0.005, indexing="ij")
    p = np.c_[x.ravel(), y.ravel(), np.zeros(12)]
    axis = radius_pairs(p, 0.0051)
    diag = radius_pairs(p, 0.005 * np.sqrt(2) * 1.05)
    assert len(axis) == 3 * 3 + 4 * 2  # 4 x 3 grid: 17 axis-aligned neighbours
    assert len(diag) == len(axis) + 2 * 3 * 2  # and two diagonals per cell, 6 cells


def _bellman_ford(n, edges, w, s):
    dist = np.full(n, np.inf)
    dist[s] = 0.0
    for _ in range(n):
        for (a, b), c in zip(edges, w):
            if dist[a] + c < dist[b]:
                dist[b] = dist[a] + c
            if dist[b] + c < dist[a]:
                dist[a] = dist[b] + c
    return dist


def _random_graph(rng, n_max: int) -> tuple[int, np.ndarray, np.ndarray]:
    """A random multigraph (self-loops and repeated edges included) of 2 to ``n_max - 1`` nodes: the
    node count, its edges (E, 2) and their costs (E,), a tenth of them blocked (inf)."""
    n = int(rng.integers(2, n_max))
    edges = rng.integers(0, n, (int(rng.integers(1, 3 * n)), 2))
    w = rng.uniform(0.001, 0.02, len(edges))
    w[rng.random(len(edges)) < 0.1] = np.inf  # blocked edges
    return n, edges, w


@pytest.mark.parametrize("seed", range(8))
def test_dijkstra_distances_match_bellman_ford_and_the_tree_is_a_tree_of_shortest_paths(seed):
    n, edges, w = _random_graph(np.random.default_rng(200 + seed), 60)
    indptr, indices, arc_edge = adjacency(n, edges)
    dist, pred = dijkstra(indptr, indices, w[arc_edge], 0)
    ref = _bellman_ford(n, edges, w, 0)
    assert np.allclose(dist, ref, rtol=1e-12, atol=0) and np.array_equal(np.isinf(dist), np.isinf(ref))
    assert pred[0] == UNREACHABLE
    for v in range(1, n):
        if np.isinf(dist[v]):
            assert pred[v] == UNREACHABLE
            continue
        u = pred[v]
        on = ((edges[:, 0] == u) & (edges[:, 1] == v)) | ((edges[:, 0] == v) & (edges[:, 1] == u))
        assert np.isclose(dist[u] + w[on].min(), dist[v], rtol=1e-12, atol=0)


def test_adjacency_lists_both_directions_of_every_edge_by_source():
    indptr, indices, arc_edge = adjacency(4, [[0, 1], [2, 1], [3, 0]])
    assert indptr.tolist() == [0, 2, 4, 5, 6]
    assert indices.tolist() == [1, 3, 0, 2, 1, 0]
    assert arc_edge.tolist() == [0, 2, 0, 1, 1, 2]


def test_radius_pairs_with_a_radius_far_below_the_extent_finds_the_coincident_points():
    # welding: a tolerance of 1e-9 m over a 2 m cloud (more cells per axis than an int64 key could
    # number); the near-duplicates are the pairs
    rng = np.random.default_rng(4)
    p = rng.uniform(-1.0, 1.0, (500, 3))
    p = np.concatenate([p, p[:40] + 3e-10, p[:5]])
    got = radius_pairs(p, 1e-9)
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    a, b = np.nonzero(np.triu(dist <= 1e-9, k=1))
    assert len(got) == 40 + 5 + 5 and np.array_equal(got, np.stack([a, b], axis=1))


def _textbook_dijkstra(n, edges, w, source):
    """Dijkstra written for the test: neighbours in ascending order, a node's predecessor the one
    settled first among equal costs (strict improvement), ties in the heap by node id."""
    import heapq

    nbr = [[] for _ in range(n)]
    for (a, b), c in zip(edges.tolist(), w.tolist()):
        nbr[a].append((b, c))
        nbr[b].append((a, c))
    for lst in nbr:
        lst.sort(key=lambda t: t[0])
    dist, pred, done = [np.inf] * n, [UNREACHABLE] * n, [False] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        du, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, c in nbr[u]:
            if du + c < dist[v]:
                dist[v], pred[v] = du + c, u
                heapq.heappush(heap, (du + c, v))
    return dist, pred


@pytest.mark.parametrize("seed", range(8))
def test_a_lazily_grown_tree_settles_each_asked_node_as_the_whole_search_does(seed):
    rng = np.random.default_rng(300 + seed)
    n, edges, w = _random_graph(rng, 80)
    w[rng.random(len(edges)) < 0.1] = 0.005  # equal costs: ties decided by the search order
    indptr, indices, arc_edge = adjacency(n, edges)
    ref_dist, ref_pred = _textbook_dijkstra(n, edges, w, 0)
    tree = DijkstraTree(indptr.tolist(), indices.tolist(), w[arc_edge].tolist(), 0)
    for target in rng.permutation(n).tolist():  # asked one after another, in any order
        tree.settle(target)
        assert tree.dist[target] == ref_dist[target] and tree.pred[target] == ref_pred[target]
        v = target  # the path read off the tree runs over settled nodes back to the source
        while np.isfinite(ref_dist[target]) and v != 0:
            v = tree.pred[v]
            assert tree.dist[v] == ref_dist[v]
    full_dist, full_pred = dijkstra(indptr, indices, w[arc_edge], 0)
    assert full_dist.tolist() == ref_dist and full_pred.tolist() == ref_pred
