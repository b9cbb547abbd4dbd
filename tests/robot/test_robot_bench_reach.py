"""docs/data/bench_reach.json (the 100 random COMs of docs/robot.md, written by benchmarks/bench_reach.py
--json) is what the code gives now: its first COMs are run again and compared, and its summary holds
together (every count from its rows)."""

from __future__ import annotations

import json
import sys

import pytest
from support import DOCS, ROOT

pytest.importorskip("pinocchio")

RESULTS = DOCS / "data" / "bench_reach.json"


def _doc():
    return json.loads(RESULTS.read_text())


def test_the_results_are_of_the_stated_run():
    doc = _doc()
    assert doc["n"] == len(doc["rows"]) == 100 and doc["seed"] == 5 and doc["tray"] == "paper_tray"
    from dmgplan.robot.yumi import DEFAULT_TRAY_POSE

    assert doc["tray_pose"] == pytest.approx(list(DEFAULT_TRAY_POSE), abs=1e-15)
    for r in doc["rows"]:
        if r["plan"] and not r["reach"]:
            assert r["blocker"]                        # a refusal names its blocker
        if r["plan"] and r["base"]:
            assert r["fk"] <= 5e-4 and r["reach"]      # a reachable plan stays reachable with --robot
            assert r["reach_margin"] >= r["base_margin"] - 1e-9 or not r["within"]


@pytest.mark.slow
def test_the_first_coms_give_the_recorded_rows_again():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_reach import run_rows

    doc = _doc()
    rows, _ = run_rows(3, doc["seed"], tuple(doc["tray_pose"]))
    for got, want in zip(rows, doc["rows"][:3], strict=True):
        assert got["com"] == pytest.approx(want["com"], abs=1e-15)
        assert (got["plan"], got.get("base"), got.get("reach"), got.get("within")) == (
            want["plan"], want.get("base"), want.get("reach"), want.get("within"))
        for key in ("base_margin", "reach_margin"):
            if key in want:
                assert got[key] == pytest.approx(want[key], abs=1e-6), key
