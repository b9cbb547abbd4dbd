"""Per-triangle quantities in numpy (dmgplan.geometry.triangles): by hand, and equal to trimesh's."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from dmgplan.geometry import triangles as T
from dmgplan.model.tray import Tray


def test_a_right_triangle_by_hand():
    tri = np.array([[[0.0, 0.0, 0.0], [0.002, 0.0, 0.0], [0.0, 0.002, 0.0]]])
    assert np.allclose(T.face_normals(tri), [[0, 0, 1]])
    assert np.allclose(T.face_areas(tri), [2e-6])
    assert np.allclose(T.corner_angles(tri), [[np.pi / 2, np.pi / 4, np.pi / 4]])
    flipped = tri[:, [0, 2, 1]]
    assert np.allclose(T.face_normals(flipped), [[0, 0, -1]])


def test_a_degenerate_triangle_has_no_normal_and_no_angles():
    tri = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]])
    assert np.array_equal(T.face_normals(tri), np.zeros((1, 3)))
    assert np.array_equal(T.corner_angles(tri), np.zeros((1, 3)))


def test_adjacency_of_a_box_and_of_a_non_manifold_edge():
    box = trimesh.creation.box()
    adj = T.face_adjacency(box.faces)
    assert len(adj) == 18  # 12 triangles, 18 edges, each shared by two of them
    ang = T.adjacency_angles(T.face_normals(box.triangles), adj)
    assert np.isclose(ang, np.pi / 2).sum() == 12 and np.isclose(ang, 0).sum() == 6
    # three faces on the edge (0, 1): it joins none of them; (1, 2) joins faces 0 and 1 only
    faces = np.array([[0, 1, 2], [0, 1, 3], [1, 0, 4], [2, 1, 3]])
    pairs = {tuple(p) for p in T.face_adjacency(faces).tolist()}
    assert pairs == {(0, 3), (1, 3)}


@pytest.mark.parametrize("name", ["paper_tray", "pybullet_tray", "l_plate"])
def test_the_bundled_trays_give_trimesh_s_numbers(name):
    tm = Tray.load(name).mesh
    m = trimesh.Trimesh(tm.vertices, tm.faces, process=False)
    assert np.array_equal(tm.face_normals, m.face_normals)
    assert np.array_equal(tm.area_faces, m.area_faces)
    assert np.array_equal(tm.face_angles, m.face_angles)
    assert np.array_equal(tm.edges_sorted, m.edges_sorted)
    assert np.array_equal(tm.triangles_center, m.triangles_center)
    assert np.array_equal(tm.bounds, m.bounds)
    assert tm.volume == pytest.approx(m.volume, rel=1e-12)
    assert np.array_equal(np.unique(tm.face_adjacency, axis=0), np.unique(m.face_adjacency, axis=0))
    assert np.array_equal(T.adjacency_angles(m.face_normals, m.face_adjacency), m.face_adjacency_angles)


def test_random_soup_gives_trimesh_s_numbers():
    rng = np.random.default_rng(7)
    v = rng.normal(size=(60, 3)) * 0.05
    f = rng.integers(0, 60, (200, 3))
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    m = trimesh.Trimesh(v, f, process=False)
    tri = v[f]
    assert np.array_equal(T.face_normals(tri), m.face_normals)
    assert np.array_equal(T.face_areas(tri), m.area_faces)
    assert np.array_equal(T.corner_angles(tri), m.face_angles)
    assert np.array_equal(np.unique(T.face_adjacency(f), axis=0), np.unique(m.face_adjacency, axis=0))
