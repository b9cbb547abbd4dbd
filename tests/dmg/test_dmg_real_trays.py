"""DMGs of the trays that are neither convex nor star-shaped, and of a finely tessellated tray.

The oracle builds the same DMG the slow way: the inside test by winding numbers summed over every
triangle (van Oosterom and Strackee) and no pre-check, so that FCL decides every pose the palm
probes leave. The DMG must be the same array for array. A tray cut into many small perturbed
triangles must give the DMG of its 12-triangle original (within 1 % of the nodes, one component).
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

import dmgplan.dmg.build as build
from dmgplan.dmg.build import build_dmg
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.model.mesh import TrayMesh
from dmgplan.model.reader import bundled_dir
from dmgplan.model.tray import Tray

ARRAYS = ("positions", "normals", "widths", "arc_start", "arc_end", "component", "point", "edges", "lengths",
          "edge_angles")


def _oracle_dmg(monkeypatch, name: str, step: float, angle: float):
    def contains(self, points):
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        inside = np.zeros(len(pts), dtype=bool)
        for lo, hi, _planes, tri in self._solid_parts():
            sel = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1))
            inside[sel] |= winding_numbers(pts[sel], tri) > 0.5
        return inside

    with monkeypatch.context() as m:
        m.setattr(build, "PoseCheck", lambda *a, **k: None)
        m.setattr(TrayMesh, "contains", contains)
        return build_dmg(Tray.load(name), step, angle)


@pytest.mark.slow
@pytest.mark.parametrize("name, step, angle", [("handle_tray", 0.020, 20.0), ("l_plate", 0.010, 10.0)])
def test_dmg_is_the_brute_force_dmg(monkeypatch, name, step, angle):
    fast = build_dmg(Tray.load(name), step, math.radians(angle))
    slow = _oracle_dmg(monkeypatch, name, step, math.radians(angle))
    assert fast.n_nodes >= 10
    for a in ARRAYS:
        assert np.array_equal(getattr(fast, a), getattr(slow, a)), a
    # the fast build decided most poses without FCL
    assert fast.meta["build"]["fcl_checks"] < 0.2 * slow.meta["build"]["fcl_checks"]


def _fine_box(n, seed=0):
    """Outward triangles of the paper tray's plate (mm) cut into n = (nx, ny, nz) grid steps per
    axis, each inner vertex of a face moved within the face by up to 0.15 of a step."""
    lo, hi = np.array([-136.0, -100.0, 0.0]), np.array([164.0, 100.0, 5.0])
    rng = np.random.default_rng(seed)
    lines = [np.linspace(lo[a], hi[a], n[a] + 1) for a in range(3)]
    out = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        B, C = np.meshgrid(lines[b], lines[c], indexing="ij")
        inner = np.zeros(B.shape, bool)
        inner[1:-1, 1:-1] = True
        for level, flip in ((lo[a], True), (hi[a], False)):
            P = np.zeros(B.shape + (3,))
            P[..., a] = level
            P[..., b] = B + np.where(inner, rng.uniform(-0.15, 0.15, B.shape), 0) * (hi[b] - lo[b]) / n[b]
            P[..., c] = C + np.where(inner, rng.uniform(-0.15, 0.15, B.shape), 0) * (hi[c] - lo[c]) / n[c]
            q = [P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]]
            t = np.concatenate([np.stack([q[0], q[1], q[2]], -2).reshape(-1, 3, 3),
                                np.stack([q[0], q[2], q[3]], -2).reshape(-1, 3, 3)])
            out.append(t[:, [0, 2, 1]] if flip else t)
    return np.concatenate(out)


def _write_fine_tray(folder, n):
    t = np.asarray(_fine_box(n), dtype=np.float32)
    rec = np.zeros(len(t), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["v"] = t
    (folder / "fine.stl").write_bytes(b"fine".ljust(80, b" ") + struct.pack("<I", len(t)) + rec.tobytes())
    cfg = (bundled_dir() / "paper_tray.yaml").read_text().replace("mesh: meshes/dmg_tray.stl", "mesh: fine.stl")
    (folder / "fine.yaml").write_text(cfg)
    return folder / "fine.yaml", len(t)


def _same_dmg_as_paper_tray(path, step, angle):
    fine = build_dmg(Tray.load(str(path)), step, angle)
    paper = build_dmg(Tray.load("paper_tray"), step, angle)
    assert abs(fine.n_nodes - paper.n_nodes) <= 0.01 * paper.n_nodes
    assert fine.n_components() == 1


def test_a_finely_tessellated_tray_has_the_dmg_of_its_original(tmp_path):
    path, count = _write_fine_tray(tmp_path, (60, 40, 2))
    assert count > 10_000  # past the threshold where casts list the triangles by cells
    _same_dmg_as_paper_tray(path, 0.010, math.radians(10.0))


@pytest.mark.slow
def test_a_100k_triangle_tray_has_the_dmg_of_its_original(tmp_path):
    path, count = _write_fine_tray(tmp_path, (200, 120, 4))
    assert count > 100_000
    _same_dmg_as_paper_tray(path, 0.005, math.radians(5.0))


def test_handle_tray_nodes_are_its_analytic_pinches():
    """Every node of the handle tray's 5 mm DMG is one of the pinches the tray's dimensions allow
    (trays/handle_tray.yaml, mm): the rim's top against the plate's bottom (17 mm), across the
    6 mm rim (its outer against its inner wall, between the plate's top and the rim's top) or across
    the 24 mm bar between a slot and the tray's end (below the plate's top, beside the 110 mm slot);
    each contact and its opposite point on the named faces, every family present, no component
    mixing two, and the rim's top nodes mirror-symmetric like the tray."""
    d = build_dmg(Tray.load("handle_tray"), 0.005, math.radians(5.0))
    p, n, w = d.positions * 1000.0, d.normals, d.widths * 1000.0
    q = p - n * w[:, None]  # the opposite contacts (mm)
    tol = 1e-3
    axis = np.argmax(np.abs(n), axis=1)
    assert np.allclose(np.abs(n).max(axis=1), 1.0)  # every face of the tray is axis-aligned
    ax, ay = np.abs(p[:, 0]), np.abs(p[:, 1])
    top = (np.abs(w - 17.0) < tol) & (n[:, 2] > 0.5) & (np.abs(p[:, 2] - 17.0) < tol) & (np.abs(q[:, 2]) < tol) \
        & ((ax >= 174.0 - tol) | (ay >= 114.0 - tol)) & (ax <= 180.0 + tol) & (ay <= 120.0 + tol)
    side = np.where(axis == 0, 0, 1)
    s_out, s_in = np.where(axis == 0, 180.0, 120.0), np.where(axis == 0, 174.0, 114.0)
    a_p, a_q = np.abs(p[np.arange(len(p)), side]), np.abs(q[np.arange(len(q)), side])
    on_faces = ((np.abs(a_p - s_out) < tol) & (np.abs(a_q - s_in) < tol)) | ((np.abs(a_p - s_in) < tol) & (np.abs(a_q - s_out) < tol))
    rim = (np.abs(w - 6.0) < tol) & (axis < 2) & on_faces & (p[:, 2] > 5.0) & (p[:, 2] < 17.0)
    bar_faces = ((np.abs(ax - 156.0) < tol) & (np.abs(np.abs(q[:, 0]) - 180.0) < tol)) | \
        ((np.abs(ax - 180.0) < tol) & (np.abs(np.abs(q[:, 0]) - 156.0) < tol))
    bar = (np.abs(w - 24.0) < tol) & (axis == 0) & bar_faces & (p[:, 2] > 0.0) & (p[:, 2] < 5.0) & (ay < 55.0)
    family = np.where(top, 0, np.where(rim, 1, np.where(bar, 2, -1)))
    assert np.all(family >= 0), p[family < 0][:5]
    assert set(family.tolist()) == {0, 1, 2}
    for c in np.unique(d.component):
        assert len(set(family[d.component == c].tolist())) == 1
    xy = {(round(x, 6), round(y, 6)) for x, y in p[top, :2].tolist()}
    assert xy == {(-x, y) for x, y in xy} == {(x, -y) for x, y in xy}
