"""``dmgplan balance`` on the command line: JSON on stdout (or --out), a one-line summary on stderr,
exit codes 0 ok / 1 infeasible / 2 bad input, one-line errors and never a traceback.

In-process through typer's CliRunner, and once as a subprocess of the installed console script.
The DMG is the paper tray's at 10 mm / 10 deg, built once for the module and passed with --dmg.
"""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import resources
from pathlib import Path

import jsonschema
import pytest
from dmgplan_cli.main import app
from support import DMGPLAN
from typer.testing import CliRunner

from dmgplan.balance.problem import combined_com
from dmgplan.model.tray import Tray

COM = ["--com", "0.05", "0.02"]
LOADED = [*COM, "--mass", "0.25"]  # a COM the objects' mass can put there (no mass: a warning line)


@pytest.fixture(scope="module")
def dmg_file(tmp_path_factory, dmg10) -> Path:
    p = tmp_path_factory.mktemp("cli") / "d10.json"
    dmg10.save(p)
    return p


@pytest.fixture(scope="module")
def schema() -> dict:
    return json.loads(resources.files("dmgplan").joinpath("schemas/plan.schema.json").read_text())


def run(*args: str) -> tuple[int, str, str]:
    r = CliRunner().invoke(app, ["balance", *args])
    # the command turns every error into a message and an exit code
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    return r.exit_code, r.stdout, r.stderr


def assert_one_line_error(code: int, stdout: str, stderr: str, expect_code: int, *words: str) -> None:
    assert code == expect_code, stderr
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("dmgplan: error: ") and "Traceback" not in stderr
    for w in words:
        assert w in lines[0], f"{w!r} not in {lines[0]!r}"


# ---------------------------------------------------------------------------- success
def test_plan_on_stdout_and_summary_on_stderr(dmg_file, schema):
    code, out, err = run(*LOADED, "--dmg", str(dmg_file))
    assert code == 0, err
    plan = json.loads(out)
    jsonschema.Draft202012Validator(schema).validate(plan)
    assert plan["com"][:2] == [0.05, 0.02] and plan["mass"]["objects_kg"] == 0.25
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmgplan: targets g1->node ")
    assert "|tau_e|" in lines[0] and "N m" in lines[0]
    # --quiet silences stderr; --out writes the file and leaves stdout empty
    code, out2, err2 = run(*LOADED, "--dmg", str(dmg_file), "--quiet")
    assert code == 0 and err2 == "" and json.loads(out2)["targets"] == plan["targets"]


def test_out_file_and_options(dmg_file, tmp_path):
    out = tmp_path / "plan.json"
    code, stdout, _ = run("--com-mm", "50", "20", "--mass", "0.25", "--mode", "force", "--alpha", "5", "--gamma", "500",
                          "--dmin", "0.2", "--penalty", "paper", "--solver", "grid", "--compare", "size",
                          "--vmax", "0.01", "--amax", "0.02", "--dmg", str(dmg_file), "--out", str(out), "-q")
    assert code == 0 and stdout == ""
    plan = json.loads(out.read_text())
    assert plan["com"][:2] == pytest.approx([0.05, 0.02])
    assert plan["mass"]["objects_kg"] == 0.25
    assert plan["weights"] == {"alpha": 5.0, "beta": 0.0, "gamma": 500.0, "d_min": 0.2, "penalty": "paper", "mode": "force"}
    assert plan["solver"]["used"] == "grid" and plan["compare"] == "size"
    assert plan["trajectory"]["motion_limits"]["vmax_m_s"] == 0.01


def test_start_regions_and_object_box(dmg_file, tray, dmg10):
    d = dmg10
    code, out, err = run("--com", "0.0", "-0.02", "0.03", "--start", "9", "257", "--region1", "-0.136", "-0.1", "-0.111", "0.1",
                         "--object-box", "0.1", "0.05", "0.015", "0.04", "0.04", "0.02", "--object-mass", "0.2",
                         "--dmg", str(dmg_file), "-q")
    assert code == 0, err
    plan = json.loads(out)
    assert (plan["start"]["1"]["node"], plan["start"]["2"]["node"]) == (9, 257)
    assert plan["regions"]["1"]["polygon"][0] == [-0.136, -0.1]
    assert plan["objects"][0]["name"] == "box1" and plan["objects"][0]["mass_kg"] == 0.2
    assert plan["mass"]["objects_kg"] == 0.2  # --mass not given: the objects' masses
    assert plan["com"] == [0.0, -0.02, 0.03]  # --com given: it is the COM of the whole
    for g in ("1", "2"):
        assert d.grasp_points[plan["targets"][g]["node"]][0] <= -0.111 + 1e-9 or g == "2"


def test_object_yaml_without_com(dmg_file, tray, tmp_path):
    """--object alone: the COM is the tray's and the object's combined, its mass added."""
    obj = tmp_path / "mug.yaml"
    obj.write_text("name: mug\nmass: 0.25\nbox: {center: [0.04, 0.0, 0.055], size: [0.08, 0.08, 0.10]}\n")
    code, out, err = run("--object", str(obj), "--dmg", str(dmg_file))
    assert code == 0, err
    plan = json.loads(out)
    assert plan["com"] == pytest.approx(combined_com(tray.com, 0.186, [0.25], [[0.04, 0.0, 0.055]]).tolist())
    assert plan["mass"]["objects_kg"] == 0.25 and plan["objects"][0]["name"] == "mug"
    # an object without mass cannot give the COM
    empty = tmp_path / "empty.yaml"
    empty.write_text("name: empty\nbox: {center: [0.1, 0.0, 0.01], size: [0.02, 0.02, 0.01]}\n")
    assert_one_line_error(*run("--object", str(empty), "--dmg", str(dmg_file)), 2, "give the COM")


def test_console_script_as_a_subprocess(dmg_file, tmp_path, schema):
    exe = Path(DMGPLAN)
    assert exe.is_file(), f"console script not found next to {sys.executable}"
    env = {"DMGPLAN_CACHE": str(tmp_path / "cache"), "PATH": str(exe.parent), "HOME": str(tmp_path)}
    p = subprocess.run([str(exe), "balance", *COM, "--dmg", str(dmg_file)], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    plan = json.loads(p.stdout)
    jsonschema.Draft202012Validator(schema).validate(plan)
    assert p.stderr.strip().splitlines()[-1].startswith("dmgplan: targets")
    # bad input: one line, exit 2, no traceback
    p = subprocess.run([str(exe), "balance", "--com", "0.05", "--dmg", str(dmg_file)], capture_output=True, text=True,
                       env=env, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.strip().splitlines() == ["dmgplan: error: --com expects X Y [Z] (m), got '0.05'"]


# ---------------------------------------------------------------------------- bad input: exit 2
@pytest.mark.parametrize("args, words", [
    (["--com", "0.05"], ["--com", "X Y [Z]"]),
    (["--com", "nan", "0.02"], ["--com", "nan"]),
    (["--com", "0.05", "inf"], ["--com"]),
    (["--com", "5", "5"], ["far outside the tray", "metres"]),
    (["--com-mm", "0.05", "0.02", "0.3", "--com", "0.1", "0.1"], ["exactly one of"]),
    (COM + ["--mass", "-1"], ["mass", ">= 0"]),
    (COM + ["--mass", "nan"], ["mass"]),
    (COM + ["--mode", "speed"], ["--mode", "torque, force, both"]),
    (COM + ["--solver", "newton"], ["solver", "grid, slsqp, grid+slsqp"]),
    (COM + ["--penalty", "jump"], ["penalty"]),
    (COM + ["--compare", "length"], ["compare"]),
    (COM + ["--angle-rule", "random"], ["angle rule"]),
    (COM + ["--alpha", "-1"], ["alpha"]),
    (COM + ["--alpha", "0", "--beta", "0"], ["nothing to balance"]),
    (COM + ["--vmax", "0"], ["vmax"]),
    (LOADED + ["--start", "9999", "1"], ["node id 9999"]),
    (COM + ["--region1", "0", "0", "1"], ["--region1"]),
    (COM + ["--object-box", "0", "0", "0", "-1", "1", "1"], ["box size"]),
    (COM + ["--shard", "1/2"], ["--shard", "--com-file"]),
    ([], ["exactly one of"]),
])
def test_bad_input_is_one_line_and_exit_2(dmg_file, args, words):
    assert_one_line_error(*run(*args, "--dmg", str(dmg_file)), 2, *words)


def test_missing_files_are_exit_2(dmg_file, tmp_path):
    assert_one_line_error(*run(*COM, "--dmg", str(tmp_path / "nope.dmg.json")), 2, "nope.dmg.json")
    assert_one_line_error(*run(*COM, "--dmg", str(dmg_file), "--object", str(tmp_path / "mug.yaml")), 2, "mug.yaml")
    assert_one_line_error(*run("--com-file", str(tmp_path / "coms.csv"), "--dmg", str(dmg_file)), 2, "coms.csv")
    assert_one_line_error(*run(str(tmp_path / "tray.yaml"), *COM, "--dmg", str(dmg_file)), 2, "tray.yaml")
    bad = tmp_path / "bad.dmg.json"
    bad.write_text('{"schema": "dmgplan.dmg/1", "nodes": [')
    assert_one_line_error(*run(*COM, "--dmg", str(bad)), 2, "bad.dmg.json")


# ---------------------------------------------------------------------------- infeasible: exit 1
def test_regions_that_miss_the_tray_are_infeasible(dmg_file):
    """No candidate node: InfeasibleError (exit 1) naming the gripper and its region."""
    assert_one_line_error(*run(*LOADED, "--region1", "1", "1", "2", "2", "--dmg", str(dmg_file)), 1,
                          "gripper 1", "region 1", "no DMG node")
    assert_one_line_error(*run(*LOADED, "--region2", "-0.5", "0.5", "-0.4", "0.6", "--dmg", str(dmg_file)), 1, "gripper 2")


def _tray_variant(tmp_path: Path, torque: float) -> Path:
    src = Path(Tray.load().config.source)
    text = src.read_text().replace("mesh: meshes/dmg_tray.stl", f"mesh: {(src.parent / 'meshes' / 'dmg_tray.stl').resolve()}")
    text = text.replace("torque: 0.3 ", f"torque: {torque} ")
    p = tmp_path / "tiny_torque.yaml"
    p.write_text(text)
    return p


def test_strict_with_a_tiny_torque_limit_is_exit_1(dmg_file, tmp_path):
    t = _tray_variant(tmp_path, 0.001)
    assert Tray.load(t).config.limits.torque == 0.001
    code, out, err = run(str(t), *LOADED, "--dmg", str(dmg_file))
    assert code == 0 and "exceed an arm limit" in err  # without --strict: flagged, still a plan
    assert json.loads(out)["limit_violations"]
    assert_one_line_error(*run(str(t), *LOADED, "--strict", "--dmg", str(dmg_file)), 1, "exceeds arm limits", "torque")


def test_block_with_a_box_over_the_whole_tray_is_exit_1(dmg_file):
    box = ["--object-box", "0.014", "0", "0.02", "0.4", "0.3", "0.06"]
    assert_one_line_error(*run(*LOADED, *box, "--block", "--dmg", str(dmg_file)), 1, "gripper ", "target node ", "blocked")
    # penalised instead of blocked: the grippers stand inside the box, so no motion is collision-free
    assert_one_line_error(*run(*LOADED, *box, "--dmg", str(dmg_file)), 1, "motion collides", "box1")


def test_the_command_line_slacks_reach_the_plan(dmg_file):
    """--torque-slack and --force-slack are recorded in the plan, and a zero slack keeps a pair no
    worse than the optimum's errors; the default slack saves sliding within 1 mN m and 0.05 N."""
    runner = CliRunner()
    base = ["balance", "--dmg", str(dmg_file), "--com", "0.05", "0.02", "--mass", "0.25", "--quiet"]
    plans = {}
    for name, extra in {"default": [], "zero": ["--torque-slack", "0", "--force-slack", "0"]}.items():
        r = runner.invoke(app, base + extra)
        assert r.exit_code == 0, r.output
        plans[name] = json.loads(r.stdout)["solver"]["tie_break"]
    assert plans["default"]["slack"] == {"torque_Nm": 1e-3, "force_N": 0.05}
    assert plans["zero"]["slack"] == {"torque_Nm": 0.0, "force_N": 0.0}
    z, d = plans["zero"], plans["default"]
    assert z["torque_error_Nm"] <= z["optimum_torque_error_Nm"] + 1e-12
    assert z["force_error_N"] <= z["optimum_force_error_N"] + 1e-12
    assert d["torque_error_Nm"] <= d["optimum_torque_error_Nm"] + 1e-3 + 1e-12
    assert d["sliding_m"] <= z["sliding_m"] + 1e-12
    r = runner.invoke(app, base + ["--torque-slack", "-1"])
    assert r.exit_code == 2 and "torque slack" in r.output


def _box_args(center, size=(0.012, 0.012, 0.02)) -> list[str]:
    return ["--object-box", *(f"{v!r}" for v in (*center, *size))]


def test_a_search_stopped_by_its_time_limit_keeps_the_sliding_plan_and_warns_once(tmp_path, dmg5, schema):
    """A scene whose preferred motion only slides through a box (benchmarks/bench_refusals.py, scene
    192): with no time to search, the plan says collision_free false and that its motion search was
    not exhaustive, is valid by the schema, and stderr carries one warning line, --quiet or not."""
    p = tmp_path / "d5.json"
    dmg5.save(p)
    args = ["--dmg", str(p), "--com", "-0.0059801167033817215", "-0.027345590640600957", "--mass", "0.24154974102478502",
            *_box_args((-0.12283155755687283, -0.024319268916906736, 0.015))]
    for quiet in ([], ["--quiet"]):
        code, out, err = run(*args, "--search-time-limit", "0", *quiet)
        assert code == 0, err
        plan = json.loads(out)
        jsonschema.validate(plan, schema)
        assert not plan["collision_free"] and plan["motion_search"]["exhaustive"] is False
        warns = [ln for ln in err.splitlines() if ln.startswith("dmgplan: warning:")]
        assert len(warns) == 1 and "not exhaustive" in warns[0] and "--search-time-limit" in warns[0], err
    code, out, err = run(*args, "--quiet")  # the default limit leaves time to find the safe pair
    assert code == 0 and err == "" and json.loads(out)["collision_free"], err


def test_a_search_pair_limit_gives_byte_identical_output_and_says_which_limit_stopped(tmp_path, dmg5, schema,
                                                                                     monkeypatch):
    """The same scene with --search-pair-limit 1: two runs (DMGPLAN_DETERMINISTIC=1 zeroes the
    timings) print the same bytes; the plan records the limit and the warning names the option."""
    p = tmp_path / "d5.json"
    dmg5.save(p)
    args = ["--dmg", str(p), "--com", "-0.0059801167033817215", "-0.027345590640600957", "--mass", "0.24154974102478502",
            *_box_args((-0.12283155755687283, -0.024319268916906736, 0.015)), "--search-pair-limit", "1"]
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "1")
    outs = []
    for _ in range(2):
        code, out, err = run(*args)
        assert code == 0, err
        outs.append(out)
    assert outs[0] == outs[1]
    plan = json.loads(outs[0])
    jsonschema.validate(plan, schema)
    ms = plan["motion_search"]
    assert not plan["collision_free"] and ms["stopped_by"] == "pairs" and ms["pairs_checked"] == 1
    assert ms["limits"] == {"seconds": None, "pairs": 1} and ms["time_s"] == 0.0
    warns = [ln for ln in err.splitlines() if ln.startswith("dmgplan: warning:")]
    assert len(warns) == 1 and "pair limit after 1 pairs" in warns[0] and "--search-pair-limit" in warns[0], err
    code, out, err = run(*args[:-1], "0")
    assert code == 2 and "--search-pair-limit must be a number of pairs >= 1" in err


def test_a_start_grasp_in_a_box_is_refused_with_exit_1(tmp_path, dmg5):
    """Scene 99 of benchmarks/bench_refusals.py: the motion found only slides through the box, but
    gripper 1's start pose already touches it, so no motion is safe and balance says so."""
    p = tmp_path / "d5.json"
    dmg5.save(p)
    code, out, err = run("--dmg", str(p), "--com", "-0.05793726501827631", "0.054180373493743494",
                         "--mass", "0.1936817758145289", *_box_args((-0.12390980420524397, 0.004797753375149219, 0.015)))
    assert_one_line_error(code, out, err, 1, "no target pair in the regions has a safe motion (gripper 1's start "
                                             "grasp touches an object); best blocked pair", "box1")
