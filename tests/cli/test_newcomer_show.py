"""``show`` draws every document dmgplan writes (PNG, SVG, PDF), and the figures say what they draw."""

from __future__ import annotations

import json

import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

pytest.importorskip("matplotlib")

COARSE = ["--step", "20", "--angle-step", "20"]


def run(*args, input=None):
    r = CliRunner().invoke(app, [str(a) for a in args], input=input)
    return r.exit_code, r.stdout, r.stderr


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    d = tmp_path_factory.mktemp("docs")
    assert run("simulate", "--com", 0.04, -0.03, "--mass", 0.3, "--samples", 100, "--noise-force", 0.05, "--seed", 1,
               "--out", d / "log.csv", "-q")[0] == 0
    assert run("estimate", d / "log.csv", "--out", d / "estimate.json", "-q")[0] == 0
    assert run("estimate", d / "log.csv", "--series", "--out", d / "series.json", "-q")[0] == 0
    (d / "coms.csv").write_text("x,y\n0.01,0\n0.03,0.01\n3,0\n")
    run("balance", "--com-file", d / "coms.csv", *COARSE, "--out", d / "plans.jsonl", "-q")
    assert run("balance", "--com", 0.05, 0.02, *COARSE, "--out", d / "plan.json", "-q")[0] == 0
    return d


@pytest.mark.parametrize("src, out, kind", [
    ("estimate.json", "e.png", "estimate"), ("series.json", "s.svg", "estimate"), ("plans.jsonl", "b.pdf", "batch"),
    ("plan.json", "p.svg", "plan"), ("plan.json", "p.pdf", "plan"),
])
def test_show_draws_every_document(docs, tmp_path, src, out, kind):
    code, _, err = run("show", docs / src, "--out", tmp_path / out)
    assert code == 0, err
    assert f"({kind})" in err
    head = (tmp_path / out).read_bytes()[:8]
    assert head.startswith({"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF"}[out.rsplit(".", 1)[1]])


def test_same_input_same_svg_bytes(docs, tmp_path):
    for name in ("a.svg", "b.svg"):
        assert run("show", docs / "plan.json", "--out", tmp_path / name, "-q")[0] == 0
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()


def test_show_reads_stdin_and_needs_out_then(docs, tmp_path):
    code, _, err = run("show", "-", "--out", tmp_path / "p.png", input=(docs / "plan.json").read_text())
    assert code == 0, err
    code, _, err = run("show", "-", input=(docs / "plan.json").read_text())
    assert code == 2 and "give --out FILE.png" in err


def test_plan_figure_legend_names_the_outlines_and_joins_the_targets(docs):
    from dmgplan.model.tray import Tray
    from dmgplan.viz.plan import plan_figure

    fig = plan_figure(json.loads((docs / "plan.json").read_text()), Tray.load())
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert "targets joined" in labels
    assert "gripper outline at the start (dashed)" in labels and "gripper outline at the target (solid)" in labels


def test_plan_axes_span_what_is_drawn_and_run_badges_stay_apart(docs, tmp_path):
    from dmgplan.model.tray import Tray
    from dmgplan.viz.plan import BADGE_FRACTIONS, plan_figure

    assert len(set(BADGE_FRACTIONS)) == len(BADGE_FRACTIONS)
    assert run("gait", "--com", 0.04, -0.03, "--mass", 0.2, *COARSE, "--out", tmp_path / "g.json", "-q")[0] == 0
    fig = plan_figure(json.loads((tmp_path / "g.json").read_text()), Tray.load())
    x0, x1 = fig.axes[0].get_xlim()
    assert x1 - x0 < 700  # the 300 mm tray and the grippers' outlines, not the figure's aspect ratio
    assert "plan duration" in fig.axes[0].get_title()


def test_profile_legend_is_beside_the_curves(docs):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from dmgplan.viz.profile import profile_figure

    fig = profile_figure(json.loads((docs / "plan.json").read_text()))

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    for ax in fig.axes[:2]:
        assert ax.get_legend().get_window_extent(r).x0 >= ax.get_window_extent(r).x1  # right of the axes


def test_place_marks_the_cells_off_the_face(tmp_path):
    from dmgplan.model.tray import Tray
    from dmgplan.viz.place import place_figure

    assert run("place", "--size", 0.06, 0.06, 0.08, "--mass", 0.3, "--grid-step", 20, *COARSE[:2],
               "--out", tmp_path / "pl.json", "-q")[0] == 0
    fig = place_figure(json.loads((tmp_path / "pl.json").read_text()), Tray.load())
    assert "off the tray's face" in [p.get_label() for p in fig.axes[0].patches]


def test_gif_reports_the_rate_it_plays_at(docs, tmp_path):
    pytest.importorskip("PIL")
    code, _, err = run("show", docs / "plan.json", "--out", tmp_path / "a.gif", "--max-frames", 5)
    assert code == 0, err
    from PIL import Image

    im = Image.open(tmp_path / "a.gif")
    ms = im.info["duration"]
    assert f"{1000 / ms:.1f} fps" in err


@pytest.fixture(scope="module")
def more(docs):
    """A path, a verify report and a DMG: documents that are not a tray's top view."""
    d = docs
    assert run("build", *COARSE, "--out", d / "d.json", "-q")[0] == 0
    assert run("path", "--dmg", d / "d.json", "--from", 3, "--to", 60, "--object-box", 0.0, -0.09, 0.02, 0.04, 0.04, 0.03,
               "--out", d / "path.json", "-q")[0] == 0
    run("verify", d / "plan.json", "--com", 0.06, 0.02, "--out", d / "verify.json", "-q")  # fails: drawn as failed
    return d


@pytest.mark.parametrize("src, kind", [("path.json", "path"), ("verify.json", "verify"), ("log.csv", "log")])
@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_show_draws_paths_reports_and_logs(more, tmp_path, src, kind, fmt):
    code, _, err = run("show", more / src, "--out", tmp_path / f"f.{fmt}")
    assert code == 0, err
    assert f"({kind})" in err and "Warning" not in err
    assert (tmp_path / f"f.{fmt}").read_bytes().startswith({"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF"}[fmt])


def test_show_draws_joints_as_a_figure(docs, tmp_path):
    pytest.importorskip("pinocchio")
    assert run("joints", docs / "plan.json", "--out", tmp_path / "j.json", "-q")[0] == 0
    for fmt in ("png", "svg", "pdf"):
        code, _, err = run("show", tmp_path / "j.json", "--out", tmp_path / f"j.{fmt}")
        assert code == 0 and "(joints)" in err, err
    from dmgplan.viz.documents import joints_figure

    fig = joints_figure(json.loads((tmp_path / "j.json").read_text()))
    assert [ax.get_ylabel() for ax in fig.axes[:2]] == ["gripper 1's arm: angle (deg)", "gripper 2's arm: angle (deg)"]
    assert len(fig.axes[0].get_legend().get_texts()) == 7  # YuMi's seven joints per arm


def test_a_path_is_a_document_with_its_tray(more):
    doc = json.loads((more / "path.json").read_text())
    assert doc["schema"] == "dmgplan.path/1" and doc["tray"]["name"] == "paper_tray"
    assert run("validate", more / "path.json")[0] == 0
    from dmgplan.model.tray import Tray
    from dmgplan.viz.documents import path_figure

    fig = path_figure(doc, Tray.load())
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert f"start: node {doc['nodes'][0]}" in labels and f"goal: node {doc['nodes'][-1]}" in labels


def test_show_names_what_it_draws_for_an_unknown_document(tmp_path):
    (tmp_path / "x.json").write_text('{"schema": "someone.else/1"}')
    code, _, err = run("show", tmp_path / "x.json")
    assert code == 2 and "cannot draw a document of schema 'someone.else/1'" in err and "verify" in err
