"""The run badges of a plan or gait figure never overlap: their rendered circles are measured
(``get_window_extent`` after drawing) on the README's and the tutorial's gaits."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

pytest.importorskip("matplotlib")

GAITS = {
    # README: dmgplan gait --com -0.03 0.03 --mass 0.3 --mode force --compare-plan
    "readme": ["--com", "-0.03", "0.03", "--mass", "0.3", "--mode", "force"],
    # the tutorial's section 5: its first gait case, 0.326 kg at (-35, 14, 30) mm on the paper tray
    "tutorial": None,
}


def _tutorial_args():
    from dmgplan.balance.problem import combined_com
    from dmgplan.model.tray import Tray

    t = Tray.load()
    c = combined_com(t.com, t.config.mass, [0.326], [[-0.035, 0.014, 0.03]])
    return ["--com", f"{c[0]:.5f}", f"{c[1]:.5f}", f"{c[2]:.5f}", "--mass", "0.326", "--mode", "force"]


def _boxes(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from dmgplan.viz.badges import badges_of

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    return [(a.get_text(), a.get_bbox_patch().get_window_extent(r)) for a in badges_of(fig.axes[0])]


def _circles_apart(b1, b2) -> bool:
    """Two badges' circles (inscribed in their boxes) do not meet."""
    c1 = np.array([(b1.x0 + b1.x1) / 2, (b1.y0 + b1.y1) / 2])
    c2 = np.array([(b2.x0 + b2.x1) / 2, (b2.y0 + b2.y1) / 2])
    return np.linalg.norm(c1 - c2) >= max(b1.width, b1.height) / 2 + max(b2.width, b2.height) / 2


@pytest.mark.parametrize("which", sorted(GAITS))
def test_the_gait_figures_badges_do_not_overlap(which, tmp_path):
    from dmgplan.model.tray import Tray
    from dmgplan.viz.plan import plan_figure

    args = GAITS[which] or _tutorial_args()
    r = CliRunner().invoke(app, ["gait", *args, "--out", str(tmp_path / "g.json"), "-q"])
    assert r.exit_code == 0, r.stderr
    gait = json.loads((tmp_path / "g.json").read_text())
    fig = plan_figure(gait, Tray.load())
    boxes = _boxes(fig)
    from dmgplan.io.documents import plan_view

    assert [t for t, _ in boxes] == [str(k) for k in range(1, len(plan_view(gait).paths) + 1)]
    assert len(boxes) >= 5
    hits = [(t1, t2) for (t1, b1), (t2, b2) in itertools.combinations(boxes, 2) if _circles_apart(b1, b2) is False]
    assert not hits, f"badges overlapping: {hits}"
    # and not even their square boxes, with the figure saved as the docs save it
    square = [(t1, t2) for (t1, b1), (t2, b2) in itertools.combinations(boxes, 2)
              if b1.x0 < b2.x1 and b2.x0 < b1.x1 and b1.y0 < b2.y1 and b2.y0 < b1.y1]
    assert not square, f"badge boxes overlapping: {square}"


def test_badges_at_one_point_fan_out_with_leader_lines():
    from matplotlib.figure import Figure

    from dmgplan.viz.badges import add_badge

    fig = Figure(figsize=(4, 4), dpi=100)
    ax = fig.add_subplot()
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    for k in range(12):
        add_badge(ax, (5, 5), str(k + 1), "#1f77b4")
    boxes = _boxes(fig)
    for (_, b1), (_, b2) in itertools.combinations(boxes, 2):
        assert not (b1.x0 < b2.x1 and b2.x0 < b1.x1 and b1.y0 < b2.y1 and b2.y0 < b1.y1)
    assert all(a.arrow_patch is not None for a in fig.axes[0].texts)
