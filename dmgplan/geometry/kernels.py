"""Vectorised geometric kernels on triangle soups: winding numbers, ray casts, distances.

These are small, exact numpy kernels used where a vectorised answer is needed for many points at
once (inside tests, pinch widths, distances to a face region's rim). Work is chunked so memory
stays bounded (about ``chunk`` x ``n_triangles`` temporaries).
"""

from __future__ import annotations

import numpy as np


def winding_numbers(points, triangles, chunk: int = 20000) -> np.ndarray:
    """Generalised winding numbers of points with respect to a triangle soup.

    For a closed, outward-oriented surface the value is 1 inside and 0 outside; for several closed
    parts that overlap it counts how many contain the point, so ``w > 0.5`` is the union's inside.
    Uses the solid angle of each triangle (Van Oosterom and Strackee, 1983).

    Parameters
    ----------
    points : array_like, shape (N, 3)
    triangles : array_like, shape (F, 3, 3)
        Triangle vertices (same units as points).

    Returns
    -------
    ndarray, shape (N,)
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    out = np.zeros(len(pts))
    step = max(1, chunk * 64 // max(len(tri), 1))
    for s in range(0, len(pts), step):
        px, py, pz = (pts[s : s + step, i : i + 1] for i in range(3))
        acc = np.zeros(len(px))
        # explicit components: far fewer temporaries than cross/einsum on (n, F, 3) arrays
        ax, ay, az = tri[:, 0, 0] - px, tri[:, 0, 1] - py, tri[:, 0, 2] - pz
        bx, by, bz = tri[:, 1, 0] - px, tri[:, 1, 1] - py, tri[:, 1, 2] - pz
        cx, cy, cz = tri[:, 2, 0] - px, tri[:, 2, 1] - py, tri[:, 2, 2] - pz
        la = np.sqrt(ax * ax + ay * ay + az * az)
        lb = np.sqrt(bx * bx + by * by + bz * bz)
        lc = np.sqrt(cx * cx + cy * cy + cz * cz)
        det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
        den = (
            la * lb * lc
            + (ax * bx + ay * by + az * bz) * lc
            + (ax * cx + ay * cy + az * cz) * lb
            + (bx * cx + by * cy + bz * cz) * la
        )
        acc += np.arctan2(det, den).sum(axis=1)
        out[s : s + step] = acc / (2.0 * np.pi)
    return out


FINE_TRIANGLES = 4096
"""Meshes with more triangles list their triangles by grid cells for segment casts."""


def ray_first_hit(origins, directions, triangles, chunk: int = 20000, max_t: float | None = None):
    """First intersection of rays with a triangle soup (Moller-Trumbore), vectorised.

    Parameters
    ----------
    origins, directions : array_like, shape (N, 3)
        Ray origins and (not necessarily unit) directions.
    triangles : array_like, shape (F, 3, 3)
    max_t : float, optional
        Only hits with ``t <= max_t`` count (a segment cast). The rays are then grouped by cell of
        a grid and each group is tested against the triangles whose bounding box meets the group's
        segments only, so a finely tessellated mesh costs about as much as a coarse one.

    Returns
    -------
    t : ndarray, shape (N,)
        Ray parameter of the first hit (distance if directions are unit); ``inf`` for no hit.
    face : ndarray of int, shape (N,)
        Index of the triangle hit, -1 for none.
    """
    o = np.asarray(origins, dtype=float).reshape(-1, 3)
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    if max_t is not None:
        return _segment_first_hit(o, d, tri, float(max_t), chunk)
    return _ray_kernel(o, d, tri, chunk)


def _segment_first_hit(o, d, tri, max_t, chunk):
    """:func:`ray_first_hit` limited to ``t <= max_t``, by grid cells of the origins."""
    t_out = np.full(len(o), np.inf)
    f_out = np.full(len(o), -1, dtype=int)
    if len(o) == 0 or len(tri) == 0:
        return t_out, f_out
    ends = o + d * max_t
    if len(tri) > FINE_TRIANGLES:
        return _binned_first_hit(o, d, tri, max_t)
    size = float(np.ptp(np.concatenate([o, ends]), axis=0).max())
    h = max(max_t, size / 16.0, 1e-12)
    cell = np.floor((o - o.min(axis=0)) / h).astype(np.int64)
    _, group = np.unique(cell, axis=0, return_inverse=True)
    group = group.reshape(-1)
    t_lo, t_hi = tri.min(axis=1), tri.max(axis=1)
    order = np.argsort(group, kind="stable")
    bounds = np.searchsorted(group[order], np.arange(group.max() + 2))
    for g in range(group.max() + 1):
        sel = order[bounds[g] : bounds[g + 1]]
        s_lo = np.minimum(o[sel], ends[sel]).min(axis=0) - 1e-9
        s_hi = np.maximum(o[sel], ends[sel]).max(axis=0) + 1e-9
        near = np.flatnonzero(np.all((t_lo <= s_hi) & (t_hi >= s_lo), axis=1))
        if len(near) == 0:
            continue
        t, f = _ray_kernel(o[sel], d[sel], tri[near], chunk)
        hit = t <= max_t
        t_out[sel[hit]] = t[hit]
        f_out[sel[hit]] = near[f[hit]]
    return t_out, f_out


def _binned_first_hit(o, d, tri, max_t: float, max_pairs: int = 1 << 24):
    """:func:`ray_first_hit` limited to ``t <= max_t`` on a finely tessellated mesh: the triangles are
    listed by the cells of a 3-D grid that their boxes meet, each segment is tested against the
    triangles of the cells its box meets only, all (segment, triangle) pairs at once; the first hit
    (smallest t, then lowest triangle index) is the same as against every triangle."""
    t_lo, t_hi = tri.min(axis=1), tri.max(axis=1)
    s_lo, s_hi = np.minimum(o, o + d * max_t) - 1e-9, np.maximum(o, o + d * max_t) + 1e-9
    origin, top = t_lo.min(axis=0), t_hi.max(axis=0)
    mean_edge = float(np.mean(np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1)))
    h = max(2.0 * mean_edge, float(np.max(top - origin)) / 256.0, 1e-12)
    n = np.maximum(np.ceil((top - origin) / h).astype(np.int64), 1)
    tri_cells, tri_start = _cell_lists(t_lo, t_hi, origin, h, n)
    # (segment, cell) pairs, then (segment, triangle) pairs
    a = np.clip(np.floor((s_lo - origin) / h).astype(np.int64), 0, n - 1)
    b = np.clip(np.floor((s_hi - origin) / h).astype(np.int64), 0, n - 1)
    off = np.all((s_hi >= origin) & (s_lo <= top), axis=1)  # segments that reach the mesh's box
    cnt = np.where(off, (b - a + 1).prod(axis=1), 0)
    seg = np.repeat(np.arange(len(o)), cnt)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    span = b - a + 1
    ci = a[seg, 0] + k // (span[seg, 1] * span[seg, 2])
    cj = a[seg, 1] + (k // span[seg, 2]) % span[seg, 1]
    ck = a[seg, 2] + k % span[seg, 2]
    cell = (ci * n[1] + cj) * n[2] + ck
    per = tri_start[cell + 1] - tri_start[cell]
    if int(per.sum()) > max_pairs:  # too many: by groups of origins as for a coarse mesh
        return _ray_kernel_pairs_fallback(o, d, tri, max_t)
    ps = np.repeat(seg, per)
    pk = np.arange(len(ps)) - np.repeat(np.cumsum(per) - per, per)
    pt = tri_cells[np.repeat(tri_start[cell], per) + pk]
    key = np.unique(ps * len(tri) + pt)  # each pair once, by segment then triangle index
    ps, pt = key // len(tri), key % len(tri)
    near = np.all((t_lo[pt] <= s_hi[ps]) & (t_hi[pt] >= s_lo[ps]), axis=1)
    ps, pt = ps[near], pt[near]
    v0 = tri[pt, 0]
    e1, e2 = tri[pt, 1] - v0, tri[pt, 2] - v0
    dd, tv = d[ps], o[ps] - v0
    pv = np.cross(dd, e2)
    det = np.einsum("ni,ni->n", pv, e1)
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    u = np.einsum("ni,ni->n", tv, pv) * inv
    qv = np.cross(tv, e1)
    v = np.einsum("ni,ni->n", dd, qv) * inv
    t = np.einsum("ni,ni->n", qv, e2) * inv
    hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12) & (t > 0) & (t <= max_t)
    ps, pt, t = ps[hit], pt[hit], t[hit]
    order = np.lexsort((pt, t, ps))  # per segment: smallest t, then lowest triangle
    ps, pt, t = ps[order], pt[order], t[order]
    first = np.r_[True, ps[1:] != ps[:-1]] if len(ps) else np.zeros(0, dtype=bool)
    t_out = np.full(len(o), np.inf)
    f_out = np.full(len(o), -1, dtype=int)
    t_out[ps[first]], f_out[ps[first]] = t[first], pt[first]
    return t_out, f_out


def _ray_kernel_pairs_fallback(o, d, tri, max_t):
    t, f = _ray_kernel(o, d, tri, 20000)
    miss = ~(t <= max_t)
    t[miss], f[miss] = np.inf, -1
    return t, f


def _cell_lists(lo, hi, origin, h: float, n) -> tuple[np.ndarray, np.ndarray]:
    """The boxes (lo, hi (F, 3)) listed by the cells of a grid (origin, spacing h, n cells per
    axis) that they meet: indices sorted by cell (M,) and each cell's start (C + 1,)."""
    a = np.clip(np.floor((lo - origin) / h).astype(np.int64), 0, n - 1)
    b = np.clip(np.floor((hi - origin) / h).astype(np.int64), 0, n - 1)
    span = b - a + 1
    per = span.prod(axis=1)
    t = np.repeat(np.arange(len(lo)), per)
    k = np.arange(len(t)) - np.repeat(np.cumsum(per) - per, per)
    ci = a[t, 0] + k // (span[t, 1] * span[t, 2])
    cj = a[t, 1] + (k // span[t, 2]) % span[t, 1]
    ck = a[t, 2] + k % span[t, 2]
    cell = (ci * n[1] + cj) * n[2] + ck
    order = np.argsort(cell, kind="stable")
    return t[order], np.searchsorted(cell[order], np.arange(int(np.prod(n)) + 1))


def _ray_kernel(o, d, tri, chunk):
    """Moller-Trumbore first hits of rays ``o + t d`` (N, 3) on triangles (F, 3, 3)."""
    v0 = tri[:, 0]
    e1 = tri[:, 1] - v0
    e2 = tri[:, 2] - v0
    t_out = np.full(len(o), np.inf)
    f_out = np.full(len(o), -1, dtype=int)
    step = max(1, chunk * 64 // max(len(tri), 1))
    for s in range(0, len(o), step):
        oo = o[s : s + step, None, :]
        dd = d[s : s + step, None, :]
        pv = np.cross(dd, e2[None])
        det = np.einsum("nfi,fi->nf", pv, e1)
        ok = np.abs(det) > 1e-15
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = oo - v0[None]
        u = np.einsum("nfi,nfi->nf", tv, pv) * inv
        qv = np.cross(tv, e1[None])
        v = np.einsum("nfi,nfi->nf", dd, qv) * inv
        t = np.einsum("nfi,fi->nf", qv, e2) * inv
        hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12) & (t > 0)
        t = np.where(hit, t, np.inf)
        j = np.argmin(t, axis=1)
        tt = t[np.arange(len(t)), j]
        t_out[s : s + step] = tt
        f_out[s : s + step] = np.where(np.isfinite(tt), j, -1)
    return t_out, f_out


def point_segment_distance(points, a, b, chunk: int = 20000, within: float | None = None) -> np.ndarray:
    """Distance from each point to the nearest of a set of segments, vectorised.

    Parameters
    ----------
    points : array_like, shape (N, 3)
    a, b : array_like, shape (M, 3)
        Segment end points.
    within : float, optional
        Only distances up to this (m) are asked for: the points go by blocks of neighbours, and a
        block is compared only with the segments whose boxes come within ``within`` of its box.
        A distance up to ``within`` is then the same number as without it; a larger one is
        reported as some value larger than ``within`` (``inf`` when no segment is that near).

    Returns
    -------
    ndarray, shape (N,)
        ``inf`` when there are no segments.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    a = np.asarray(a, dtype=float).reshape(-1, 3)
    b = np.asarray(b, dtype=float).reshape(-1, 3)
    if len(a) == 0:
        return np.full(len(p), np.inf)
    if within is not None and len(p) > _NEAR_BLOCK:
        return _near_segment_distance(p, a, b, float(within), chunk)
    ab = b - a
    nn = np.maximum(np.sum(ab * ab, axis=1), 1e-30)
    out = np.empty(len(p))
    step = max(1, chunk * 64 // len(a))
    for s in range(0, len(p), step):
        out[s : s + step] = _segment_distance_block(p[s : s + step], a, ab, nn)
    return out


_NEAR_BLOCK = 256
"""Points per block of :func:`point_segment_distance` with ``within``."""


def _segment_distance_block(p, a, ab, nn) -> np.ndarray:
    """Distances (n,) from points p (n, 3) to the nearest segment ``a + t ab`` (m, 3), ``nn = |ab|^2``."""
    q = p[:, None, :] - a[None]
    t = np.clip(np.einsum("nmi,mi->nm", q, ab) / nn, 0.0, 1.0)
    return np.linalg.norm(q - t[..., None] * ab[None], axis=-1).min(axis=1)


def _near_segment_distance(p, a, b, within: float, chunk: int) -> np.ndarray:
    """:func:`point_segment_distance` with ``within``: blocks of points sorted along their longest
    axis, each against the segments whose boxes come within ``within`` (grown by 1e-9 of the scene)."""
    ab = b - a
    nn = np.maximum(np.sum(ab * ab, axis=1), 1e-30)
    s_lo, s_hi = np.minimum(a, b), np.maximum(a, b)
    grow = within + 1e-9 * float(np.max(np.ptp(np.concatenate([p, a, b]), axis=0)))
    order = np.argsort(p[:, int(np.argmax(np.ptp(p, axis=0)))], kind="stable")
    out = np.full(len(p), np.inf)
    for s in range(0, len(p), _NEAR_BLOCK):
        idx = order[s : s + _NEAR_BLOCK]
        lo, hi = p[idx].min(axis=0) - grow, p[idx].max(axis=0) + grow
        near = np.flatnonzero(np.all((s_hi >= lo) & (s_lo <= hi), axis=1))
        if len(near) == 0:
            continue
        step = max(1, chunk * 64 // len(near))
        for k in range(0, len(idx), step):
            out[idx[k : k + step]] = _segment_distance_block(p[idx[k : k + step]], a[near], ab[near], nn[near])
    return out


def barycentric_2d(points, triangles):
    """Barycentric coordinates of 2-D points in 2-D triangles, every pair.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
    triangles : ndarray, shape (F, 3, 2)

    Returns
    -------
    u, v : ndarray, shape (N, F)
        Weights of the second and third vertex (the first has ``1 - u - v``).
    valid : ndarray of bool, shape (F,)
        False for degenerate (zero-area) triangles, whose ``u, v`` are meaningless.
    """
    a = triangles[:, 0]
    v0, v1 = triangles[:, 1] - a, triangles[:, 2] - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    valid = np.abs(den) > 1e-30
    den = np.where(valid, den, 1.0)
    q = points[:, None, :] - a[None]
    u = (q[..., 0] * v1[:, 1] - v1[:, 0] * q[..., 1]) / den
    v = (v0[:, 0] * q[..., 1] - q[..., 0] * v0[:, 1]) / den
    return u, v, valid


def points_in_triangles_2d(points, triangles, margin: float = 0.0) -> np.ndarray:
    """Whether 2-D points lie in any of a set of 2-D triangles (barycentric test), vectorised.

    Parameters
    ----------
    points : array_like, shape (N, 2)
    triangles : array_like, shape (F, 3, 2)
    margin : float
        Tolerance in barycentric coordinates (positive accepts points slightly outside).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    t = np.asarray(triangles, dtype=float).reshape(-1, 3, 2)
    out = np.zeros(len(p), dtype=bool)
    step = max(1, 2_000_000 // max(len(t), 1))
    for s in range(0, len(p), step):
        u, v, good = barycentric_2d(p[s : s + step], t)
        ins = good & (u >= -margin) & (v >= -margin) & (u + v <= 1 + margin)
        out[s : s + step] = ins.any(axis=1)
    return out

