"""Terraced solids (dmgplan.geometry.columns) and the bundled handle tray (trays/make_shapes.py).

Volumes are computed here from the tray's dimensions; the surface is checked to be closed and
manifold by counting faces per edge.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from dmgplan.errors import InputError
from dmgplan.geometry.columns import column_solid, handle_tray
from dmgplan.geometry.crossings import CrossingIndex
from dmgplan.model.reader import bundled_dir


def test_handle_tray_volume_and_surface():
    m = handle_tray()
    plate = 360 * 240 * 5 - 2 * 110 * 40 * 5
    rim = (360 * 240 - 348 * 228) * 12
    feet = 4 * 24 * 24 * 8
    assert m.volume == pytest.approx(plate + rim + feet, rel=1e-12)
    _, count = np.unique(np.sort(m.edges, axis=1), axis=0, return_counts=True)
    assert np.all(count == 2) and m.is_watertight
    assert np.allclose(m.bounds, [[-180, -120, -8], [180, 120, 17]])
    # every face is horizontal or vertical: the inside test takes the terraced path
    n = m.face_normals
    assert np.all(np.isclose(np.abs(n[:, 2]), 1.0) | np.isclose(n[:, 2], 0.0))
    assert CrossingIndex(np.asarray(m.triangles)).flat


def test_a_stepped_block_is_closed_with_the_right_volume():
    xs, ys = [0, 1, 3, 4], [0, 2, 3]
    bottom = np.array([[0, 0], [-1, 0], [0, 0]], float)
    top = np.array([[1, 2], [1, 5], [1, 1]], float)
    m = column_solid(xs, ys, bottom, top)
    area = np.outer(np.diff(xs), np.diff(ys))
    assert m.is_watertight and m.volume == pytest.approx(float(np.sum(area * (top - bottom))))


def test_cells_touching_at_one_edge_only_are_refused():
    top = np.array([[1.0, 0.0], [0.0, 1.0]])
    with pytest.raises(InputError, match="non-manifold"):
        column_solid([0, 1, 2], [0, 1, 2], np.zeros((2, 2)), top)


def test_bundled_handle_tray_is_what_make_shapes_writes(tmp_path):
    from dmgplan_trays import make_shapes

    make_shapes.main(["--out", str(tmp_path)])
    written = (tmp_path / "handle_tray.stl").read_bytes()
    assert written == (bundled_dir() / "meshes" / "handle_tray.stl").read_bytes(), "re-run python trays/make_shapes.py"
    m = trimesh.load(tmp_path / "handle_tray.stl")
    assert m.is_watertight and m.volume == pytest.approx(handle_tray().volume, rel=1e-6)
