"""Figures (dmgplan.viz, ``dmgplan show``): valid, deterministic PNGs whose content follows the input."""

from __future__ import annotations

import builtins
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from support import AUTHORS_DMG, DMGPLAN
from typer.testing import CliRunner

from dmgplan import viz
from dmgplan.core.jsonio import read_json, write_json
from dmgplan.dmg.authors import load_authors_dmg
from dmgplan.errors import InputError
from dmgplan.geometry.frames import approach_direction
from dmgplan.model.gripper import Limits
from dmgplan.model.objects import box_object
from dmgplan.model.tray import Tray
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner

pytest.importorskip("matplotlib")

REF = AUTHORS_DMG
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory, dmg10):
    """A 10 mm / 10 deg DMG of the paper tray and plans: two COMs, one with an object, one over a limit."""
    d = tmp_path_factory.mktemp("viz")
    tray = Tray.load()
    dmg = dmg10
    dmg.save(d / "dmg.json")
    pl = Planner(tray, dmg)
    write_json(d / "a.json", pl.plan((0.05, 0.03), 0.25))
    write_json(d / "b.json", pl.plan((-0.04, -0.05), 0.3))
    obj = box_object((0.0, 0.05, 0.03), (0.04, 0.04, 0.05), 0.2, name="cup")  # clear of every grasp
    write_json(d / "obj.json", Planner(tray, dmg, [obj]).plan(None))
    light = Tray.load()
    light.config.limits = Limits(force=2.0, torque=0.3)  # a light arm: the plan exceeds its payload
    write_json(d / "over.json", Planner(light, dmg, options=PlanOptions()).plan((0.05, 0.03), 0.25))
    return {"dir": d, "tray": tray, "dmg": dmg, **{k: d / f"{k}.json" for k in ("a", "b", "obj", "over")},
            "dmg_json": d / "dmg.json"}


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def png_dims(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and data[12:16] == b"IHDR"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def check_png(path: Path, min_kb: float = 5, max_kb: float = 3000) -> np.ndarray:
    """A valid PNG of sensible size, readable; returns its pixels (H, W, C) in [0, 1]."""
    from matplotlib.image import imread

    assert path.is_file()
    size = path.stat().st_size
    assert min_kb * 1024 < size < max_kb * 1024, size
    w, h = png_dims(path)
    assert 600 <= w <= 2500 and 500 <= h <= 2500, (w, h)
    img = imread(path)
    assert img.shape[:2] == (h, w)
    assert img.std() > 0.05    # not a blank image
    return img


def one_error_line(r, code=2) -> str:
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr + r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: "), lines
    return lines[0]


# ---------------------------------------------------------------------------- the three figures
@pytest.fixture(scope="module")
def pngs(files):
    """Every figure drawn through the CLI: each input twice (a, a2), and a second plan (b)."""
    d = files["dir"]
    out, logs = {}, {}
    for kind, extra, srcs in (("dmg", [], {"a": files["dmg_json"]}), ("plan", [], {"a": files["a"], "b": files["b"]}),
                              ("profile", ["--profile"], {"a": files["a"], "b": files["b"]})):
        for name, src in srcs.items():
            for rep in ("", "2") if name == "a" else ("",):
                path = d / f"{kind}_{name}{rep}.png"
                r = run("show", src, "--out", path, *extra)
                assert r.exit_code == 0, r.stderr
                out[f"{kind}_{name}{rep}"], logs[f"{kind}_{name}{rep}"] = path, r.stderr
    return out, logs


def test_show_writes_valid_pngs(pngs):
    out, logs = pngs
    for path in out.values():
        check_png(path)
        assert png_dims(path)[0] == 7 * viz.DPI    # 7 inches at 150 dpi
    assert "(dmg)" in logs["dmg_a"] and "1050 x" in logs["dmg_a"]
    assert "(plan)" in logs["plan_a"] and "(profile)" in logs["profile_a"]


def test_same_input_same_bytes(pngs):
    out, _ = pngs
    for kind in ("dmg", "plan", "profile"):
        a, a2 = out[f"{kind}_a"].read_bytes(), out[f"{kind}_a2"].read_bytes()
        assert a == a2, kind
        # no time stamp and no software entry in the PNG's chunks
        assert b"tIME" not in a and b"Software" not in a


def _mean_diff(p: Path, q: Path) -> float:
    from matplotlib.image import imread

    a, b = imread(p), imread(q)
    assert a.shape == b.shape
    return float(np.abs(a[..., :3] - b[..., :3]).mean())


def test_content_changes_with_the_plan(pngs):
    out, _ = pngs
    for kind in ("plan", "profile"):
        d = _mean_diff(out[f"{kind}_a"], out[f"{kind}_b"])
        assert d > 0.002, (kind, d)
        assert _mean_diff(out[f"{kind}_a"], out[f"{kind}_a2"]) == 0.0


def test_dmg_figure_changes_with_the_dmg(files, pngs, tmp_path):
    ref = load_authors_dmg(REF)
    viz.save_png(viz.dmg_figure(ref, files["tray"]), tmp_path / "ref.png")
    assert _mean_diff(tmp_path / "ref.png", pngs[0]["dmg_a"]) > 0.002


# ---------------------------------------------------------------------------- what is drawn
def _new_axes():
    fig, ax = viz.new_figure(6, 5)
    return fig, ax


def test_plan_paths_numbered_in_execution_order(files):
    plan = read_json(files["a"])
    fig, ax = _new_axes()
    viz.draw_plan(ax, plan, files["tray"])
    texts = [t.get_text() for t in ax.texts]
    assert [t for t in texts if t.isdigit()] == [str(k) for k in range(1, len(plan["paths"]) + 1)]
    labels = [ln.get_label() for ln in ax.get_lines()]
    for k, p in enumerate(plan["paths"], start=1):
        lab = next(lb for lb in labels if lb.startswith(f"{viz.plan._ordinal(k)}: gripper {p['gripper']}"))
        line = next(ln for ln in ax.get_lines() if ln.get_label() == lab)
        np.testing.assert_allclose(np.c_[line.get_xdata(), line.get_ydata()],
                                   np.asarray(p["positions"])[:, :2] * 1e3)
    assert any(lb.startswith("COM (50.0, 30.0) mm") for lb in labels)
    assert sum(lb.startswith("start of gripper") for lb in labels) == 2
    assert sum(lb.startswith("target of gripper") for lb in labels) == 2
    # regions and gripper footprints are patches: 2 regions + 4 grasps x 4 boxes
    assert len(ax.patches) == 2 + 4 * len(files["tray"].config.gripper.boxes)


def test_plan_objects_and_penalised_edges(files):
    plan = read_json(files["obj"])
    fig, ax = _new_axes()
    viz.draw_plan(ax, plan, files["tray"])
    labels = [p.get_label() for p in ax.patches]
    assert any(lb.startswith("object cup, 0.2 kg") for lb in labels)
    cup = next(p for p in ax.patches if p.get_label().startswith("object cup"))
    xy = cup.get_xy()[:, :2]
    np.testing.assert_allclose(xy.min(axis=0), [-20, 30], atol=1e-9)
    np.testing.assert_allclose(xy.max(axis=0), [20, 70], atol=1e-9)
    # a plan whose path is penalised gets red segments labelled once
    pen = dict(plan)
    p0 = dict(pen["paths"][0])
    if len(p0["nodes"]) < 2:
        p0 = dict(pen["paths"][1])
    assert len(p0["nodes"]) >= 2
    p0["penalised_edges"] = [{"edge": 0, "u": p0["nodes"][0], "v": p0["nodes"][1], "obstacles": ["cup"]}]
    pen["paths"] = [p0] + [q for q in pen["paths"] if q["gripper"] != p0["gripper"]]
    fig, ax = _new_axes()
    viz.draw_plan(ax, pen, files["tray"])
    red = [ln for ln in ax.get_lines() if ln.get_label().startswith("penalised edge")]
    assert len(red) == 1 and red[0].get_color() == viz.theme.PENALISED_COLOR


def test_profile_marks_violations(files):
    over = read_json(files["over"])
    assert over["limit_violations"], "the light-arm plan should exceed the 2 N limit"
    fig, axes = viz.new_figure(7, 5, nrows=2, sharex=True)
    viz.draw_profile(axes, over)
    crosses = [ln for ln in axes[0].get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1
    f = np.asarray(over["wrench_profile"]["force_N"])
    assert len(crosses[0].get_xdata()) == int((f > 2.0).sum())
    assert np.all(crosses[0].get_ydata() > 2.0)
    limit = [ln for ln in axes[0].get_lines() if ln.get_label().startswith("payload limit")]
    assert limit and np.allclose(limit[0].get_ydata(), 2.0)
    assert axes[0].get_ylabel() == "force per arm (N)" and axes[1].get_ylabel() == "torque per arm (N m)"
    assert axes[1].get_xlabel() == "t (s)"
    # a plan within its limits has no crosses
    fig, axes = viz.new_figure(7, 5, nrows=2, sharex=True)
    viz.draw_profile(axes, read_json(files["a"]))
    assert not [ln for ax in axes for ln in ax.get_lines() if ln.get_marker() == "x"]


def test_fans_follow_the_angle_convention(files):
    dmg = files["dmg"]
    half = dmg.meta["resolution"]["angle_step_rad"] / 2
    for i in (0, dmg.n_nodes // 2, dmg.n_nodes - 1):
        (poly,) = viz.fan_polygons(dmg, 0.004, [i])
        np.testing.assert_allclose(poly[0], dmg.positions[i, :2])
        d = poly[1:] - poly[0]
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 0.004)
        # top face (n = +z): the gripper x axis is at angle theta from tray +x
        ang = np.arctan2(d[:, 1], d[:, 0])
        assert math.isclose(np.mod(ang[0] - (dmg.arc_start[i] - half), 2 * np.pi), 0, abs_tol=1e-9) or \
            math.isclose(np.mod(ang[0] - (dmg.arc_start[i] - half), 2 * np.pi), 2 * np.pi, abs_tol=1e-9)
    # the authors' DMG is on the bottom face (n = -z): directions come from approach_direction
    ref = load_authors_dmg(REF)
    (poly,) = viz.fan_polygons(ref, 0.01, [ref.node_id("75:0")])
    mid = poly[1:].mean(axis=0) - poly[0]
    expect = approach_direction(ref.normals[ref.node_id("75:0")], ref.arc_start[ref.node_id("75:0")])[:2]
    assert np.dot(mid / np.linalg.norm(mid), expect / np.linalg.norm(expect)) > 0.99
    assert expect[0] < -0.99    # the authors' angle 0: out over the left edge (-x)


def test_fan_subsampling_on_fine_dmgs(files):
    dmg = files["dmg"]
    idx = viz.fan_nodes(dmg, 0.012)
    assert 0 < len(idx) < dmg.n_nodes
    pts = dmg.positions[idx, :2]
    # one contact point per 24 mm cell
    cells = {tuple(c) for c in np.floor(pts / 0.024).astype(int)}
    assert len(cells) == len(set(dmg.point[idx].tolist()))


def test_tray_outline_is_the_plate_rectangle(files):
    tris, seg = viz.tray_outline(files["tray"])
    np.testing.assert_allclose(seg.reshape(-1, 2).min(axis=0), [-0.136, -0.1], atol=1e-9)
    np.testing.assert_allclose(seg.reshape(-1, 2).max(axis=0), [0.164, 0.1], atol=1e-9)
    u, v = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    assert math.isclose(area, 0.3 * 0.2, rel_tol=1e-9)


# ---------------------------------------------------------------------------- errors
def test_without_matplotlib_cli(monkeypatch, files, tmp_path):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)     # import matplotlib -> ImportError
    r = run("show", files["a"], "--out", tmp_path / "x.png")
    line = one_error_line(r, 2)
    assert "dmgplan[viz]" in line and "matplotlib" in line
    assert not (tmp_path / "x.png").exists()


def test_without_matplotlib_library(monkeypatch):
    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(InputError, match=r"pip install 'dmgplan\[viz\]'"):
        viz.require_matplotlib()


def test_show_errors(files, tmp_path):
    write_json(tmp_path / "other.json", {"schema": "something/1"})
    assert "schema 'something/1'" in one_error_line(run("show", tmp_path / "other.json", "--out", tmp_path / "o.png"))
    assert "PNG" in one_error_line(run("show", files["a"], "--out", tmp_path / "o.jpg"))
    assert "DMG" in one_error_line(run("show", files["dmg_json"], "--profile", "--out", tmp_path / "o.png"))
    assert "not found" in one_error_line(run("show", tmp_path / "missing.json", "--out", tmp_path / "o.png"))
    assert "does not exist" in one_error_line(run("show", files["a"], "--out", tmp_path / "no" / "o.png"))
    bad = read_json(files["a"])
    del bad["targets"]
    write_json(tmp_path / "bad.json", bad)
    assert "'targets'" in one_error_line(run("show", tmp_path / "bad.json", "--out", tmp_path / "o.png"))


def test_missing_tray_draws_without_outline(files, tmp_path):
    plan = read_json(files["a"])
    plan["tray"] = {"name": "no_such_tray", "config": str(tmp_path / "gone.yaml")}
    write_json(tmp_path / "p.json", plan)
    r = run("show", tmp_path / "p.json", "--out", tmp_path / "p.png")
    assert r.exit_code == 0, r.stderr
    assert "warning: cannot find the tray" in r.stderr
    check_png(tmp_path / "p.png")
    # --tray gives it back
    r = run("show", tmp_path / "p.json", "--out", tmp_path / "q.png", "--tray", "paper_tray", "-q")
    assert r.exit_code == 0 and r.stderr == ""
    assert _mean_diff(tmp_path / "p.png", tmp_path / "q.png") > 0.002


def test_default_out_name(files, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run("show", files["a"], "--profile", "-q").exit_code == 0
    assert (tmp_path / "a.profile.png").is_file()


def test_show_subprocess(files, pngs, tmp_path):
    cmd = [DMGPLAN, "show", str(files["b"]),
           "--out", str(tmp_path / "b.png")]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    # the same bytes as in-process
    assert (tmp_path / "b.png").read_bytes() == pngs[0]["plan_b"].read_bytes()
    assert "(plan)" in res.stderr
