"""Slide samples computed on demand (a few edges first, the rest later) equal the whole computation bit for bit."""

from __future__ import annotations

import math

import numpy as np

from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.samples import SlideSamples
from dmgplan.model.tray import Tray

FIELDS = ("points", "normals", "widths", "rotations", "box_lo", "box_hi", "all_lo", "all_hi")


def test_poses_asked_edge_by_edge_are_the_whole_computation():
    tray = Tray.load()
    dmg = build_dmg(tray, step=0.01, angle_step=math.radians(10))
    whole = SlideSamples(dmg, tray.config.gripper)
    ref = {f: getattr(whole, f).copy() for f in FIELDS}
    lazy = SlideSamples(dmg, tray.config.gripper)
    box = Obstacle.box([0.0, -0.09, 0.055], [0.06, 0.06, 0.1])
    rng = np.random.default_rng(2)
    some = rng.choice(dmg.n_edges, size=min(40, dmg.n_edges), replace=False)
    hit_some = lazy.edges_hitting(box, some)
    assert np.array_equal(hit_some, whole.edges_hitting(box, some))
    assert not lazy._index["done"].all()  # only those edges' samples were computed
    for f in FIELDS:
        assert np.array_equal(getattr(lazy, f), ref[f]), f
    assert np.array_equal(lazy.edges_hitting(box), whole.edges_hitting(box))
