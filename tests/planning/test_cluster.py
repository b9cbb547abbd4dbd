"""Batches on a Dask cluster (the dask extra): a real ``distributed.LocalCluster`` with 2 worker
processes on loopback; its output must equal ``--jobs 1`` byte for byte (``DMGPLAN_DETERMINISTIC=1``)."""

from __future__ import annotations

import json
import os
import pickle
import subprocess

import numpy as np
import pytest

pytest.importorskip("distributed")

from support import DMGPLAN  # noqa: E402

from dmgplan.core.jsonio import dumps  # noqa: E402
from dmgplan.model.objects import box_object  # noqa: E402
from dmgplan.planning.batch import plan_many, read_com_file, run_batch_lines  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402

ROWS = 24


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as lc, Client(lc) as client:
        yield lc, client


@pytest.fixture(scope="module")
def data(tmp_path_factory, _paper_dmg10):
    d = tmp_path_factory.mktemp("cluster")
    _paper_dmg10.save(d / "d10.json")
    rng = np.random.default_rng(7)
    lines = ["x,y,mass,id"]
    for i in range(ROWS):
        lines.append(f"{rng.uniform(-0.12, 0.15):.4f},{rng.uniform(-0.08, 0.08):.4f},{rng.uniform(0, 0.4):.3f},r{i}")
    lines.insert(5, "0.01,abc,0.1,bad")  # an error line in the middle
    lines.append("3.0,0.0,0.1,far")  # a COM far outside the tray: an error line from the planner
    (d / "coms.csv").write_text("\n".join(lines) + "\n")
    return d


def test_planner_pickles_to_an_equal_planner(tray, _paper_dmg10, monkeypatch):
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "1")
    box = box_object((0.0, 0.0, 0.02), (0.03, 0.03, 0.03), 0.1, name="cup")
    p = Planner(tray, _paper_dmg10, [box])
    first = dumps(p.plan((0.05, 0.02), 0.2))
    q = pickle.loads(pickle.dumps(p))
    assert q is not p and q.obstacles is not p.obstacles
    assert dumps(q.plan((0.05, 0.02), 0.2)) == first
    assert dumps(p.plan((0.05, 0.02), 0.2)) == first  # planning on the copy did not disturb the original


def test_cluster_batch_equals_jobs_1_byte_for_byte(cluster, data, tray, _paper_dmg10, monkeypatch):
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "1")
    _, client = cluster
    rows = read_com_file(data / "coms.csv")
    box = box_object((0.0, 0.0, 0.02), (0.03, 0.03, 0.03), 0.1, name="cup")
    local = list(run_batch_lines(Planner(tray, _paper_dmg10, [box]), rows, 0.1, jobs=1))
    remote = list(plan_many(Planner(tray, _paper_dmg10, [box]), rows, 0.1, client=client, lines=True))
    assert "".join(line for _, line in remote) == "".join(line for _, line in local)
    codes = [c for c, _ in remote]
    assert len(codes) == ROWS + 2 and codes.count(2) == 2  # the unparsable row and the far COM
    recs = [json.loads(line) for _, line in remote]
    assert [r["row"] for r in recs] == list(range(1, ROWS + 3))
    assert all(r.get("compute_time_s", 0.0) == 0.0 for r in recs)  # timings zeroed on the workers too


def test_plan_many_takes_plain_coms_and_yields_dicts_in_order(cluster, tray, _paper_dmg10):
    _, client = cluster
    coms = [(0.05, 0.02), (-0.05, 0.01), (0.0, -0.03)]
    planner = Planner(tray, _paper_dmg10)
    got = list(plan_many(planner, coms, 0.2, client=client))
    assert [g["row"] for g in got] == [1, 2, 3]
    for g, c in zip(got, coms):
        assert g["com"][:2] == pytest.approx(list(c))
        direct = planner.plan(c, 0.2)
        assert g["targets"] == direct["targets"] and g["paths"] == direct["paths"]


def test_cli_scheduler_equals_jobs_1(cluster, data):
    """``dmgplan balance --com-file --scheduler ADDRESS`` as a subprocess, against ``--jobs 1``."""
    lc, _ = cluster
    base = [DMGPLAN, "balance", "--com-file", str(data / "coms.csv"),
            "--dmg", str(data / "d10.json"), "--mass", "0.1", "-q"]
    full_env = {**os.environ, "DMGPLAN_DETERMINISTIC": "1"}
    a = subprocess.run(base + ["--jobs", "1"], capture_output=True, text=True, env=full_env, timeout=600)
    b = subprocess.run(base + ["--scheduler", lc.scheduler_address, "--out", str(data / "out.jsonl")],
                       capture_output=True, text=True, env=full_env, timeout=600)
    assert a.returncode == b.returncode == 2, (a.stderr[-500:], b.stderr[-500:])  # two error rows
    assert (data / "out.jsonl").read_text() == a.stdout


def test_cli_scheduler_errors_are_one_line(data):
    base = [DMGPLAN, "balance", "--dmg", str(data / "d10.json")]
    r = subprocess.run(base + ["--com", "0.05", "0.02", "--scheduler", "tcp://127.0.0.1:9"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == ["dmgplan: error: --scheduler works with --com-file"]
    r = subprocess.run(base + ["--com-file", str(data / "coms.csv"), "--scheduler", "tcp://127.0.0.1:9"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: cannot connect to the Dask scheduler at tcp://127.0.0.1:9")

