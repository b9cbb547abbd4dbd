"""Tray and gripper YAML configs (dmgplan.model.config): bundled files, regions, validation messages."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from support import MESHES

from dmgplan.errors import ConfigError, InputError
from dmgplan.geometry.polygons import Region
from dmgplan.model.config import STANDARD_GRAVITY, load_tray, tray_from_dict
from dmgplan.model.gripper import GripperModel, load_gripper
from dmgplan.model.reader import bundled_dir

PAPER_STL = MESHES / "dmg_tray.stl"


@pytest.fixture
def paper_dict():
    """The bundled paper tray's YAML content, with an absolute mesh path."""
    d = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    d["mesh"] = str(PAPER_STL)
    return d


def _write(tmp_path, d, name="tray.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d))
    return p


def _err(tmp_path, d) -> str:
    with pytest.raises(ConfigError) as exc:
        load_tray(_write(tmp_path, d))
    msg = str(exc.value)
    assert "\n" not in msg
    assert isinstance(exc.value, InputError) and exc.value.exit_code == 2
    return msg


# ---------------------------------------------------------------------- bundled trays
def test_paper_tray_values():
    cfg = load_tray("paper_tray")
    assert cfg.name == "paper_tray"
    assert cfg.mesh_path.name == "dmg_tray.stl" and cfg.mesh_path.is_file()
    assert cfg.units == "mm" and cfg.scale == 1.0
    assert cfg.mass == pytest.approx(0.186)
    assert np.allclose(cfg.gravity, [0, 0, -9.80665])
    # regions in metres: the two 35 mm bands along the short edges
    assert np.allclose(cfg.regions[1].bounds, [-0.136, -0.1, -0.101, 0.1])
    assert np.allclose(cfg.regions[2].bounds, [0.129, -0.1, 0.164, 0.1])
    assert np.allclose(cfg.start[1], [-0.126, 0.0]) and np.allclose(cfg.start[2], [0.154, 0.0])
    # payload_kg 0.5 -> 0.5 kg * g0 = 4.903325 N
    assert cfg.limits.force == pytest.approx(4.903325, abs=1e-12)
    assert cfg.limits.torque == pytest.approx(0.3)
    assert cfg.gripper.name == "yumi"
    assert cfg.dmg == {"step": pytest.approx(0.005), "angle_step": pytest.approx(math.radians(5))}
    assert cfg.weight == pytest.approx(0.186 * 9.80665)
    assert np.array_equal(cfg.mesh_transform, np.eye(4))
    assert load_tray(None).name == "paper_tray"  # the default


def test_tall_tray_values():
    cfg = load_tray("paper_tray_tall")
    assert cfg.mesh_path.name == "dmg_tray_tall.stl"
    assert cfg.mass == pytest.approx(0.54)
    assert cfg.limits.force == pytest.approx(0.5 * STANDARD_GRAVITY)


@pytest.mark.parametrize("path", sorted(bundled_dir().glob("*.yaml")), ids=lambda p: p.stem)
def test_every_bundled_tray_loads(path):
    cfg = load_tray(path.stem)
    assert cfg.mesh_path.is_file()
    assert cfg.mass > 0 and cfg.limits.force > 0 and cfg.limits.torque > 0
    for i in (1, 2):
        assert cfg.regions[i].polygon.shape[1] == 2
    # start grasps inside (or on) their own region
    for i in (1, 2):
        assert cfg.regions[i].contains(cfg.start[i][:2])


def test_yumi_gripper_by_hand():
    g = load_gripper("yumi")
    assert g.max_opening == pytest.approx(0.05) and g.finger_length == pytest.approx(0.04)
    assert g.clearance == pytest.approx(1e-4) and g.symmetric
    assert [b.name for b in g.boxes] == ["finger1", "finger2", "palm", "body"]
    assert g.reach() == pytest.approx(0.050 - 0.015)  # palm near face
    assert g.opening_for(0.005) == pytest.approx(0.0052)
    boxes = {name: (c, s) for name, c, s in g.boxes_at(0.005)}
    # finger 1 pad at z = clearance above the contact: centre 0.004 + 0.0001
    assert np.allclose(boxes["finger1"][0], [0.015, 0, 0.0041])
    assert boxes["finger1"][0][2] - boxes["finger1"][1][2] / 2 == pytest.approx(1e-4)
    # finger 2 pad at z = -(width + clearance) = -0.0051: centre -0.0051 - 0.004
    assert np.allclose(boxes["finger2"][0], [0.015, 0, -0.0091])
    assert boxes["finger2"][0][2] + boxes["finger2"][1][2] / 2 == pytest.approx(-0.0051)
    # palm and body centred on the pinch mid-plane z = -width / 2
    assert np.allclose(boxes["palm"][0], [0.05, 0, -0.0025])
    assert np.allclose(boxes["body"][0], [0.095, 0, -0.0025])
    assert np.allclose(boxes["palm"][1], [0.03, 0.06, 0.07])
    # a sphere holding everything: the body's far corner
    far = np.array([0.125, 0.025, 0.0025 + 0.025])
    assert g.radius(0.005) == pytest.approx(np.linalg.norm(far))


def test_gripper_in_mm_and_round_trip(tmp_path):
    d = {
        "name": "small", "units": "mm", "max_opening": 20, "finger_length": 30, "clearance": 0.2,
        "boxes": [
            {"name": "f1", "attach": "finger1", "center": [10, 0, 3], "size": [30, 10, 6]},
            {"name": "palm", "attach": "palm", "center": [40, 0, 0], "size": [20, 40, 50]},
        ],
    }
    g = GripperModel.from_dict(d)
    assert g.max_opening == pytest.approx(0.02) and g.clearance == pytest.approx(2e-4)
    assert np.allclose(g.boxes[1].size, [0.02, 0.04, 0.05])
    again = GripperModel.from_dict(g.to_dict())
    assert again.to_dict() == g.to_dict()
    # a tray referring to a gripper file next to it
    (tmp_path / "small.yaml").write_text(yaml.safe_dump(d))
    tray = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    tray["mesh"] = str(PAPER_STL)
    tray["gripper"] = "small.yaml"
    assert load_tray(_write(tmp_path, tray)).gripper.name == "small"


# ---------------------------------------------------------------------- regions
def test_rectangle_region_by_hand():
    r = Region.rectangle(-0.136, -0.1, -0.101, 0.1)
    assert r.is_rectangle
    pts = np.array([
        [-0.12, 0.0],     # inside: nearest side x = -0.136 at 16 mm
        [-0.105, 0.05],   # inside: x = -0.101 at 4 mm
        [-0.09, 0.0],     # outside the x = -0.101 side by 11 mm
        [-0.09, 0.11],    # outside past the corner (-0.101, 0.1): hypot(11, 10) mm
        [-0.136, 0.0],    # on the boundary
        [-0.12, -0.1],    # on the boundary
    ])
    sd = r.signed_distance(pts)
    assert np.allclose(sd, [-0.016, -0.004, 0.011, math.hypot(0.011, 0.01), 0.0, 0.0], atol=1e-12)
    assert r.contains(pts).tolist() == [True, True, False, False, True, True]
    # 3-D points: z is ignored; batch shapes are kept
    assert np.allclose(r.signed_distance(np.array([[[-0.12, 0.0, 5.0]]])), [[-0.016]])


def test_polygon_region_by_hand():
    # an L shape given clockwise: made counter-clockwise on load
    cw = [[0, 0], [0, 2], [1, 2], [1, 1], [2, 1], [2, 0]]
    r = Region.from_polygon(cw)
    p = r.polygon
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    assert area == pytest.approx(3.0)
    assert not r.is_rectangle
    pts = np.array([[0.5, 0.5], [1.5, 1.5], [0.5, 1.5], [1.5, 0.5], [1.2, 1.1], [3.0, 0.5], [1.0, 1.5]])
    assert r.contains(pts).tolist() == [True, False, True, True, False, False, True]
    # (1.5, 1.5) in the notch is 0.5 from both notch sides; (1.2, 1.1) is 0.1 above y = 1;
    # (3, 0.5) is 1 from x = 2; (1, 1.5) lies on the side x = 1
    assert np.allclose(r.signed_distance(pts), [-0.5, 0.5, -0.5, -0.5, 0.1, 1.0, 0.0], atol=1e-12)
    with pytest.raises(ConfigError, match="zero area"):
        Region.from_polygon([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(ConfigError, match="xmin < xmax"):
        Region.rectangle(0, 0, 0, 1)


def test_polygon_region_in_yaml(tmp_path, paper_dict):
    d = copy.deepcopy(paper_dict)
    d["regions"][2] = {"polygon": [[129, -100], [164, -100], [164, 100]]}  # mm
    cfg = load_tray(_write(tmp_path, d))
    assert np.allclose(cfg.regions[2].bounds, [0.129, -0.1, 0.164, 0.1])
    assert cfg.regions[2].contains([0.16, 0.0]) and not cfg.regions[2].contains([0.13, 0.09])


# ---------------------------------------------------------------------- validation messages
@pytest.mark.parametrize(
    "edit, key, expected",
    [
        (lambda d: d.update(mass="heavy"), "mass", "a finite number"),
        (lambda d: d.update(mass=-1), "mass", "must be a finite number > 0 kg, got -1"),
        (lambda d: d.update(mass=True), "mass", "a finite number"),
        (lambda d: d["regions"][1].update(rect=[1, 2, 3]), "regions.1.rect", "a list of 4 finite numbers"),
        (lambda d: d["regions"][1].update(rect="wide"), "regions.1.rect", "a list of 4 finite numbers"),
        (lambda d: d["regions"][1].update(rect=[0, 0, -1, 1]), "regions.1.rect", "xmin < xmax"),
        (lambda d: d["regions"].pop(2), "regions.2", "a region for gripper 2 (rect or polygon) (missing)"),
        (lambda d: d["regions"].update({2: {"polygon": [[0, 0], [1]]}}), "regions.2.polygon", "at least 3 [x, y] points"),
        (lambda d: d["start"].update({1: [1, "a"]}), "start.1", "a list of 2 or 3 finite numbers"),
        (lambda d: d["limits"].update(torque="x"), "limits.torque", "a finite number"),
        (lambda d: d["limits"].update(force=5.0), "limits.force", "either 'force' (N) or 'payload_kg'"),
        (lambda d: d.update(units="furlong"), "units", "one of m, mm, cm, in"),
        (lambda d: d.update(gravity=[0, 0, 0]), "gravity", "a non-zero vector"),
        (lambda d: d.update(limits=3), "limits", "a mapping"),
        (lambda d: d["dmg"].update(step_mm=-5), "dmg.step_mm", "a positive number"),
        (lambda d: d.update(dmg={"step": "5 furlongs"}), "dmg.step", "a positive length with its unit"),
        (lambda d: d.update(dmg={"angle_step": "-5 deg"}), "dmg.angle_step", "a positive angle"),
        (lambda d: d.update(pose={"xyz": [0, 0]}), "pose.xyz", "a list of 3 finite numbers"),
    ],
)
def test_validation_names_the_key_and_the_type(tmp_path, paper_dict, edit, key, expected):
    d = copy.deepcopy(paper_dict)
    edit(d)
    msg = _err(tmp_path, d)
    assert f"key '{key}'" in msg, msg
    assert expected in msg, msg
    assert "tray.yaml" in msg  # names the file


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d.update(masss=0.2), "masss"),
        (lambda d: d["limits"].update(forse=3), "limits.forse"),
        (lambda d: d["regions"][1].update(circle=3), "regions.1.circle"),
        (lambda d: d["regions"].update({3: {"rect": [0, 0, 1, 1]}}), "regions.3"),
    ],
)
def test_unknown_key(tmp_path, paper_dict, edit, key):
    d = copy.deepcopy(paper_dict)
    edit(d)
    msg = _err(tmp_path, d)
    assert f"unknown key '{key}'" in msg and "allowed:" in msg


def test_gripper_validation(tmp_path):
    good = yaml.safe_load((bundled_dir() / "grippers" / "yumi.yaml").read_text())
    for edit, key, expected in [
        (lambda d: d["boxes"][0].update(size=[0.04, 0, 0.008]), "boxes.0.size", "three positive extents"),
        (lambda d: d["boxes"][1].update(attach="thumb"), "boxes.1.attach", "one of finger1, finger2, palm"),
        (lambda d: d.update(boxes=[]), "boxes", "a non-empty list of boxes"),
        (lambda d: d.update(max_opening="wide"), "max_opening", "a finite number"),
        (lambda d: d["boxes"][2].update(colour="red"), "boxes.2.colour", None),
    ]:
        d = copy.deepcopy(good)
        edit(d)
        with pytest.raises(ConfigError) as exc:
            GripperModel.from_dict(d, source="g.yaml")
        msg = str(exc.value)
        assert f"'{key}'" in msg, msg
        if expected:
            assert expected in msg, msg


def test_file_level_errors(tmp_path, paper_dict):
    with pytest.raises(ConfigError, match="no such file or bundled tray: nope"):
        load_tray("nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nmass: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML at line"):
        load_tray(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_tray(lst)
    d = copy.deepcopy(paper_dict)
    d["mesh"] = "missing.stl"
    with pytest.raises(ConfigError, match="key 'mesh': file not found"):
        load_tray(_write(tmp_path, d))
    d = copy.deepcopy(paper_dict)
    d["gripper"] = "no_such_gripper"
    with pytest.raises(ConfigError, match="key 'gripper'"):
        load_tray(_write(tmp_path, d))
    with pytest.raises(ConfigError, match="not a tray config"):
        load_tray(PAPER_STL)


def test_force_in_newtons_and_payload(tmp_path, paper_dict):
    d = copy.deepcopy(paper_dict)
    d["limits"] = {"payload_kg": 1.2, "torque": 0.5}
    assert load_tray(_write(tmp_path, d)).limits.force == pytest.approx(1.2 * 9.80665)
    d["limits"] = {"force": 7.5, "torque": 0.5}
    lim = load_tray(_write(tmp_path, d)).limits
    assert lim.force == 7.5 and lim.to_dict() == {"force_N": 7.5, "torque_Nm": 0.5}


def test_config_lengths_use_the_config_units_not_the_mesh_scale(tmp_path, paper_dict):
    d = copy.deepcopy(paper_dict)
    d["scale"] = 2.0
    d["com"] = [10, 0, 2.5]
    d["pose"] = {"xyz": [100, 0, 0], "rpy": [0, 0, 90]}
    cfg = load_tray(_write(tmp_path, d))
    # config lengths are in mm in the tray frame; `scale` applies to the mesh file only
    assert np.allclose(cfg.com, [0.01, 0, 0.0025])
    assert np.allclose(cfg.start[1], [-0.126, 0.0])
    assert np.allclose(cfg.mesh_transform[:3, 3], [0.1, 0, 0])
    # rpy in degrees: 90 deg about z
    assert np.allclose(cfg.mesh_transform[:2, :2], [[0, -1], [1, 0]], atol=1e-12)


def test_tray_from_dict_with_relative_mesh(paper_dict):
    d = copy.deepcopy(paper_dict)
    d["mesh"] = "meshes/dmg_tray.stl"
    cfg = tray_from_dict(d, "inline", bundled_dir())
    assert cfg.mesh_path == (bundled_dir() / "meshes" / "dmg_tray.stl").resolve()


# ---------------------------------------------------------------------- DMG resolution units
@pytest.mark.parametrize(
    "dmg, step_m, angle_deg",
    [
        ({"step_mm": 5, "angle_step_deg": 5}, 0.005, 5.0),
        ({"step": "5 mm", "angle_step": "5 deg"}, 0.005, 5.0),
        ({"step": "0.5cm", "angle_step": 10}, 0.005, 10.0),
        ({"step": "0.01 m", "angle_step": "0.1745329252 rad"}, 0.01, 10.0),
        ({"step": "0.25 in", "angle_step": "15\u00b0"}, 0.00635, 15.0),
    ],
)
@pytest.mark.parametrize("units", ["mm", "m"])
def test_dmg_resolution_carries_its_own_unit(tmp_path, paper_dict, dmg, step_m, angle_deg, units):
    """The same block means the same resolution whatever the file's units."""
    d = copy.deepcopy(paper_dict)
    d["dmg"] = dmg
    if units == "m":  # the same tray written in metres
        d["units"] = "m"
        d["mesh"] = str(PAPER_STL)
        d["scale"] = 0.001
        d["regions"] = {1: {"rect": [-0.136, -0.1, -0.101, 0.1]}, 2: {"rect": [0.129, -0.1, 0.164, 0.1]}}
        d["start"] = {1: [-0.126, 0.0], 2: [0.154, 0.0]}
    p = tmp_path / "tray.yaml"
    p.write_text(yaml.safe_dump(d))
    cfg = load_tray(p)
    assert cfg.dmg["step"] == pytest.approx(step_m)
    assert cfg.dmg["angle_step"] == pytest.approx(math.radians(angle_deg))


@pytest.mark.parametrize("units", ["mm", "m", None])
def test_a_bare_step_is_refused_with_how_to_write_it(tmp_path, paper_dict, units):
    d = copy.deepcopy(paper_dict)
    d["dmg"] = {"step": 5, "angle_step": 5}
    if units is None:
        d.pop("units")
    else:
        d["units"] = units
    msg = _err(tmp_path, d)
    assert "key 'dmg.step'" in msg and "bare number" in msg
    assert "step_mm: 5" in msg and "step: 5 mm" in msg  # says how to write it


def test_step_and_step_mm_together_are_refused(tmp_path, paper_dict):
    d = copy.deepcopy(paper_dict)
    d["dmg"] = {"step": "5 mm", "step_mm": 5}
    assert "either 'step' or 'step_mm'" in _err(tmp_path, d)


def test_bundled_configs_name_their_resolution_unit():
    for p in bundled_dir().glob("*.yaml"):
        block = yaml.safe_load(p.read_text()).get("dmg") or {}
        assert not isinstance(block.get("step"), (int, float)), p.name
        assert load_tray(p).dmg["step"] in (pytest.approx(0.005), pytest.approx(0.01))


def test_every_bundled_config_reads_as_pyyamls_own_parser_reads_it():
    from dmgplan.model.reader import load_yaml

    files = sorted(bundled_dir().rglob("*.yaml"))
    assert len(files) >= 4
    for f in files:
        assert load_yaml(f) == yaml.load(f.read_text(), Loader=yaml.SafeLoader), f


def test_a_yaml_error_is_worded_as_pyyamls_own_parser_words_it(tmp_path):
    from dmgplan.model.reader import load_yaml

    f = tmp_path / "bad.yaml"
    f.write_text("mass: 1.0\nregions: {1: [0, 1] 2: [1, 2]}\n")
    with pytest.raises(yaml.YAMLError) as ref:
        yaml.load(f.read_text(), Loader=yaml.SafeLoader)
    with pytest.raises(ConfigError, match="invalid YAML at line 2") as got:
        load_yaml(f)
    assert str(got.value).endswith(str(ref.value.problem))
