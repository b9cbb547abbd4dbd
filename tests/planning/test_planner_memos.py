"""A planner's memos (target angles, goal-angle rankings, the grid's kept geometry, the tie-break)
are exact: the plans of one planner over many COMs, in any order, are byte for byte the plans of a
fresh planner per COM (the oracle: nothing carried over from another COM)."""

from __future__ import annotations

import numpy as np
import pytest

from dmgplan.core.jsonio import dumps
from dmgplan.errors import DmgplanError
from dmgplan.model.objects import box_object
from dmgplan.planning.planner import Planner

COMS = [(0.05, 0.02), (-0.04, 0.03), (0.0, -0.05), (0.09, 0.06), (-0.1, -0.02), (0.03, 0.0)]


def _text(planner: Planner, com) -> str:
    try:
        return dumps(planner.plan(com, 0.25), deterministic=True)
    except DmgplanError as exc:
        return f"{type(exc).__name__}: {exc}"


@pytest.mark.parametrize("objects", [(), (box_object((0.02, -0.05, 0.03), (0.05, 0.05, 0.05), 0.1, name="cup"),)])
def test_one_planner_over_many_coms_gives_the_fresh_planners_plans(tray, dmg10, objects):
    fresh = [_text(Planner(tray, dmg10, objects), c) for c in COMS]
    shared = Planner(tray, dmg10, objects)
    order = np.random.default_rng(3).permutation(len(COMS)).tolist()
    got = {i: _text(shared, COMS[i]) for i in order + order[:2]}
    assert [got[i] for i in range(len(COMS))] == fresh
    assert shared._ranked  # the rankings were kept (and reused by the repeated COMs)


def test_segment_memos_give_the_plans_made_without_them(tray, dmg10):
    """The module-wide memos of a segment's sweep poses and timed samples (shared by every planner of
    the process) change no byte: each COM planned with both memos emptied first is the same text."""
    from dmgplan.planning import sweep, trajectory

    shared = Planner(tray, dmg10)
    carried = [_text(shared, c) for c in COMS + COMS[:2]]
    assert sweep._POSES and trajectory._SEGMENT_SAMPLES
    cleared = []
    for c in COMS + COMS[:2]:
        sweep._POSES.clear()
        trajectory._SEGMENT_SAMPLES.clear()
        sweep._MEMO.clear()  # the sweep verdicts, keyed by the poses: computed afresh too
        cleared.append(_text(Planner(tray, dmg10), c))
    assert carried == cleared
    P, N, W, T = next(iter(sweep._POSES.values()))
    with pytest.raises(ValueError):
        P[0, 0] = 1.0  # shared arrays are read-only
