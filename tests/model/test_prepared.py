"""The store of prepared meshes (dmgplan.model.prepared): a mesh file is parsed and repaired once;
later loads read the arrays back, and say and compute the same."""

from __future__ import annotations

import hashlib
import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from support import MESHES

from dmgplan.geometry.kernels import winding_numbers
from dmgplan.model import prepared
from dmgplan.model.mesh import load_mesh

TRAYS = MESHES
PAPER = TRAYS / "dmg_tray.stl"
WALLED = TRAYS / "pybullet_tray" / "tray_textured4.obj"


def _entries(cache: Path) -> list[Path]:
    return sorted((cache / "meshes").glob("*.npz")) if (cache / "meshes").is_dir() else []


def _same(a, b):
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert (a.repairs, a.parts, a.closed, a.defects, a.sha256) == (b.repairs, b.parts, b.closed, b.defects, b.sha256)


@pytest.mark.parametrize("path, units", [(PAPER, "mm"), (WALLED, "m")])
def test_a_second_load_reads_the_prepared_mesh_and_says_the_same(tmp_path, path, units):
    cache = Path(os.environ["DMGPLAN_CACHE"])
    a = load_mesh(path, units=units)
    assert len(_entries(cache)) == 1
    b = load_mesh(path, units=units)
    assert "trimesh" not in b.derived  # no Trimesh was made for it
    assert b.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    _same(a, b)
    assert b.describe() == a.describe()
    # what is derived from the mesh once is kept and read back: the centre of mass, the inside test's
    # parts, the collision surface
    com = a.center_of_mass()
    tri = a.collision_triangles()
    c = load_mesh(path, units=units)
    assert c.com is not None and np.array_equal(c.com, com)
    assert np.array_equal(c.collision_triangles(), tri)
    rng = np.random.default_rng(5)
    lo, hi = c.bounds
    pts = rng.uniform(lo - 0.01, hi + 0.01, (2000, 3))
    fresh = load_mesh(path, units=units)
    fresh.prepared_key = None  # computed from the mesh, not read back
    assert np.array_equal(c.contains(pts), fresh.contains(pts))
    assert len(_entries(cache)) == 1


def test_the_inside_test_read_back_agrees_with_winding_numbers():
    load_mesh(PAPER, units="mm").collision_triangles()  # fill the entry
    m = load_mesh(PAPER, units="mm")
    rng = np.random.default_rng(9)
    pts = rng.uniform([-0.14, -0.11, -0.002], [0.17, 0.11, 0.007], (3000, 3))
    assert np.array_equal(m.contains(pts), winding_numbers(pts, m.triangles) > 0.5)


def test_a_new_process_plans_on_the_prepared_mesh_without_trimesh(tmp_path):
    env = dict(os.environ)
    code = ("import sys; from dmgplan.model.mesh import load_mesh; m = load_mesh(sys.argv[1], units='mm'); "
            "m.center_of_mass(); m.collision_triangles(); m.contains([[0, 0, 0.001]]); "
            "print('trimesh' in sys.modules, 'scipy' in sys.modules)")
    first = subprocess.run([sys.executable, "-c", code, str(PAPER)], env=env, capture_output=True, text=True, check=True)
    again = subprocess.run([sys.executable, "-c", code, str(PAPER)], env=env, capture_output=True, text=True, check=True)
    assert first.stdout.split() == ["True", "True"]
    assert again.stdout.split() == ["False", "False"]


def test_what_one_command_derived_serves_the_next_one_whole(tmp_path):
    # a balance derives the collision surface only; a build after it also needs the inside test of
    # each part of that surface, which must come from the store too, not from scipy's hulls again
    env = dict(os.environ)
    first = ("import sys; from dmgplan.model.mesh import load_mesh; load_mesh(sys.argv[1], units='mm').collision_triangles()")
    then = ("import sys; from dmgplan.model.mesh import load_mesh; m = load_mesh(sys.argv[1], units='mm'); "
            "print(m.contains([[0.0, 0.0, 0.001], [0.0, 0.0, 0.01]]).tolist(), 'trimesh' in sys.modules, 'scipy' in sys.modules)")
    subprocess.run([sys.executable, "-c", first, str(PAPER)], env=env, check=True)
    r = subprocess.run([sys.executable, "-c", then, str(PAPER)], env=env, capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["[True,", "False]", "False", "False"]


def test_the_key_follows_what_the_preparation_reads(tmp_path):
    raw = PAPER.read_bytes()
    digest = hashlib.sha256(raw).hexdigest()
    k = prepared.prepared_key(digest, ".stl", "mm", 1.0, None)
    T = np.eye(4)
    T[0, 3] = 0.01
    others = {prepared.prepared_key(digest, ".stl", "m", 1.0, None), prepared.prepared_key(digest, ".stl", "mm", 2.0, None),
              prepared.prepared_key(digest, ".stl", "mm", 1.0, T),
              prepared.prepared_key(hashlib.sha256(raw + b" ").hexdigest(), ".stl", "mm", 1.0, None),
              prepared.prepared_key(digest, ".obj", "mm", 1.0, None)}
    assert k not in others and len(others) == 5
    assert prepared.prepared_key(digest, ".STL", "mm", 1.0, np.eye(4) * 1.0) != k  # an identity pose is still a pose
    assert prepared.prepared_key(digest, ".STL", "mm", 1.0, None) == k
    # the same bytes under another name share the entry, and say where they came from
    copy = tmp_path / "copy.stl"
    copy.write_bytes(raw)
    a, b = load_mesh(PAPER, units="mm"), load_mesh(copy, units="mm")
    assert a.prepared_key == b.prepared_key and b.source == copy
    assert len(_entries(Path(os.environ["DMGPLAN_CACHE"]))) == 1


def test_an_unreadable_entry_is_prepared_again_and_replaced(tmp_path):
    cache = Path(os.environ["DMGPLAN_CACHE"])
    a = load_mesh(PAPER, units="mm")
    (entry,) = _entries(cache)
    entry.write_bytes(entry.read_bytes()[:100])  # truncated
    b = load_mesh(PAPER, units="mm")
    _same(a, b)
    assert prepared.read_entry(b.prepared_key) is not None
    entry.write_bytes(b"not a zip file")
    _same(a, load_mesh(PAPER, units="mm"))


def test_an_unwritable_cache_folder_only_costs_time(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv("DMGPLAN_CACHE", str(blocker / "sub"))
    a = load_mesh(PAPER, units="mm")
    assert np.allclose(a.center_of_mass(), [0.014, 0.0, 0.0025], atol=1e-12)
    assert a.collision_triangles().shape[1:] == (3, 3)


def test_warnings_are_said_again_on_every_load(tmp_path, caplog):
    src = trimesh.load(str(PAPER), force="mesh")
    src.apply_scale(0.001)
    f = tmp_path / "plate_m.stl"
    src.export(str(f))
    for _ in range(2):
        caplog.clear()
        with caplog.at_level(logging.INFO, logger="dmgplan"):
            m = load_mesh(f)
        assert m.units is None
        assert [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING] == [
            "plate_m.stl: no unit given; assuming metres (0.3 m across). Give the units to be explicit."]


def test_a_bad_file_is_never_stored(tmp_path):
    from dmgplan.errors import MeshError

    f = tmp_path / "flat.stl"
    flat = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], [[0, 1, 2]])
    flat.export(str(f))
    for _ in range(2):
        with pytest.raises(MeshError, match="flat"):
            load_mesh(f)
    assert _entries(Path(os.environ["DMGPLAN_CACHE"])) == []
