"""Mesh loading (dmgplan.model.mesh): units, the bundled meshes of trays/meshes, repairs, bad files."""

from __future__ import annotations

import logging
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh
from support import MESHES

from dmgplan.errors import InputError, MeshError
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.model.mesh import load_mesh

TRAYS = MESHES
PAPER = TRAYS / "dmg_tray.stl"
TALL = TRAYS / "dmg_tray_tall.stl"
WALLED = TRAYS / "pybullet_tray" / "tray_textured4.obj"


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# ---------------------------------------------------------------------- the paper tray
def test_paper_stl_in_mm():
    m = load_mesh(PAPER, units="mm")
    assert np.allclose(m.bounds, [[-0.136, -0.100, 0.0], [0.164, 0.100, 0.005]], atol=1e-12)
    assert len(m.mesh.faces) == 12 and m.parts == 1 and m.closed
    # a 300 x 200 x 5 mm plate: volume and centre of mass by hand
    assert m.mesh.volume == pytest.approx(0.3 * 0.2 * 0.005, rel=1e-9)
    assert np.allclose(m.center_of_mass(), [0.014, 0.0, 0.0025], atol=1e-12)
    assert m.units == "mm" and m.scale == 1.0
    assert len(m.sha256) == 64
    # outward normals after load: the top face normal is +z
    top = m.mesh.face_normals[np.isclose(m.triangles[:, :, 2], 0.005).all(axis=1)]
    assert len(top) == 2 and np.allclose(top, [0, 0, 1])


def test_tall_stl_and_scale():
    m = load_mesh(TALL, units="mm")
    assert np.allclose(m.bounds, [[-0.136, -0.1, 0.0], [0.164, 0.1, 0.015]], atol=1e-12)
    m2 = load_mesh(PAPER, units="mm", scale=2.0)
    assert np.allclose(m2.bounds, 2 * np.array([[-0.136, -0.1, 0.0], [0.164, 0.1, 0.005]]), atol=1e-12)
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.0, -0.0025]
    m3 = load_mesh(PAPER, units="mm", transform=T)
    assert np.allclose(m3.bounds, [[-0.036, -0.1, -0.0025], [0.264, 0.1, 0.0025]], atol=1e-12)


def test_contains_paper_plate_analytic():
    m = load_mesh(PAPER, units="mm")
    rng = np.random.default_rng(3)
    p = rng.uniform([-0.2, -0.15, -0.01], [0.2, 0.15, 0.015], size=(5000, 3))
    inside = (np.abs(p[:, 0] - 0.014) < 0.15) & (np.abs(p[:, 1]) < 0.1) & (p[:, 2] > 0) & (p[:, 2] < 0.005)
    assert inside.sum() > 50
    assert np.array_equal(m.contains(p), inside)


# ---------------------------------------------------------------------- the walled PyBullet tray
@pytest.fixture(scope="module")
def walled():
    return load_mesh(WALLED, units="m", scale=0.5)


def test_walled_obj_loads_without_pillow():
    """The OBJ's .mtl names a JPEG texture: with Pillow unimportable the load must still work."""
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules["PIL"] = None          # any 'import PIL...' now raises ImportError
        try:
            import PIL.Image  # noqa
        except ImportError:
            pass
        else:
            raise SystemExit("PIL still importable")
        from dmgplan.model.mesh import load_mesh
        m = load_mesh({str(WALLED)!r}, units="m", scale=0.5)
        print(m.parts, len(m.mesh.faces), m.closed)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["6", "72", "True"]


def test_walled_tray_parts_and_repairs(walled):
    assert walled.parts == 6 and walled.closed
    # 6 boxes of 12 triangles; the file lists each corner once per face group: merged on load
    assert len(walled.mesh.faces) == 72
    assert any("merged" in r for r in walled.repairs)
    assert any("6 separate parts" in r for r in walled.repairs)
    # scale 0.5 of a tray ~1.2 m across in the file: about 0.6 m here
    assert np.allclose(walled.mesh.extents, [0.59378, 0.615467, 0.1383665], atol=1e-6)
    assert walled.describe()["parts"] == 6


def _parts(walled):
    return walled.mesh.split(only_watertight=False)


def _union_by_decomposition(parts, n=30000, seed=11):
    """Volume and COM of the union of closed parts, independently of dmgplan's grid.

    union = P0 + sum_k (P_k minus the earlier parts). The exact volume and first moment of each
    part come from trimesh (divergence theorem); the part of P_k inside earlier parts is found by
    Monte Carlo in the (small) bounding-box overlaps, each point attributed to the first earlier
    part that contains it, so nothing is subtracted twice.
    """
    rng = np.random.default_rng(seed)
    inside = [lambda p, t=np.asarray(q.triangles): winding_numbers(p, t) > 0.5 for q in parts]
    vol = sum(q.volume for q in parts)
    mom = sum(q.volume * np.asarray(q.center_mass) for q in parts)
    for k in range(1, len(parts)):
        for j in range(k):
            lo = np.maximum(parts[k].bounds[0], parts[j].bounds[0])
            hi = np.minimum(parts[k].bounds[1], parts[j].bounds[1])
            if np.any(hi <= lo):
                continue
            p = rng.uniform(lo, hi, size=(n, 3))
            ind = inside[k](p) & inside[j](p)
            for i in range(j):
                ind[ind] = ~inside[i](p[ind])
            box = float(np.prod(hi - lo))
            vol -= box * ind.mean()
            mom = mom - box * (p * ind[:, None]).mean(axis=0)
    return vol, mom / vol


@pytest.fixture(scope="module")
def union_props(walled):
    return _union_by_decomposition(_parts(walled))


def test_walled_parts_overlap_so_the_naive_com_is_wrong(walled, union_props):
    parts = _parts(walled)
    vols = np.array([q.volume for q in parts])
    coms = np.array([q.center_mass for q in parts])
    assert np.all(vols > 0)
    naive_vol = vols.sum()
    naive_com = (vols[:, None] * coms).sum(axis=0) / naive_vol
    union_vol, union_com = union_props
    # the parts overlap: about 66 cm^3 counted twice by the naive sum (1.1 % of the volume)
    overlap = naive_vol - union_vol
    assert 5.5e-5 < overlap < 7.5e-5
    # so the naive COM is off by about 0.6 mm (the Monte Carlo error is about 0.05 mm)
    assert 0.4e-3 < np.linalg.norm(naive_com - union_com) < 0.8e-3
    # a direct check of one overlap: points inside both the base and a wall exist
    base = int(np.argmin([q.extents[2] for q in parts]))
    p = np.random.default_rng(5).uniform(walled.bounds[0], walled.bounds[1], size=(40000, 3))
    w = np.stack([winding_numbers(p, np.asarray(q.triangles)) > 0.5 for q in parts])
    assert np.any(w[base] & w[[i for i in range(6) if i != base]].any(axis=0))


def test_walled_union_com(walled, union_props):
    """Exact part moments corrected on a grid over the parts' overlaps only: within 0.15 mm of the
    independent decomposition (whose own Monte Carlo error is about 0.05 mm)."""
    _, union_com = union_props
    com = walled.center_of_mass()
    assert np.linalg.norm(com - union_com) < 0.15e-3


def test_walled_union_com_is_closer_than_the_naive_one(walled, union_props):
    _, union_com = union_props
    parts = _parts(walled)
    vols = np.array([q.volume for q in parts])
    naive = (vols[:, None] * np.array([q.center_mass for q in parts])).sum(axis=0) / vols.sum()
    assert np.linalg.norm(walled.center_of_mass() - union_com) < np.linalg.norm(naive - union_com)


def test_walled_contains_matches_winding_numbers(walled):
    rng = np.random.default_rng(8)
    lo, hi = walled.bounds
    p = rng.uniform(lo - 0.01, hi + 0.01, size=(30000, 3))
    w = winding_numbers(p, walled.triangles)
    got = walled.contains(p)
    assert got.sum() > 1000
    # up to points within 1 um of a surface (none expected with random points)
    near = np.abs(w - 0.5) > 0.49
    assert np.array_equal(got[near], (w > 0.5)[near])
    assert near.mean() > 0.999


# ---------------------------------------------------------------------- units
def test_missing_units_on_a_mm_mesh():
    with pytest.raises(MeshError) as exc:
        load_mesh(PAPER)
    msg = _one_line(exc)
    assert "units" in msg and "300" in msg and "--" not in msg and exc.value.param == "units"


def test_metres_declared_as_mm(tmp_path):
    src = trimesh.load(str(PAPER), force="mesh")
    src.apply_scale(0.001)  # the same plate, written in metres
    f = tmp_path / "plate_m.stl"
    src.export(str(f))
    assert load_mesh(f, units="m").bounds[1][0] == pytest.approx(0.164)
    with pytest.raises(MeshError) as exc:
        load_mesh(f, units="mm")
    assert "units" in _one_line(exc)
    # the walled tray is in metres too
    with pytest.raises(MeshError, match="units"):
        load_mesh(WALLED, units="mm", scale=0.5)
    # and the other way round: mm declared as metres is 300 m across
    with pytest.raises(MeshError, match="units"):
        load_mesh(PAPER, units="m")


def test_no_units_on_a_plausible_metre_mesh_warns(tmp_path, caplog):
    src = trimesh.load(str(PAPER), force="mesh")
    src.apply_scale(0.001)
    f = tmp_path / "plate_m.stl"
    src.export(str(f))
    with caplog.at_level(logging.WARNING, logger="dmgplan"):
        m = load_mesh(f)
    assert m.units is None
    assert np.allclose(m.bounds[1], [0.164, 0.1, 0.005])
    assert any("assuming metres" in r.getMessage() for r in caplog.records)


def test_unknown_unit_and_bad_scale():
    with pytest.raises(MeshError, match="unknown unit"):
        load_mesh(PAPER, units="furlong")
    with pytest.raises(MeshError, match="scale"):
        load_mesh(PAPER, units="mm", scale=0.0)
    with pytest.raises(MeshError, match="scale"):
        load_mesh(PAPER, units="mm", scale=float("nan"))


# ---------------------------------------------------------------------- bad files
def _binary_stl(path: Path, tris: np.ndarray) -> Path:
    data = bytearray(b"\0" * 80 + struct.pack("<I", len(tris)))
    for t in tris:
        data += struct.pack("<3f", 0.0, 0.0, 0.0) + struct.pack("<9f", *np.asarray(t, float).ravel()) + b"\0\0"
    path.write_bytes(bytes(data))
    return path


TETRA_FACES = "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


@pytest.mark.parametrize(
    "name, content, match",
    [
        ("empty.stl", "", "is empty"),
        ("blank.obj", "\n   \n", "is empty"),
        ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
        ("solid.stl", "solid x\nendsolid x\n", "no faces"),
        ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n" + TETRA_FACES, "NaN"),
        ("inf.obj", "v inf 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n" + TETRA_FACES, "NaN or infinite"),
        ("tray.xyz", "0 0 0\n", "unknown mesh extension"),
        ("noext", "0 0 0\n", "unknown mesh extension"),
    ],
)
def test_bad_files(tmp_path, name, content, match):
    f = tmp_path / name
    f.write_text(content)
    with pytest.raises(MeshError, match=match) as exc:
        load_mesh(f, units="m")
    _one_line(exc)
    assert isinstance(exc.value, InputError)  # exit code 2 in the CLI
    assert exc.value.exit_code == 2


def test_nan_in_binary_stl(tmp_path):
    tris = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [np.nan, 0, 1], [0, 1, 0]]], float)
    with pytest.raises(MeshError, match="NaN"):
        load_mesh(_binary_stl(tmp_path / "nan.stl", tris), units="m")


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        load_mesh(tmp_path / "nope.stl", units="mm")
    with pytest.raises(MeshError, match="folder"):
        load_mesh(tmp_path, units="mm")


def test_flat_and_degenerate_meshes(tmp_path):
    # a single triangle: zero thickness
    f = _binary_stl(tmp_path / "flat.stl", np.array([[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]], float))
    with pytest.raises(MeshError, match="flat"):
        load_mesh(f, units="m")
    # every face degenerate (collinear vertices)
    g = tmp_path / "line.obj"
    g.write_text("v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match="degenerate"):
        load_mesh(g, units="m")


def test_garbage_binary_is_a_mesh_error(tmp_path):
    f = tmp_path / "junk.ply"
    f.write_bytes(b"\x00\xff\x13garbage" * 50)
    with pytest.raises(MeshError):
        load_mesh(f, units="m")
