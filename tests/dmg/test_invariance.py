"""The DMG depends on the geometry, not on how the mesh is triangulated.

The paper tray (dmg_tray.stl: the box x -136..164, y -100..100, z 0..5 mm) is re-written here with
trimesh in five ways a lab's export could produce: subdivided three times (768 triangles), the same
with every triangle's vertices split and jittered by 50 nm as an OBJ (seams), irregularly
re-triangulated (``subdivide_to_size``, edges <= 17 mm), the subdivided faces randomly perturbed
inside their own planes (with shuffled faces and vertex orders), and a PLY copy. Each must give
the bundled mesh's DMG at 5 mm / 5 deg: node count within 1 %, one component, and the same node
(position within 0.1 mm, same arc) for at least 98 % of the nodes. No mesh file is shipped.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
import yaml
from scipy.spatial import cKDTree

from dmgplan.dmg.build import build_dmg
from dmgplan.model.reader import bundled_dir
from dmgplan.model.tray import Tray

BOUNDS_MM = np.array([[-136.0, -100.0, 0.0], [164.0, 100.0, 5.0]])


def _bundled() -> trimesh.Trimesh:
    m = trimesh.load(bundled_dir() / "meshes" / "dmg_tray.stl", process=True)
    # the test's own statement of the geometry: the 300 x 200 x 5 mm box
    assert np.allclose(m.bounds, BOUNDS_MM) and len(m.faces) == 12
    return m


def subdivided() -> trimesh.Trimesh:
    return _bundled().subdivide().subdivide().subdivide()


def split_vertices_jittered(seed: int = 1) -> trimesh.Trimesh:
    """Every triangle with its own three vertices (OBJ seams), each moved by up to 50 nm per axis."""
    tri = subdivided().triangles.reshape(-1, 3)
    tri = tri + np.random.default_rng(seed).uniform(-5e-5, 5e-5, tri.shape)
    return trimesh.Trimesh(tri, np.arange(len(tri)).reshape(-1, 3), process=False)


def irregular() -> trimesh.Trimesh:
    m = _bundled()
    v, f = trimesh.remesh.subdivide_to_size(m.vertices, m.faces, max_edge=17.0)
    return trimesh.Trimesh(v, f, process=False)


def perturbed(seed: int = 2) -> trimesh.Trimesh:
    """The subdivided box with every vertex moved at random inside the face planes it lies on.

    A vertex inside a face moves in that face's plane, one on an edge of the box along the edge,
    a corner stays: the surface is the same box, its triangulation is not. Each move is at most a
    fifth of the shortest edge at the vertex along each free axis (no triangle folds over). The
    faces are shuffled and each face's vertices rotated.
    """
    m = subdivided()
    rng = np.random.default_rng(seed)
    v = m.vertices.copy()
    on_bound = np.isclose(v[:, None, :], BOUNDS_MM[None]).any(axis=1)  # (V, 3): fixed axes
    e = m.edges_unique
    length = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
    shortest = np.full(len(v), np.inf)
    np.minimum.at(shortest, e[:, 0], length)
    np.minimum.at(shortest, e[:, 1], length)
    move = rng.uniform(-0.2, 0.2, v.shape) * shortest[:, None]
    v = np.where(on_bound, v, v + move)
    f = m.faces[rng.permutation(len(m.faces))]
    f = np.stack([np.roll(row, int(r)) for row, r in zip(f, rng.integers(0, 3, len(f)))])
    out = trimesh.Trimesh(v, f, process=False)
    # still the same box, no folded triangle: every face normal is one of the box's six normals
    n = out.face_normals
    assert np.allclose(out.bounds, BOUNDS_MM)
    assert np.all(np.abs(n).max(axis=1) > 1 - 1e-9)
    assert np.allclose(np.abs(n) @ np.ones(3), 1.0)
    return out


VARIANTS = {
    "subdivided.stl": subdivided,
    "split_seams.obj": split_vertices_jittered,
    "irregular.stl": irregular,
    "perturbed.stl": perturbed,
    "copy.ply": _bundled,
}


def _tray_for(mesh: trimesh.Trimesh, name: str, folder) -> Tray:
    path = folder / name
    mesh.export(path)
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    cfg["mesh"] = str(path)
    yml = folder / (path.stem + ".yaml")
    yml.write_text(yaml.safe_dump(cfg))
    return Tray.load(yml)


@pytest.fixture(scope="module")
def reference():
    return build_dmg(Tray.load("paper_tray"), 0.005, math.radians(5))


def matched_fraction(ref, dmg, tol: float = 1e-4) -> float:
    """Fraction of the reference's nodes with a node of ``dmg`` within ``tol`` (m) on the same arc."""
    tree = cKDTree(dmg.positions)
    hits = tree.query_ball_point(ref.positions, tol)
    same = 0
    for i, cand in enumerate(hits):
        for j in cand:
            d0 = abs((dmg.arc_start[j] - ref.arc_start[i] + np.pi) % (2 * np.pi) - np.pi)
            d1 = abs((dmg.arc_end[j] - ref.arc_end[i] + np.pi) % (2 * np.pi) - np.pi)
            if d0 < 1e-6 and d1 < 1e-6:
                same += 1
                break
    return same / ref.n_nodes


def test_reference_is_the_bundled_dmg(reference):
    assert reference.n_nodes == 1244 and reference.n_edges == 4444
    assert len(set(reference.component.tolist())) == 1


@pytest.mark.parametrize("name", list(VARIANTS))
def test_retriangulated_tray_gives_the_same_dmg(name, reference, tmp_path):
    mesh = VARIANTS[name]()
    tray = _tray_for(mesh, name, tmp_path)
    if name != "copy.ply":
        assert len(tray.mesh.mesh.faces) >= 768  # really re-triangulated (not simplified on load)
    dmg = build_dmg(tray, 0.005, math.radians(5))
    assert abs(dmg.n_nodes - reference.n_nodes) <= 0.01 * reference.n_nodes
    assert len(set(dmg.component.tolist())) == 1
    assert matched_fraction(reference, dmg) >= 0.98
    assert matched_fraction(dmg, reference) >= 0.98


def test_seams_are_welded_within_the_mesh_scaled_tolerance(tmp_path):
    tray = _tray_for(split_vertices_jittered(), "seams.obj", tmp_path)
    m = tray.mesh
    # 2304 split corners (768 x 3) become the 386 distinct vertices of the subdivided box: one part, closed
    assert len(m.mesh.vertices) == len(subdivided().vertices)
    assert m.parts == 1 and m.closed
    assert any("merged" in r and "coincident" in r for r in m.repairs)
