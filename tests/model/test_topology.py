"""Welding, holes, open edges and self-intersections (dmgplan.model.topology) and what the tray does with them.

A mesh with real holes after welding is built on and its defects are reported (``info``), unless a
hole or a crossing cuts through a grasp region: then it is refused. Meshes are made here with
trimesh from the paper tray's box (x -136..164, y -100..100, z 0..5 mm).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh
import yaml
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.dmg.build import build_dmg
from dmgplan.errors import MeshError
from dmgplan.model.reader import bundled_dir
from dmgplan.model.topology import (
    boundary_loops,
    mesh_defects,
    open_edges,
    self_intersections,
    weld_tolerance,
    weld_vertices,
)
from dmgplan.model.tray import Tray


# ---------------------------------------------------------------------- kernels, by hand
def test_weld_tolerance_scales_with_the_mesh():
    v = np.array([[0.0, 0.0, 0.0], [0.3, 0.2, 0.005]])
    assert weld_tolerance(v) == pytest.approx(1e-6 * math.sqrt(0.3**2 + 0.2**2 + 0.005**2))
    assert weld_tolerance(v * 1000) == pytest.approx(1000 * weld_tolerance(v))


def test_weld_joins_seam_vertices_within_the_tolerance_only():
    # two triangles of the unit square, each with its own vertices; the seam's copies are off by 1e-8
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1e-8, 0, 0], [1, 1 + 1e-8, 0], [0, 1, 0]], float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    w, g, merged = weld_vertices(v, f)  # tolerance 1e-6 * sqrt(2)
    assert merged == 2 and len(w) == 4
    assert g[1, 0] == g[0, 0] and g[1, 1] == g[0, 2]
    w, g, merged = weld_vertices(v, f, tol=1e-9)  # tighter than the seam's gap: nothing joined
    assert merged == 0 and len(w) == 6


def test_open_edges_and_holes_of_a_box_without_one_face():
    box = trimesh.creation.box([1.0, 2.0, 3.0])
    assert len(open_edges(box.faces)) == 0 and boundary_loops(box.faces) == []
    top = box.face_normals[:, 2] > 0.9
    f = box.faces[~top]
    assert len(open_edges(f)) == 4  # the square rim of the missing face
    loops = boundary_loops(f)
    assert len(loops) == 1 and len(loops[0]) == 4
    assert np.allclose(box.vertices[loops[0], 2], 1.5)


def test_self_intersections_of_two_crossing_triangles():
    v = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0],            # in the plane z = 0
                  [0.5, 0.5, -1], [0.5, 0.5, 1], [1.5, 0.2, 0.3]], float)  # pierces it at (0.5, 0.5)
    assert self_intersections(v, np.array([[0, 1, 2], [3, 4, 5]])).tolist() == [[0, 1]]
    v2 = v.copy()
    v2[3:, 0] += 5.0  # moved away: no crossing
    assert len(self_intersections(v2, np.array([[0, 1, 2], [3, 4, 5]]))) == 0
    box = trimesh.creation.box([1.0, 1.0, 1.0])
    assert len(self_intersections(box.vertices, box.faces)) == 0  # neighbours share vertices


def test_interpenetrating_separate_parts_are_no_self_intersection():
    a = trimesh.creation.box([1.0, 1.0, 1.0])
    b = trimesh.creation.box([1.0, 1.0, 1.0], transform=trimesh.transformations.translation_matrix([0.5, 0.3, 0.2]))
    m = trimesh.util.concatenate([a, b])
    assert len(self_intersections(m.vertices, m.faces)) > 0  # the faces do cross...
    assert mesh_defects(m.vertices, m.faces)["self_intersections"] == 0  # ...but in two parts (a union)


# ---------------------------------------------------------------------- trays with defects
def _plate() -> trimesh.Trimesh:
    return trimesh.load(bundled_dir() / "meshes" / "dmg_tray.stl").subdivide().subdivide().subdivide()


def _tray_yaml(mesh: trimesh.Trimesh, folder, name: str):
    mesh.export(folder / f"{name}.stl")
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    cfg["mesh"] = str(folder / f"{name}.stl")
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    return folder / f"{name}.yaml"


def _without_top_faces_near(m: trimesh.Trimesh, x_mm: float, r_mm: float) -> trimesh.Trimesh:
    c = m.triangles_center
    cut = (m.face_normals[:, 2] > 0.9) & (np.linalg.norm(c[:, :2] - [x_mm, 0.0], axis=1) < r_mm)
    assert cut.sum() >= 4
    return trimesh.Trimesh(m.vertices, m.faces[~cut], process=False)


def _dented(m: trimesh.Trimesh, x_mm: float) -> trimesh.Trimesh:
    """A vertex of the top face nearest (x, 0) pushed 10 mm down, through the bottom face."""
    v = m.vertices.copy()
    top = np.flatnonzero(np.isclose(v[:, 2], 5.0) & (np.abs(v[:, 0]) < 1e9))
    k = top[np.argmin(np.linalg.norm(v[top, :2] - [x_mm, 0.0], axis=1))]
    v[k, 2] = -5.0
    return trimesh.Trimesh(v, m.faces, process=False)


def test_a_hole_away_from_the_grasp_regions_is_built_on_and_reported(tmp_path):
    path = _tray_yaml(_without_top_faces_near(_plate(), 14.0, 30.0), tmp_path, "holed")
    tray = Tray.load(path)
    assert tray.mesh.defect_summary()["holes"] == 1 and tray.mesh.defect_summary()["open_edges"] > 0
    assert any("hole(s) left open" in r for r in tray.mesh.repairs)
    dmg = build_dmg(tray, 0.010, math.radians(10))
    # the hole is 120 mm from either short edge, beyond the gripper's reach: the graph is the plate's
    assert dmg.n_nodes == 268 and dmg.n_components() == 1
    assert dmg.meta["tray"]["defects"] == tray.mesh.defect_summary()
    out = tmp_path / "holed.dmg.json"
    dmg.save(out)
    res = CliRunner().invoke(app, ["info", str(out)])
    assert res.exit_code == 0, res.output
    assert "1 hole(s)" in res.output and "built on what is there" in res.output
    res = CliRunner().invoke(app, ["info", str(out), "--json"])
    assert json.loads(res.output)["tray"]["defects"]["holes"] == 1


def test_a_hole_through_a_grasp_region_is_refused(tmp_path):
    path = _tray_yaml(_without_top_faces_near(_plate(), -120.0, 20.0), tmp_path, "holed_left")
    with pytest.raises(MeshError, match="cuts through grasp region 1"):
        Tray.load(path)
    res = CliRunner().invoke(app, ["build", str(path), "--out", str(tmp_path / "x.json")])
    assert res.exit_code == 2 and "cuts through grasp region 1" in res.output
    assert "Traceback" not in res.output


def test_a_self_intersection_is_built_on_unless_in_a_grasp_region(tmp_path):
    tray = Tray.load(_tray_yaml(_dented(_plate(), 14.0), tmp_path, "dented"))
    assert tray.mesh.defect_summary()["self_intersections"] > 0
    dmg = build_dmg(tray, 0.010, math.radians(10))
    assert dmg.n_components() == 1 and dmg.meta["tray"]["defects"]["self_intersections"] > 0
    with pytest.raises(MeshError, match="a crossing of faces in the mesh cuts through grasp region 2"):
        Tray.load(_tray_yaml(_dented(_plate(), 145.0), tmp_path, "dented_right"))


def test_the_bundled_trays_are_clean():
    for name in ("paper_tray", "paper_tray_tall", "l_plate"):
        assert Tray.load(name).mesh.defect_summary() == {"holes": 0, "open_edges": 0, "self_intersections": 0}
