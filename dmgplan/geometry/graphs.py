"""Graph kernels without scipy: connected components, point pairs within a radius, Dijkstra.

The DMG build and a plan need only these of scipy's graph and spatial tools, and importing
``scipy.sparse.csgraph`` and ``scipy.spatial`` costs a command 0.2-0.4 s, several times the build
of a 20 mm graph or the plan itself. The components are found by hooking and pointer jumping over
the edge list, the pairs through a uniform grid of cells of the radius's size (both vectorised),
and the shortest paths by a binary-heap Dijkstra over a compressed adjacency (about 1 ms for a
5 mm DMG of 1,244 nodes).
"""

from __future__ import annotations

import heapq
import itertools

import numpy as np


def connected_components(n: int, i, j) -> tuple[int, np.ndarray]:
    """Connected components of the undirected graph on nodes ``0..n-1`` with edges ``(i[k], j[k])``.

    Parameters
    ----------
    n : int
        Number of nodes.
    i, j : array_like of int, shape (E,)
        End nodes of the edges (self loops and repeated edges are allowed).

    Returns
    -------
    count : int
        Number of components.
    labels : ndarray of int, shape (n,)
        Component of each node, numbered in the order of the components' smallest nodes (the
        component of node 0 is 0), as :func:`scipy.sparse.csgraph.connected_components` numbers them.
    """
    parent = np.arange(n, dtype=np.int64)
    i = np.asarray(i, dtype=np.int64).ravel()
    j = np.asarray(j, dtype=np.int64).ravel()
    while len(i):
        pi, pj = parent[i], parent[j]
        lo, hi = np.minimum(pi, pj), np.maximum(pi, pj)
        cross = lo != hi
        if not cross.any():
            break
        # hook every root onto the smallest root it is joined to, then flatten the trees; roots stay
        # the smallest node of their tree, so the final roots are the components' smallest nodes
        np.minimum.at(parent, hi[cross], lo[cross])
        while True:
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up
        i, j = i[cross], j[cross]
    roots, labels = np.unique(parent, return_inverse=True)
    return len(roots), labels.reshape(-1).astype(np.int64)


def radius_pairs(points, r: float) -> np.ndarray:
    """All pairs of points at most ``r`` apart.

    Parameters
    ----------
    points : array_like, shape (N, D)
        D <= 3 (m).
    r : float
        Radius (m), > 0.

    Returns
    -------
    ndarray of int, shape (M, 2)
        Index pairs ``(a, b)`` with ``a < b`` and ``|p_a - p_b| <= r``, sorted by ``a`` then ``b``.
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    p = p.reshape(n, -1)
    d = p.shape[1]
    # cells of side r, or coarser where a tiny radius would need more than 2^20 cells along an axis
    # (a cell at least r wide still holds every neighbour in the 3^d cells around it)
    lo = p.min(axis=0)
    h = np.maximum(float(r), (p.max(axis=0) - lo) / 2.0**20)
    cell = np.floor((p - lo) / h).astype(np.int64) + 1  # a border of empty cells around
    dims = cell.max(axis=0) + 2
    stride = np.cumprod(np.r_[1, dims[1:][::-1]])[::-1]  # row-major strides of the cell grid
    key = cell @ stride
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    r2 = float(r) * float(r)
    out_a, out_b = [], []
    # each pair once: the cell offsets from a's cell to b's that come after zero in lexicographic
    # order, and zero itself (pairs within a cell, a < b)
    offsets = [off for off in itertools.product((-1, 0, 1), repeat=d) if off >= (0,) * d]
    for off in offsets:
        k = key + np.asarray(off, dtype=np.int64) @ stride
        lo = np.searchsorted(sorted_key, k, side="left")
        cnt = np.searchsorted(sorted_key, k, side="right") - lo
        total = int(cnt.sum())
        if total == 0:
            continue
        a = np.repeat(np.arange(n), cnt)
        b = order[np.repeat(lo - (np.cumsum(cnt) - cnt), cnt) + np.arange(total)]
        if not any(off):
            keep = a < b
            a, b = a[keep], b[keep]
        diff = p[a] - p[b]
        near = np.einsum("ij,ij->i", diff, diff) <= r2
        a, b = a[near], b[near]
        swap = a > b
        a[swap], b[swap] = b[swap], a[swap]
        out_a.append(a)
        out_b.append(b)
    if not out_a:
        return np.zeros((0, 2), dtype=np.int64)
    a, b = np.concatenate(out_a), np.concatenate(out_b)
    idx = np.lexsort((b, a))
    return np.stack([a[idx], b[idx]], axis=1)


UNREACHABLE = -9999
"""Predecessor of the source and of unreachable nodes (scipy's convention)."""


def adjacency(n: int, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compressed adjacency of an undirected graph: both directions of every edge, by source node.

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : array_like of int, shape (E, 2)

    Returns
    -------
    indptr : ndarray of int, shape (n + 1,)
        Node ``u``'s arcs are ``indptr[u]:indptr[u + 1]``.
    indices : ndarray of int, shape (2 E,)
        Head node of each arc (ascending within a node).
    arc_edge : ndarray of int, shape (2 E,)
        Edge row of each arc (the weights of the arcs are ``w[arc_edge]``).
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    tail = np.r_[e[:, 0], e[:, 1]]
    head = np.r_[e[:, 1], e[:, 0]]
    order = np.lexsort((head, tail))
    indptr = np.r_[0, np.cumsum(np.bincount(tail, minlength=n))].astype(np.int64)
    return indptr, head[order], (order % max(len(e), 1)).astype(np.int64)


def dijkstra(indptr, indices, weights, source: int) -> tuple[np.ndarray, np.ndarray]:
    """Shortest paths from ``source`` over non-negative arc weights (an infinite weight blocks an arc).

    Parameters
    ----------
    indptr, indices : list or array_like of int
        The compressed adjacency (:func:`adjacency`).
    weights : list or array_like of float, shape (len(indices),)
        Weight of each arc.
    source : int

    Returns
    -------
    dist : ndarray, shape (N,)
        Path costs (inf where unreachable).
    pred : ndarray of int, shape (N,)
        Predecessor on a shortest path (:data:`UNREACHABLE` for the source and unreachable nodes).
        Of equal-cost predecessors the one settled first is kept.
    """
    tree = DijkstraTree(indptr, indices, weights, source)
    tree.settle()
    return np.array(tree.dist), np.array(tree.pred, dtype=np.int64)


class DijkstraTree:
    """:func:`dijkstra` from one source, run only as far as it is asked: :meth:`settle` a node and
    its distance and path are final; a later call goes on from where the last one stopped.

    Nodes are settled in the order of the whole search (the same heap, the same steps), so the
    distances and predecessors of the settled nodes are those of :func:`dijkstra`, bit for bit.

    Attributes
    ----------
    dist : list of float, length N
        Path costs of the settled nodes (inf or a tentative cost elsewhere).
    pred : list of int, length N
        Predecessors (:data:`UNREACHABLE` for the source and the nodes not reached).
    """

    def __init__(self, indptr, indices, weights, source: int):
        # plain lists (what the loop indexes fastest) are used as they are: a caller running many
        # searches on one graph converts once
        self._ptr, self._head, self._w = (a if isinstance(a, list) else np.asarray(a).tolist()
                                          for a in (indptr, indices, weights))
        n = len(self._ptr) - 1
        self.dist = [float("inf")] * n
        self.pred = [UNREACHABLE] * n
        self._done = [False] * n
        self.dist[source] = 0.0
        self._heap = [(0.0, source)]

    def settle(self, target: int | None = None) -> None:
        """Run the search until ``target`` is settled (its ``dist`` and ``pred`` final), or every
        reachable node when ``target`` is None; returns at once when it already is."""
        done = self._done
        if target is not None and done[target]:
            return
        ptr, head, w, dist, pred, heap = self._ptr, self._head, self._w, self.dist, self.pred, self._heap
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            du, u = pop(heap)
            if done[u]:
                continue
            done[u] = True
            for k in range(ptr[u], ptr[u + 1]):
                v = head[k]
                nd = du + w[k]
                if nd < dist[v]:
                    dist[v] = nd
                    pred[v] = u
                    push(heap, (nd, v))
            if u == target:
                return
