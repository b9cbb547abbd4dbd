"""``balance --robot`` with a COM file (rows, also in worker processes) and with a force-torque log: every
row gets the plan the single-COM command gives, and an estimate's COM and covariance are planned for."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from dmgplan_cli.main import app  # noqa: E402
from support import CORPUS, run_cli  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from dmgplan.io.estimates import read_estimate  # noqa: E402
from dmgplan.io.validate import validate_document  # noqa: E402
from dmgplan.model.tray import Tray  # noqa: E402
from dmgplan.planning.planner import Planner  # noqa: E402
from dmgplan.robot.reach import reachable_plan  # noqa: E402

ROWS = [(0.05, 0.02), (-0.03, 0.04), (0.07, -0.05)]


@pytest.fixture(scope="module")
def dmg_file(tmp_path_factory, dmg10):
    p = tmp_path_factory.mktemp("reach_batch") / "d10.json"
    dmg10.save(p)
    return p


def run(*args):
    """The command as a process (the suite's verify of every in-process plan would re-check each pair tried)."""
    r = run_cli(*args)
    assert r.returncode == 0, (r.returncode, r.stderr)
    return r


def _untimed(doc):
    """A document without its timings (keys ending in ``time_s``) and a batch row's ``row`` and ``id``."""
    if isinstance(doc, dict):
        return {k: _untimed(v) for k, v in doc.items() if not k.endswith("time_s") and k not in ("row", "id")}
    if isinstance(doc, list):
        return [_untimed(v) for v in doc]
    return doc


@pytest.mark.slow
def test_every_row_gets_the_single_com_plan_also_in_worker_processes(tmp_path, dmg_file):
    coms = tmp_path / "coms.csv"
    coms.write_text("x,y,id\n" + "".join(f"{x},{y},r{i}\n" for i, (x, y) in enumerate(ROWS, 1)))
    run("balance", "--com-file", coms, "--mass", 0.25, "--robot", "yumi", "--dmg", dmg_file, "--jobs", 2,
        "--out", tmp_path / "rows.jsonl", "-q")
    rows = [json.loads(line) for line in (tmp_path / "rows.jsonl").read_text().splitlines()]
    assert [r["row"] for r in rows] == [1, 2, 3] and [r["id"] for r in rows] == ["r1", "r2", "r3"]
    for (x, y), row in zip(ROWS, rows):
        run("balance", "--com", x, y, "--mass", 0.25, "--robot", "yumi", "--dmg", dmg_file, "--out",
            tmp_path / "one.json", "-q")
        one = json.loads((tmp_path / "one.json").read_text())
        assert "robot" in row and _untimed(row) == _untimed(one)
        validate_document(row)


@pytest.mark.slow
def test_a_force_torque_log_is_planned_for_its_estimate_with_the_robot(tmp_path, dmg_file, dmg10):
    log = CORPUS / "files" / "ft_good.csv"
    run("estimate", log, "--out", tmp_path / "est.json", "-q")
    run("balance", "--ft-log", log, "--robot", "yumi", "--dmg", dmg_file, "--out", tmp_path / "ft.json", "-q")
    run("balance", "--ft-log", tmp_path / "est.json", "--robot", "yumi", "--dmg", dmg_file, "--out",
        tmp_path / "ft_est.json", "-q")
    ft = json.loads((tmp_path / "ft.json").read_text())
    from_est = json.loads((tmp_path / "ft_est.json").read_text())
    validate_document(ft)
    est = read_estimate(tmp_path / "est.json")
    # the COM and covariance the plan was made for are the estimate's
    assert np.allclose(ft["com"], est.p_com, atol=1e-12)
    assert np.allclose(ft["robust"]["covariance"], est.covariance, atol=1e-15)
    assert ft["estimate"]["p_com"] == pytest.approx(est.p_com.tolist(), abs=1e-12) and "robot" in ft
    # the same plan as the library's reachable plan for that COM, mass and covariance
    rp = reachable_plan(Planner(Tray.load(), dmg10), est.p_com, max(est.mass_objects, 0.0), com_cov=est.covariance)
    for doc in (ft, from_est):
        for g in ("1", "2"):
            assert doc["targets"][g]["node"] == rp["targets"][g]["node"]
            assert doc["targets"][g]["angle"] == pytest.approx(rp["targets"][g]["angle"], abs=1e-9)
        assert doc["robot"]["joint_margin"]["value"] == pytest.approx(rp["robot"]["joint_margin"]["value"], abs=1e-9)
        assert doc["solver"]["tie_break"]["nodes"] == rp["solver"]["tie_break"]["nodes"]


def test_tray_pose_without_robot_is_refused_at_once():
    r = CliRunner().invoke(app, ["balance", "--com-file", "nowhere.csv", "--tray-pose", "0.4", "0", "0.1", "0", "0",
                                 "0", "1"])
    assert r.exit_code == 2 and r.stderr.strip().startswith("dmgplan: error: --robot")
