"""Terraced solids on a rectangular grid: plates with slots, raised rims and feet, watertight.

A solid is given cell by cell on a grid of lines ``xs`` x ``ys``: over cell ``(i, j)`` the material
fills ``bottom[i, j] <= z <= top[i, j]`` (nothing where ``top <= bottom``). The surface is the cells'
top and bottom quads plus, along every grid edge and between consecutive *levels* (all the
bottoms and tops), a vertical quad wherever the material is on one side only. Every vertical wall
is split at every level, and every face has its corners on grid points, so the triangles meet edge
to edge (no T-junction): the mesh is closed, outward-oriented and needs no triangulation library.
Two diagonal cells filled at one height with the other two empty would make an edge of four faces;
:func:`column_solid` refuses that.

- :func:`column_solid` -- the general constructor;
- :func:`handle_tray` -- the bundled ``handle_tray``: a serving tray with two handle slots, a
  raised rim and four feet (trays/make_shapes.py).

All lengths are in the caller's unit (the bundled STL files are written in millimetres).
"""

from __future__ import annotations

import numpy as np

from dmgplan.core.imports import import_whole
from dmgplan.errors import InputError

trimesh = import_whole("trimesh")

__all__ = ["column_solid", "handle_tray"]


def column_solid(xs, ys, bottom, top) -> trimesh.Trimesh:
    """The closed surface of a terraced solid on a grid.

    Parameters
    ----------
    xs, ys : array_like, shapes (I + 1,), (J + 1,)
        Strictly increasing grid lines.
    bottom, top : array_like, shape (I, J)
        The material over cell ``(i, j)`` (``xs[i]..xs[i+1]`` x ``ys[j]..ys[j+1]``) spans
        ``bottom..top``; a cell with ``top <= bottom`` is empty.

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward normals, shared vertices.
    """
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    lo, hi = np.asarray(bottom, float), np.asarray(top, float)
    n_i, n_j = len(xs) - 1, len(ys) - 1
    if n_i < 1 or n_j < 1 or np.any(np.diff(xs) <= 0) or np.any(np.diff(ys) <= 0):
        raise InputError("column_solid needs increasing grid lines, at least two of each")
    if lo.shape != (n_i, n_j) or hi.shape != (n_i, n_j):
        raise InputError(f"bottom and top must have shape ({n_i}, {n_j})")
    full = hi > lo
    if not full.any():
        raise InputError("column_solid: every cell is empty")
    levels = np.unique(np.concatenate([lo[full], hi[full]]))
    verts: dict[tuple[int, int, float], int] = {}

    def vid(i: int, j: int, z: float) -> int:
        return verts.setdefault((i, j, float(z)), len(verts))

    faces: list[tuple[int, int, int]] = []

    def quad(a, b, c, d) -> None:  # corners counter-clockwise seen from outside
        faces.extend([(a, b, c), (a, c, d)])

    for i, j in zip(*np.nonzero(full)):
        quad(vid(i, j, hi[i, j]), vid(i + 1, j, hi[i, j]), vid(i + 1, j + 1, hi[i, j]), vid(i, j + 1, hi[i, j]))
        quad(vid(i, j, lo[i, j]), vid(i, j + 1, lo[i, j]), vid(i + 1, j + 1, lo[i, j]), vid(i + 1, j, lo[i, j]))

    def filled(i: int, j: int, z0: float, z1: float) -> bool:
        return 0 <= i < n_i and 0 <= j < n_j and bool(full[i, j]) and lo[i, j] <= z0 and z1 <= hi[i, j]

    for z0, z1 in zip(levels[:-1], levels[1:]):
        for i in range(n_i + 1):  # walls on x = xs[i], between cells (i - 1, j) and (i, j)
            for j in range(n_j):
                left, right = filled(i - 1, j, z0, z1), filled(i, j, z0, z1)
                if left and not right:  # facing +x
                    quad(vid(i, j, z0), vid(i, j + 1, z0), vid(i, j + 1, z1), vid(i, j, z1))
                elif right and not left:  # facing -x
                    quad(vid(i, j, z0), vid(i, j, z1), vid(i, j + 1, z1), vid(i, j + 1, z0))
        for j in range(n_j + 1):  # walls on y = ys[j], between cells (i, j - 1) and (i, j)
            for i in range(n_i):
                below, above = filled(i, j - 1, z0, z1), filled(i, j, z0, z1)
                if below and not above:  # facing +y
                    quad(vid(i, j, z0), vid(i, j, z1), vid(i + 1, j, z1), vid(i + 1, j, z0))
                elif above and not below:  # facing -y
                    quad(vid(i, j, z0), vid(i + 1, j, z0), vid(i + 1, j, z1), vid(i, j, z1))
    key = np.array(list(verts), dtype=float)
    v = np.stack([xs[key[:, 0].astype(int)], ys[key[:, 1].astype(int)], key[:, 2]], axis=1)
    mesh = trimesh.Trimesh(vertices=v, faces=np.array(faces), process=False)
    edges = np.sort(mesh.edges, axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    if np.any(count != 2) or mesh.volume <= 0:
        raise InputError("column_solid: cells that touch only at a corner or an edge make a non-manifold surface; "
                         "fill or empty one of them")
    return mesh


def handle_tray(length: float = 360.0, width: float = 240.0, thickness: float = 5.0, rim_width: float = 6.0,
                rim_height: float = 12.0, slot=(110.0, 40.0), slot_inset: float = 24.0, foot=(24.0, 24.0, 8.0),
                foot_inset=(70.0, 30.0)) -> trimesh.Trimesh:
    """The bundled ``handle_tray``: a rectangular serving tray, centred on the origin.

    A ``length x width`` plate, ``thickness`` thick (z from 0), a rim ``rim_width`` wide raised
    ``rim_height`` above the plate all round its edge, a handle slot ``slot`` (along y, along x)
    through the plate near each short end (its outer side ``slot_inset`` from the end), and four
    feet ``foot`` (x, y, height below the plate) whose outer sides are ``foot_inset`` from the ends
    and sides (x, y). Default: 360 x 240 x 5 mm, 6 mm rim raised 12 mm, 110 x 40 mm slots 24 mm
    from the ends, 24 x 24 x 8 mm feet 70 mm from the ends and 30 mm from the sides (units:
    whatever the caller uses; the bundled STL is mm).
    """
    L, W, T = length / 2.0, width / 2.0, float(thickness)
    sy, sx = slot[0] / 2.0, float(slot[1])
    fx, fy, fh = foot
    ix, iy = foot_inset
    xs = sorted({s * a for s in (-1, 1) for a in (L, L - rim_width, L - slot_inset, L - slot_inset - sx, L - ix, L - ix - fx)})
    ys = sorted({s * a for s in (-1, 1) for a in (W, W - rim_width, sy, W - iy, W - iy - fy)})
    xs, ys = np.array(xs), np.array(ys)
    cx, cy = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    X, Y = np.meshgrid(cx, cy, indexing="ij")
    bottom = np.zeros(X.shape)
    top = np.full(X.shape, T)
    rim = (np.abs(X) > L - rim_width) | (np.abs(Y) > W - rim_width)
    top[rim] = T + rim_height
    slot_cells = (np.abs(X) > L - slot_inset - sx) & (np.abs(X) < L - slot_inset) & (np.abs(Y) < sy)
    top[slot_cells] = bottom[slot_cells]
    feet = (np.abs(X) > L - ix - fx) & (np.abs(X) < L - ix) & (np.abs(Y) > W - iy - fy) & (np.abs(Y) < W - iy)
    bottom[feet] = -fh
    if np.any(slot_cells & (rim | feet)):
        raise InputError("handle_tray: a slot reaches the rim or a foot; make it smaller or move it inwards")
    return column_solid(xs, ys, bottom, top)
