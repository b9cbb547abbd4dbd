"""The planner's ``motion_rank`` hook: rotation directions chosen by a caller's score at nodes free at every angle.

The bundled trays have no node whose gripper is free at every angle, so the DMG here is the paper tray's
with the arcs of one plan's path nodes widened to the full circle (the builder's form of it). What each plan
turns is read back from its trajectory samples (the angle steps summed, unwrapped), not from the planner.
The suite's verify of every plan is off here: the checker takes the tray from the tray, where those nodes
are not free (the palm would touch it turning the long way), which is the point of widening them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dmgplan.model.tray import Tray
from dmgplan.planning.planner import Planner

COM, MASS = (0.0732, 0.0554), 0.25


@pytest.fixture(autouse=True)
def _unchecked(monkeypatch, _verify_every_plan):
    monkeypatch.setattr(Planner, "plan", Planner.plan.__wrapped__)


@pytest.fixture(scope="module")
def free_planner(dmg5):
    tray = Tray.load()
    plain = Planner(tray, dmg5).plan(COM, MASS)
    k = dmg5.resolution.angle_samples
    start, end = np.array(dmg5.arc_start), np.array(dmg5.arc_end)
    for p in plain["paths"]:
        for n in p["nodes"]:
            start[n], end[n] = 0.0, 2 * math.pi * (k - 1) / k
    return Planner(tray, dataclasses.replace(dmg5, arc_start=start, arc_end=end))


def _turns(plan) -> list[float]:
    """Each in-place rotation of a plan (rad, signed), from its samples: runs of samples of one gripper at one
    contact point whose angle changes, the steps taken the short way (each is a few degrees) and summed."""
    out, run, last = [], 0.0, None
    for s in plan["trajectory"]["samples"]:
        if last is not None and s["gripper"] == last["gripper"] and np.allclose(s["position"], last["position"], atol=1e-12):
            step = (s["angle"] - last["angle"] + math.pi) % (2 * math.pi) - math.pi
            if abs(step) > 1e-12:
                run += step
                last = s
                continue
        if abs(run) > 1e-9:
            out.append(run)
        run, last = 0.0, s
    if abs(run) > 1e-9:
        out.append(run)
    return out


def _strip(doc):
    """A document without its timings (keys ending in ``time_s``)."""
    if isinstance(doc, dict) or hasattr(doc, "items"):
        return {k: _strip(v) for k, v in doc.items() if not k.endswith("time_s")}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def test_a_score_for_the_long_way_round_turns_the_long_way(free_planner):
    calls = []

    def longest(plan, turns):
        calls.append([t.turn_rad for t in turns])
        return sum(abs(t.turn_rad) for t in turns)

    own = free_planner.plan(COM, MASS)
    chosen = free_planner.plan(COM, MASS, motion_rank=longest)
    short, long_ = _turns(own), _turns(chosen)
    assert short and all(abs(t) <= math.pi + 1e-9 for t in short)
    assert len(long_) == len(short)
    # every free turn could go the other way: the chosen one takes the long way at each (2 pi - |short|)
    for a, b in zip(short, long_):
        assert b == pytest.approx(a - math.copysign(2 * math.pi, a), abs=1e-9)
    assert 2 <= len(calls) <= 2 ** len(short)
    assert calls[0] == pytest.approx(short, abs=1e-9)          # the planner's own motion is scored first
    assert chosen["collision_free"] and chosen["targets"] == own["targets"] and chosen["paths"] == own["paths"]
    assert chosen["trajectory"]["duration_s"] > own["trajectory"]["duration_s"]


def test_no_score_or_equal_scores_keep_the_planners_own_motion(free_planner):
    own = _strip(free_planner.plan(COM, MASS))
    assert _strip(free_planner.plan(COM, MASS, motion_rank=lambda plan, turns: None)) == own
    assert _strip(free_planner.plan(COM, MASS, motion_rank=lambda plan, turns: 1.0)) == own
