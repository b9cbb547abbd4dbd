"""Animations of plans and gaits (dmgplan.viz.animate, ``dmgplan show PLAN --out plan.gif``).

The poses drawn are read back from the figure's artists and compared with the test's own
interpolation of the plan's trajectory samples.
"""

from __future__ import annotations

import io
import math
import shutil

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

pytest.importorskip("matplotlib")
from PIL import Image  # noqa: E402 - a matplotlib dependency

from dmgplan.core.jsonio import write_json  # noqa: E402
from dmgplan.errors import InputError  # noqa: E402
from dmgplan.gait.options import GaitOptions  # noqa: E402
from dmgplan.gait.planner import GaitPlanner  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.viz import animate  # noqa: E402
from dmgplan.viz.plan import gripper_footprint  # noqa: E402


@pytest.fixture(scope="module")
def docs(tmp_path_factory, dmg10):
    d = tmp_path_factory.mktemp("anim")
    tray = Tray.load()
    plan = Planner(tray, dmg10).plan((0.05, 0.03), 0.25)
    gait = GaitPlanner(tray, dmg10, options=GaitOptions(mode="force", goal="targets")).plan([-0.03, 0.03], 0.35)
    write_json(d / "plan.json", plan)
    write_json(d / "gait.json", gait)
    dmg10.save(d / "dmg.json")
    return {"dir": d, "tray": tray, "plan": plan, "gait": gait}


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def gif_frames(path) -> tuple[list[np.ndarray], list[int]]:
    im = Image.open(path)
    frames, durations = [], []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB")))
        durations.append(im.info["duration"])
    return frames, durations


def expected_poses(plan, t):
    """The test's own reading of the trajectory: both grippers' poses at every sample (the moving one from
    the sample, the other carried forward from its start), then linear interpolation at time ``t``."""
    samples = plan["trajectory"]["samples"]
    ts = np.array([s["t"] for s in samples])
    pos = np.zeros((len(ts), 2, 3))
    ang = np.zeros((len(ts), 2))
    last = {g: (np.array(plan["start"][str(g)]["position"]), plan["start"][str(g)]["angle"]) for g in (1, 2)}
    for i, s in enumerate(samples):
        last[s["gripper"]] = (np.array(s["position"]), s["angle"])
        for g in (1, 2):
            pos[i, g - 1], ang[i, g - 1] = last[g]
    ang = np.unwrap(ang, axis=0)
    p = np.array([[np.interp(t, ts, pos[:, g, c]) for c in range(3)] for g in range(2)])
    a = np.array([np.interp(t, ts, ang[:, g]) for g in range(2)])
    return p, a


def _sorted(xy: np.ndarray) -> np.ndarray:
    r = np.round(xy, 4)
    return r[np.lexsort((r[:, 1], r[:, 0]))]


# ---------------------------------------------------------------------------- timing
def test_frame_times_by_hand():
    np.testing.assert_allclose(animate.frame_times(2.8, 20, 400), np.arange(57) * 0.05, atol=1e-12)
    np.testing.assert_allclose(animate.frame_times(2.8, 20, 8), np.linspace(0, 2.8, 8))
    assert animate.frame_times(0.0).tolist() == [0.0]
    for fps, mx in ((0, 10), (20, 1), (20, 2.5)):
        with pytest.raises(InputError):
            animate.frame_times(1.0, fps, mx)


def test_poses_at_interpolates_and_unwraps_by_hand():
    plan = {"schema": "dmgplan.plan/1", "com": [0, 0, 0], "targets": {}, "paths": [],
            "start": {"1": {"position": [0, 0, 0], "normal": [0, 0, 1], "angle": 0.0},
                      "2": {"position": [1, 0, 0], "normal": [0, 0, 1], "angle": 3.0}},
            "trajectory": {"samples": [
                {"t": 0.0, "gripper": 1, "position": [0, 0, 0], "angle": 0.0},
                {"t": 1.0, "gripper": 1, "position": [0.1, 0, 0], "angle": 0.0},
                {"t": 2.0, "gripper": 2, "position": [1, 0, 0], "angle": 3.2 - 2 * math.pi}]}}  # turns 3.0 -> 3.2
    tr = animate.plan_track(plan)
    P, N, A = animate.poses_at(tr, 0.5)
    np.testing.assert_allclose(P, [[0.05, 0, 0], [1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(A, [0.0, 3.0], atol=1e-15)
    P, N, A = animate.poses_at(tr, 1.5)      # gripper 1 has stopped; gripper 2 is half-way through its turn
    np.testing.assert_allclose(P[0], [0.1, 0, 0], atol=1e-15)
    assert A[1] == pytest.approx(3.1) and N[1].tolist() == [0, 0, 1]
    assert animate.poses_at(tr, 9.0)[2][1] == pytest.approx(3.2)


# ---------------------------------------------------------------------------- files
def test_gif_frame_count_size_and_playback(docs):
    out = docs["dir"] / "p.gif"
    r = run("show", docs["dir"] / "plan.json", "--out", out, "--fps", "10")
    assert r.exit_code == 0, r.output
    dur = docs["plan"]["trajectory"]["duration_s"]
    n = math.floor(dur * 10 + 1e-9) + 1
    frames, durations = gif_frames(out)
    assert len(frames) == n and f"{n} frames" in r.stderr
    h, w = frames[0].shape[:2]
    assert w >= 480 and (w, h) == (round(animate.FIGURE_SIZE[0] * 150), round(animate.FIGURE_SIZE[1] * 150))
    assert set(durations) == {round(1000 * dur / (n - 1))}      # played back in plan time
    r = run("show", docs["dir"] / "plan.json", "--out", docs["dir"] / "few.gif", "--max-frames", "7", "-q")
    assert r.exit_code == 0 and len(gif_frames(docs["dir"] / "few.gif")[0]) == 7


def test_same_plan_same_bytes(docs):
    a, b = docs["dir"] / "a.gif", docs["dir"] / "b.gif"
    for p in (a, b):
        assert run("show", docs["dir"] / "plan.json", "--out", p, "--max-frames", "12", "-q").exit_code == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_with_ffmpeg_is_deterministic(docs):
    a, b = docs["dir"] / "a.mp4", docs["dir"] / "b.mp4"
    for p in (a, b):
        r = run("show", docs["dir"] / "plan.json", "--out", p, "--max-frames", "12", "-q")
        assert r.exit_code == 0, r.output
    data = a.read_bytes()
    assert data[4:8] == b"ftyp" and data == b.read_bytes()


def test_gait_animates(docs):
    out = docs["dir"] / "g.gif"
    r = run("show", docs["dir"] / "gait.json", "--out", out, "--max-frames", "30")
    assert r.exit_code == 0, r.output
    assert "(gait)" in r.stderr and len(gif_frames(out)[0]) == 30


# ---------------------------------------------------------------------------- what the frames show
@pytest.mark.parametrize("which", ["plan", "gait"])
def test_drawn_grippers_are_at_the_interpolated_poses(docs, which):
    plan, tray = docs[which], docs["tray"]
    seen = 0
    for t, _, af in animate.iter_frames(plan, tray, fps=5):
        P, A = expected_poses(plan, t)
        for g in (1, 2):
            x, y = af.marker[g].get_data()
            np.testing.assert_allclose([x[0], y[0]], P[g - 1, :2] * 1e3, atol=1e-9)
            trail = np.asarray(af.trail[g].get_xydata())
            np.testing.assert_allclose(trail[-1], P[g - 1, :2] * 1e3, atol=1e-9)
            width = 2 * np.dot(np.subtract(plan["start"][str(g)]["position"], plan["start"][str(g)]["grasp_point"]),
                               plan["start"][str(g)]["normal"])
            body = gripper_footprint(tray, P[g - 1], plan["start"][str(g)]["normal"], A[g - 1], width)
            assert len(body) == len(af.bodies[g])
            for poly, patch in zip(body, af.bodies[g]):   # the same corners (a hull may start at another one)
                drawn = np.asarray(patch.get_xy())[: len(poly)]
                np.testing.assert_allclose(_sorted(drawn), _sorted(poly * 1e3), atol=1e-6)
        for c in af.cursors:
            assert c.get_xdata()[0] == pytest.approx(t)
        seen += 1
    assert seen == math.floor(plan["trajectory"]["duration_s"] * 5 + 1e-9) + 1


def test_consecutive_frames_differ_while_a_gripper_moves(docs):
    plan, tray = docs["plan"], docs["tray"]
    prev = None
    moved_pairs = 0
    for t, rgb, af in animate.iter_frames(plan, tray, fps=10):
        fig_h = rgb.shape[0]
        box = af.top.get_window_extent()                      # the top view, less the time label
        label = af.title.get_window_extent()
        view = rgb[int(fig_h - box.y1):int(fig_h - box.y0), int(box.x0):int(box.x1)].copy()
        view[: int(box.y1 - label.y0) + 2, : int(label.x1 - box.x0) + 2] = 0
        P, A = expected_poses(plan, t)
        if prev is not None:
            moved = np.abs(P - prev[1]).max() > 5e-4 or np.abs(A - prev[2]).max() > math.radians(1)
            if moved:
                moved_pairs += 1
                assert np.any(view != prev[0]), f"frame at t = {t:.2f} s shows no motion"
        prev = (view, P, A)
    assert moved_pairs >= 10


# ---------------------------------------------------------------------------- errors
def test_animation_errors_one_line(docs, monkeypatch):
    d = docs["dir"]
    for args, phrase in (
        (["show", d / "dmg.json", "--out", d / "x.gif"], "no motion"),
        (["show", d / "plan.json", "--out", d / "x.gif", "--fps", "0"], "frames per second"),
        (["show", d / "plan.json", "--out", d / "x.gif", "--max-frames", "1"], "frames"),
        (["show", d / "plan.json", "--out", d / "x.gif", "--profile"], "--profile"),
    ):
        r = run(*args)
        assert r.exit_code == 2, r.output
        assert r.stderr.startswith("dmgplan: error:") and phrase in r.stderr and r.stderr.count("\n") == 1
    monkeypatch.setattr(animate.shutil, "which", lambda name: None)
    r = run("show", d / "plan.json", "--out", d / "x.mp4")
    assert r.exit_code == 2 and "ffmpeg" in r.stderr
    assert not (d / "x.gif").exists() and not (d / "x.mp4").exists()


def test_gif_bytes_single_palette_round_trip():
    rng = np.random.default_rng(0)
    frames = [np.full((20, 30, 3), c, np.uint8) for c in (0, 128, 255)]
    frames[1][5:10, 5:10] = rng.integers(0, 255, 3, dtype=np.uint8)
    im = Image.open(io.BytesIO(animate.gif_bytes(frames, 0.1)))
    assert im.n_frames == 3 and im.info["duration"] == 100
    im.seek(1)
    np.testing.assert_array_equal(np.asarray(im.convert("RGB"))[0, 0], [128, 128, 128])
