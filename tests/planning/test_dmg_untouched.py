"""A planner never writes to the DMG it is given: the objects' costs are an overlay of its own.

The DMG's bytes (its JSON document) are compared before and after planning with objects, and plans
made on one shared DMG -- with and without objects, in either order -- are compared byte for byte
with plans made on fresh DMGs.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from dmgplan.core.jsonio import dumps
from dmgplan.model.objects import box_object
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner

COM, MASS = (0.0, 0.09), 0.3
# The wall leaves only motions through it, so the planner searches other pairs until its time limit,
# and how many it checks depends on the machine: no search, so that plans compare byte for byte.
NO_SEARCH = PlanOptions(search_time_limit=0.0)


@pytest.fixture(scope="module")
def case(tray, dmg10):
    """Start grasps on either side of the tray and a wall across gripper 1's way to its target."""
    z = tray.mid_plane_z
    start = [dmg10.nearest_node([-0.126, -0.05, z]), dmg10.nearest_node([0.154, 0.0, z])]
    wall = box_object((-0.12, 0.0, 0.02), (0.06, 0.004, 0.03), 0.0, name="wall")
    return start, [wall]


def _fresh(dmg):
    """A new DMG object with the same contents (nothing shared with ``dmg``)."""
    return pickle.loads(pickle.dumps(dmg))


def _plan_bytes(tray, dmg, objects, start) -> bytes:
    """The plan's JSON with its timings written as 0 (the wire format of ``DMGPLAN_DETERMINISTIC=1``)."""
    return dumps(Planner(tray, dmg, objects, NO_SEARCH, start=start).plan(COM, MASS), deterministic=True).encode()


def test_a_planner_with_objects_leaves_the_dmg_byte_for_byte_as_it_was(tray, dmg10, case):
    start, objects = case
    dmg = _fresh(dmg10)
    before, identity = dumps(dmg.to_dict()).encode(), dmg.identity()
    base = np.array(dmg.base_costs)
    pl = Planner(tray, dmg, objects, NO_SEARCH, start=start)
    raised = np.flatnonzero(pl.obstacles.costs != base)
    assert len(raised) > 0, "the wall must raise some edge costs (in the planner's overlay)"
    assert np.all(pl.obstacles.costs[raised] == base[raised] * pl.options.penalty_factor)
    plan = pl.plan(COM, MASS)
    assert any(p["penalised_edges"] for a in plan["alternatives"] for p in a["paths"]), "the wall must matter"
    assert dumps(dmg.to_dict()).encode() == before
    assert dmg.identity() == identity and np.array_equal(dmg.base_costs, base)
    assert not dmg.base_costs.flags.writeable


@pytest.mark.parametrize("order", [("with", "without"), ("without", "with")])
def test_plans_on_one_dmg_in_either_order_are_the_plans_of_fresh_dmgs(tray, dmg10, case, order):
    start, objects = case
    fresh = {"with": _plan_bytes(tray, _fresh(dmg10), objects, start),
             "without": _plan_bytes(tray, _fresh(dmg10), [], start)}
    assert fresh["with"] != fresh["without"]
    shared = _fresh(dmg10)
    for kind in order:
        assert _plan_bytes(tray, shared, objects if kind == "with" else [], start) == fresh[kind], kind
