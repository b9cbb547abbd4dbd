"""The bundled trays (trays/*.yaml): they load, build, and their DMGs look right; config validation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from dmgplan.dmg.build import build_dmg
from dmgplan.errors import ConfigError, EmptyDmgError
from dmgplan.geometry.arcs import arc_middle
from dmgplan.geometry.frames import approach_direction
from dmgplan.model.config import load_tray
from dmgplan.model.gripper import load_gripper
from dmgplan.model.reader import bundled_dir
from dmgplan.model.tray import Tray

BUNDLED = sorted(p.stem for p in bundled_dir().glob("*.yaml"))
STEP, ANGLE = 0.010, math.radians(10.0)


@pytest.fixture(scope="module")
def built():
    """``built(name)``: the bundled tray and its DMG at 10 mm / 10 deg, built once per module."""
    cache: dict = {}

    def get(name: str):
        if name not in cache:
            t = Tray.load(name)
            cache[name] = (t, build_dmg(t, STEP, ANGLE))
        return cache[name]

    return get


def test_the_four_trays_are_bundled():
    assert {"paper_tray", "paper_tray_tall", "pybullet_tray", "l_plate"} <= set(BUNDLED)


@pytest.mark.parametrize("name", BUNDLED)
def test_config_loads(name):
    cfg = load_tray(name)
    assert cfg.mesh_path.is_file()
    assert cfg.mass > 0 and cfg.limits.force > 0 and cfg.limits.torque > 0
    assert cfg.gripper.max_opening > 0
    for i in (1, 2):
        # each default start grasp lies in (or on) its gripper's region
        assert cfg.regions[i].signed_distance(cfg.start[i][:2]) <= 1e-9, f"start {i} outside region {i}"


def _feature_edges(mesh, angle=math.radians(30)):
    """Segments of the mesh's sharp edges (dihedral angle above ``angle``): the rims."""
    sharp = mesh.face_adjacency_angles > angle
    e = mesh.face_adjacency_edges[sharp]
    return mesh.vertices[e[:, 0]], mesh.vertices[e[:, 1]]


def _segment_distance(p, a, b):
    ab = b - a
    t = np.clip(np.einsum("pmi,mi->pm", p[:, None] - a[None], ab) / np.sum(ab * ab, axis=1), 0, 1)
    return np.linalg.norm(p[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1).min(axis=1)


@pytest.mark.parametrize("name", BUNDLED)
def test_builds_at_10mm_and_nodes_lie_near_rims(built, name):
    t, d = built(name)
    assert d.n_nodes > 50 and d.n_edges > d.n_nodes / 2
    # every node is within reach (+ one step) of a sharp edge of the mesh
    a, b = _feature_edges(t.mesh.mesh)
    dist = _segment_distance(d.positions, a, b)
    reach = t.config.gripper.reach()
    assert dist.max() <= reach + STEP + 1e-9
    # the default start grasps snap to nodes inside their regions
    for i, p in t.start_points().items():
        n = d.nearest_node(p)
        assert t.config.regions[i].contains(d.grasp_points[n]), f"{name}: start {i} snaps outside region {i}"
        assert np.linalg.norm(d.grasp_points[n] - p) < 2 * STEP


def _in_rect(xy, x0, y0, x1, y1):
    return (xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)


def _in_l_plate(xy):
    """Material of the bundled L plate (independent of the mesh): the L minus the 40 mm hole (m)."""
    in_l = _in_rect(xy, -0.06, -0.06, 0.24, 0.06) | _in_rect(xy, -0.06, -0.06, 0.06, 0.24)
    return in_l & (np.linalg.norm(xy, axis=1) > 0.040)


@pytest.mark.parametrize("name, material", [
    ("paper_tray", lambda xy: _in_rect(xy, -0.136, -0.1, 0.164, 0.1)),
    ("paper_tray_tall", lambda xy: _in_rect(xy, -0.136, -0.1, 0.164, 0.1)),
    ("l_plate", _in_l_plate),
])
def test_plate_arcs_point_out_over_the_rim(built, name, material):
    """For a flat plate, at the middle of every arc the palm's centre line is off the plate."""
    t, d = built(name)
    x = approach_direction(d.normals, arc_middle(d.arc_start, d.arc_end))
    palm = next(b for b in t.config.gripper.boxes if b.name == "palm")
    near, far = palm.center[0] - palm.size[0] / 2, palm.center[0] + palm.size[0] / 2
    for s in np.linspace(near, far, 5):
        q = d.positions[:, :2] + s * x[:, :2]
        assert not material(q).any(), f"{name}: palm over the plate at {s * 1000:g} mm"


def test_walled_tray_nodes_are_on_the_inner_wall_faces_below_the_rim(built):
    t, d = built("pybullet_tray")
    top = t.mesh.bounds[1, 2]
    # the walls lean outwards: their inner faces look inwards and up (normal z about 0.54)
    assert np.all(d.normals[:, 2] > 0.5) and np.all(d.normals[:, 2] < 0.6)
    assert np.all(d.positions[:, 2] > top - 0.035) and np.all(d.positions[:, 2] < top)
    # the pinch is across a 10 mm wall
    assert np.all((d.widths > 0.009) & (d.widths < 0.011))
    # the gripper comes from above the rim
    x = approach_direction(d.normals, arc_middle(d.arc_start, d.arc_end))
    assert np.all(x[:, 2] > 0.5)
    # the two grasp regions are the two x walls, one component each
    sp = t.start_points()
    n1, n2 = d.nearest_node(sp[1]), d.nearest_node(sp[2])
    assert d.component[n1] != d.component[n2]
    assert d.normals[n1, 0] > 0.8 and d.normals[n2, 0] < -0.8
    for n in (n1, n2):
        comp = d.component == d.component[n]
        assert np.ptp(d.positions[comp, 1]) > 0.5  # the whole wall, y -0.27..0.29 m


def test_corner_points_carry_two_arcs(built):
    _, d = built("paper_tray")
    u, c = np.unique(d.point, return_counts=True)
    multi = u[c == 2]
    assert len(multi) >= 4
    # the two-arc points are near the corners
    p = d.positions[np.isin(d.point, multi)]
    corners = np.array([[-0.136, -0.1], [-0.136, 0.1], [0.164, -0.1], [0.164, 0.1]])
    assert np.linalg.norm(p[:, None, :2] - corners[None], axis=-1).min(axis=1).max() < 0.06


def _narrow_gripper(tmp_path: Path, max_opening: float) -> Path:
    data = yaml.safe_load((bundled_dir() / "grippers" / "yumi.yaml").read_text())
    data["name"] = f"narrow{max_opening * 1000:g}"
    data["max_opening"] = max_opening
    p = tmp_path / "narrow.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_tall_tray_needs_a_wider_opening(tmp_path):
    g = _narrow_gripper(tmp_path, 0.010)
    thin = Tray.load("paper_tray", gripper=g)
    assert thin.config.gripper.max_opening == pytest.approx(0.010)
    d = build_dmg(thin, 0.02, math.radians(20))
    assert d.n_nodes > 0
    tall = Tray.load("paper_tray_tall", gripper=g)
    with pytest.raises(EmptyDmgError) as exc:
        build_dmg(tall, 0.02, math.radians(20))
    msg = str(exc.value)
    assert "opens 10 mm" in msg and "15 mm thick" in msg and "max_opening" in msg
    assert "\n" not in msg


# ---------------------------------------------------------------------------- validation
def _paper_yaml() -> dict:
    data = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    data["mesh"] = str(bundled_dir() / "meshes" / "dmg_tray.stl")
    return data


def _write(tmp_path: Path, data: dict, name="tray.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def _key(d: dict, k: str):
    """YAML keys 1 and 2 of regions/start are integers."""
    return int(k) if k.isdigit() and int(k) in d else k


def _set(d: dict, path: str, value):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[_key(d, k)]
    d[_key(d, keys[-1])] = value


@pytest.mark.parametrize("path, value, expect", [
    ("mass", "heavy", "key 'mass' must be a finite number > 0 kg, got 'heavy'"),
    ("mass", -1, "key 'mass' must be a finite number > 0 kg, got -1"),
    ("regions.1.rect", [1, 2, 3], "key 'regions.1.rect': expected a list of 4 finite numbers"),
    ("regions.2.rect", [10, 0, 0, 10], "key 'regions.2.rect': expected [xmin, ymin, xmax, ymax]"),
    ("start.2", "middle", "key 'start.2': expected a list of 2 or 3 finite numbers"),
    ("limits.torque", True, "key 'limits.torque': expected a finite number, got True"),
    ("units", "furlong", "key 'units': expected one of m, mm, cm, in"),
    ("gravity", [0, 0, 0], "key 'gravity': expected a non-zero vector"),
    ("dmg.step_mm", "fine", "key 'dmg.step_mm': expected a finite number"),
    ("masss", 1.0, "unknown key 'masss'"),
    ("limits.payload", 1.0, "unknown key 'limits.payload'"),
])
def test_validation_names_the_wrong_key(tmp_path, path, value, expect):
    data = _paper_yaml()
    _set(data, path, value)
    with pytest.raises(ConfigError) as exc:
        load_tray(_write(tmp_path, data))
    assert expect in str(exc.value)
    assert str(tmp_path / "tray.yaml") in str(exc.value)


def test_validation_reports_the_first_wrong_key(tmp_path):
    data = _paper_yaml()
    _set(data, "regions.1.rect", "left")
    _set(data, "limits.torque", "lots")
    with pytest.raises(ConfigError, match=r"'regions\.1\.rect'") as exc:
        load_tray(_write(tmp_path, data))
    assert "limits" not in str(exc.value)


def test_validation_of_missing_pieces(tmp_path):
    data = _paper_yaml()
    del data["mesh"], data["start"][2]
    with pytest.raises(ConfigError, match=r"key 'mesh': .* \(missing\); key 'start.2': .* \(missing\)"):
        load_tray(_write(tmp_path, data))
    data = _paper_yaml()
    data["mesh"] = "nowhere.stl"
    with pytest.raises(ConfigError, match="key 'mesh': file not found"):
        load_tray(_write(tmp_path, data))
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping of keys at the top level"):
        load_tray(tmp_path / "list.yaml")
    (tmp_path / "bad.yaml").write_text("mass: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML at line"):
        load_tray(tmp_path / "bad.yaml")


def test_gripper_validation_names_the_box_key(tmp_path):
    data = yaml.safe_load((bundled_dir() / "grippers" / "yumi.yaml").read_text())
    data["boxes"][2]["size"] = [0.03, 0.06]
    p = tmp_path / "g.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"key 'boxes\.2\.size': expected a list of 3 finite numbers"):
        load_gripper(p)
    data["boxes"][2]["size"] = [0.03, 0.06, 0.07]
    data["max_opening"] = "wide"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"key 'max_opening': expected a finite number, got 'wide'"):
        load_gripper(p)
    # a tray naming a broken gripper says which key of the tray led there
    tray = _paper_yaml()
    tray["gripper"] = str(p)
    with pytest.raises(ConfigError, match=r"key 'gripper': .*'max_opening'"):
        load_tray(_write(tmp_path, tray))
