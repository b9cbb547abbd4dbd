"""Objects on the tray (dmgplan.model.objects) carry plain geometry; dmgplan.dmg.objects makes their
collision geometry. Reading an object loads no collision library."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from dmgplan.dmg.objects import geometry_obstacle, object_obstacle
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.errors import InputError
from dmgplan.model.objects import ObjectGeometry, box_object, load_object


def test_a_box_object_is_plain_arrays_and_its_spec_is_the_obstacle_s():
    ob = box_object((0.1, 0.0, 0.055), (0.06, 0.06, 0.1), 0.2, name="mug")
    g = ob.geometry
    assert g.kind == "box" and g.center.tolist() == [0.1, 0.0, 0.055] and g.size.tolist() == [0.06, 0.06, 0.1]
    assert g.rotation is None and g.vertices is None
    expected = {"name": "mug", "type": "box", "center": [0.1, 0.0, 0.055], "size": [0.06, 0.06, 0.1]}
    assert ob.to_dict()["geometry"] == expected
    fcl_ob = object_obstacle(ob)
    assert fcl_ob.spec == expected and fcl_ob.kind == "box"
    # the same as an obstacle made directly, bounds included
    direct = Obstacle.box((0.1, 0.0, 0.055), (0.06, 0.06, 0.1), name="mug")
    np.testing.assert_array_equal(fcl_ob.lo, direct.lo)
    np.testing.assert_array_equal(fcl_ob.hi, direct.hi)
    np.testing.assert_allclose(fcl_ob.lo, [0.07, -0.03, 0.005], atol=1e-15)


def test_the_obstacle_is_made_once_per_geometry():
    ob = box_object((0.0, 0.0, 0.05), (0.02, 0.02, 0.02))
    assert object_obstacle(ob) is object_obstacle(ob)
    other = box_object((0.0, 0.0, 0.05), (0.02, 0.02, 0.02))
    assert object_obstacle(other) is not object_obstacle(ob)


@pytest.mark.parametrize("center, size, phrase", [
    ((0.0, 0.0, np.nan), (0.1, 0.1, 0.1), "finite"),
    ((0.0, 0.0, 0.0), (0.1, 0.0, 0.1), "positive"),
])
def test_bad_boxes_are_input_errors(center, size, phrase):
    with pytest.raises(InputError, match=phrase):
        box_object(center, size)


def test_a_rotated_box_from_yaml_keeps_its_rotation(tmp_path):
    f = tmp_path / "book.yaml"
    f.write_text("name: book\nmass: 0.3\nunits: mm\nbox: {center: [0, 0, 20], size: [100, 40, 30], rpy: [0, 0, 90]}\n")
    ob = load_object(f)
    assert ob.geometry.rotation is not None
    np.testing.assert_allclose(ob.geometry.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    ob_fcl = object_obstacle(ob)
    # turned 90 deg about z: 40 mm along x, 100 mm along y
    np.testing.assert_allclose(ob_fcl.hi - ob_fcl.lo, [0.04, 0.1, 0.03], atol=1e-12)
    assert ob.to_dict()["geometry"]["rotation"] == ob.geometry.rotation.tolist()


def test_a_mesh_object_is_its_triangles(tmp_path):
    box = trimesh.creation.box(extents=(0.02, 0.04, 0.06))
    box.apply_translation((0.05, 0.0, 0.03))
    box.export(tmp_path / "block.stl")
    (tmp_path / "block.yaml").write_text("name: block\nmass: 0.1\nmesh: block.stl\n")
    ob = load_object(tmp_path / "block.yaml")
    assert ob.geometry.kind == "mesh" and ob.geometry.faces.shape == (12, 3)
    assert ob.to_dict()["geometry"] == {"name": "block", "type": "mesh", "faces": 12}
    ob_fcl = object_obstacle(ob)
    np.testing.assert_allclose(ob_fcl.lo, [0.04, -0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(ob_fcl.hi, [0.06, 0.02, 0.06], atol=1e-12)


def test_geometry_pickles_and_rebuilds_the_same_obstacle():
    g = ObjectGeometry.box((0.0, 0.01, 0.02), (0.01, 0.02, 0.03))
    h = pickle.loads(pickle.dumps(g))
    a, b = geometry_obstacle(g, "x"), geometry_obstacle(h, "x")
    assert a is not b and a.spec == b.spec
    np.testing.assert_array_equal(a.lo, b.lo)


def test_reading_objects_loads_no_collision_library():
    code = ("import sys; from dmgplan.model.objects import box_object; box_object((0, 0, 0.05), (0.02, 0.02, 0.02));"
            " print(sorted(m for m in ('fcl', 'dmgplan.dmg') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
