"""``dmgplan show joints.json --out robot.gif`` and ``dmgplan show plan.json --out plan.rrd [--joints J]``."""

from __future__ import annotations

import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("matplotlib")

from dmgplan_cli.main import app  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.core.jsonio import write_json  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.joints import plan_joints  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory, dmg10):
    d = tmp_path_factory.mktemp("robotviz")
    plan = Planner(Tray.load(), dmg10).plan((0.05, 0.02), 0.25)
    write_json(d / "plan.json", plan)
    write_json(d / "joints.json", plan_joints(plan).to_dict())
    return d


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.slow
def test_robot_gif_draws_both_arms_over_time(files, tmp_path):
    from PIL import Image

    out = tmp_path / "robot.gif"
    r = run("show", files / "joints.json", "--out", out, "--fps", 5)
    assert r.exit_code == 0, r.stderr
    assert "animated" in r.stderr and "(joints)" in r.stderr
    with Image.open(out) as im:
        assert im.n_frames >= 2 and im.size == (600, 500)


def test_rerun_recordings_with_and_without_arms(files, tmp_path):
    pytest.importorskip("rerun")
    a, b = tmp_path / "plan.rrd", tmp_path / "arms.rrd"
    assert run("show", files / "plan.json", "--out", a, "-q").exit_code == 0
    r = run("show", files / "plan.json", "--out", b, "--joints", files / "joints.json")
    assert r.exit_code == 0, r.stderr
    assert "with its arms" in r.stderr
    for p in (a, b):
        assert p.read_bytes()[:4] == b"RRF2"
    assert b.stat().st_size > a.stat().st_size
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_joints_option_needs_an_rrd(files, tmp_path):
    r = run("show", files / "joints.json", "--out", tmp_path / "x.gif", "--joints", files / "joints.json")
    assert r.exit_code == 2 and "--joints goes with --out plan.rrd" in r.stderr
