"""Typed results: a Plan (and a GaitPlan) is frozen, reads as its JSON document, and writes it unchanged."""

from __future__ import annotations

import dataclasses
import json
import pickle

import pytest

from dmgplan.core.jsonio import dumps
from dmgplan.gait.result import GaitPlan
from dmgplan.io.documents import both_grippers, plan_view
from dmgplan.planning.planner import Planner
from dmgplan.planning.result import Plan


@pytest.fixture(scope="module")
def plan(tray, dmg10) -> Plan:
    return Planner(tray, dmg10).plan((0.05, 0.02), 0.25)


def test_a_plan_reads_as_its_document(plan):
    doc = plan.document
    assert isinstance(plan, Plan) and isinstance(doc, dict)
    assert plan["order"] == doc["order"] == plan.order and plan.get("no such key") is None
    assert list(plan) == list(doc) and len(plan) == len(doc) and "trajectory" in plan
    assert dict(plan) == doc == plan.to_dict() and plan == doc
    assert plan.to_dict() is not doc and plan.to_dict()["trajectory"] is doc["trajectory"]  # nothing deep-copied
    assert plan.start_nodes == {g: doc["start"][str(g)]["node"] for g in (1, 2)}
    assert plan.target_nodes == {g: doc["targets"][str(g)]["node"] for g in (1, 2)}
    assert plan.paths is doc["paths"] and plan.collision_free is doc["collision_free"]
    assert plan.duration_s == doc["trajectory"]["duration_s"] and plan.samples is doc["trajectory"]["samples"]
    # the JSON of the typed result is the JSON of its document, byte for byte
    assert dumps(plan) == dumps(doc) == dumps(plan.to_dict())
    assert json.loads(json.dumps(plan.to_dict()))["order"] == plan.order  # the standard library takes to_dict()


def test_a_plan_is_frozen_and_adding_a_block_makes_a_new_one(plan):
    with pytest.raises(TypeError):
        plan["order"] = [1, 2]  # type: ignore[index]
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.document = {}  # type: ignore[misc]
    more = plan.with_blocks(row=3, id="a")
    assert isinstance(more, Plan) and more["row"] == 3 and "row" not in plan
    again = pickle.loads(pickle.dumps(more))
    assert isinstance(again, Plan) and dumps(again) == dumps(more)


def test_one_reader_returns_the_typed_result_once(plan):
    assert plan_view(plan) is plan
    view = plan_view(plan.to_dict())
    assert isinstance(view, Plan) and view == plan
    t, moving, pos, _, _ = both_grippers(plan)
    assert len(t) == len(plan.samples) and pos.shape == (len(t), 2, 3)


def test_a_gait_reads_as_a_plan():
    runs = [{"gripper": 2, "nodes": [4, 5, 6], "positions": [[0, 0, 0]] * 3, "length_m": 0.02, "slides": 2},
            {"gripper": 1, "nodes": [1, 2], "positions": [[0, 0, 0]] * 2, "length_m": 0.01, "slides": 1}]
    doc = {"schema": "dmgplan.gait/1", "start": {"1": {}, "2": {}}, "reached": {"1": {"node": 2}, "2": {"node": 6}},
           "com": [0, 0, 0], "gait": {"runs": runs, "order": [2, 1]}}
    g = plan_view(doc)
    assert isinstance(g, GaitPlan) and g.document is doc and "paths" not in g
    assert g.targets == doc["reached"] and g.order == [2, 1]
    assert [(p["gripper"], p["nodes"], p["length_m"]) for p in g.paths] == [(2, [4, 5, 6], 0.02), (1, [1, 2], 0.01)]
    assert g.to_dict() == doc
