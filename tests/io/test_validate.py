"""``dmgplan validate`` and dmgplan.io.validate: every JSON output of the CLI validates against its schema.

The outputs are made through the CLI (CliRunner, in process, to stay fast) at 20 mm / 20 deg; each is
validated by the library and, once, by the ``dmgplan validate`` console script as a subprocess.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from dmgplan_cli.main import app
from support import AUTHORS_DMG, CORPUS, DMGPLAN, check_one_error_line
from typer.testing import CliRunner

from dmgplan.io.validate import (
    DocumentError,
    json_path,
    schemas,
    validate_document,
    validate_file,
    validate_text,
)

COARSE = ["--step", "20", "--angle-step", "20"]
REF = AUTHORS_DMG
FILES = CORPUS / "files"


def cli(*args, ok=(0,)):
    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exit_code in ok, (args, r.exit_code, r.stderr, r.stdout[:500])
    return r


@pytest.fixture(scope="module")
def outputs(tmp_path_factory) -> dict[str, Path]:
    """One file of every JSON kind the CLI writes (and the stdout variants)."""
    d = tmp_path_factory.mktemp("outputs")
    mp = pytest.MonkeyPatch()
    mp.setenv("DMGPLAN_CACHE", str(d / "cache"))
    try:
        out = {}
        out["dmg"] = d / "paper.dmg.json"
        cli("build", *COARSE, "--quiet", "--out", out["dmg"])
        out["dmg_stdout"] = d / "stdout.dmg.json"
        out["dmg_stdout"].write_text(cli("build", "l_plate", "--step", "30", "--angle-step", "30", "--quiet",
                                         "--out", "-").stdout)
        out["imported"] = d / "ref.dmg.json"
        cli("import-dmg", REF, "--quiet", "--out", out["imported"])
        out["plan"] = d / "plan.json"
        cli("balance", "--com", "0.05", "0.02", "--mass", "0.2", "--dmg", out["dmg"], "--quiet", "--out", out["plan"])
        out["plan_objects"] = d / "plan_objects.json"
        cli("balance", "--com", "0.03", "-0.02", "--object-box", "0.0", "0.0", "0.03", "0.05", "0.05", "0.05",
            "--object-mass", "0.1", "--dmg", out["dmg"], "--mode", "force", "--solver", "slsqp", "--quiet",
            "--out", out["plan_objects"])
        out["log"] = d / "log.csv"
        cli("simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "50", "--noise-force", "0.05",
            "--noise-torque", "0.005", "--seed", "1", "--quiet", "--out", out["log"])
        out["estimate"] = d / "est.json"
        cli("estimate", out["log"], "--quiet", "--out", out["estimate"])
        out["estimate_summary"] = d / "est_summary.json"
        cli("estimate", out["log"], "--summary", "--gate", "3", "--quiet", "--out", out["estimate_summary"])
        out["plan_ft"] = d / "plan_ft.json"
        cli("balance", "--ft-log", out["log"], "--dmg", out["dmg"], "--quiet", "--out", out["plan_ft"])
        out["plans"] = d / "plans.jsonl"
        cli("balance", "--com-file", FILES / "coms_bad_rows.csv", "--dmg", out["dmg"], "--quiet", "--out", out["plans"],
            ok=(2,))
        out["gait"] = d / "gait.json"  # a gait that regressed to "infeasible" fails here, it does not skip
        cli("gait", "--com", "-0.03", "0.03", "--mass", "0.35", *COARSE, "--quiet", "--out", out["gait"])
        return out
    finally:
        mp.undo()


KINDS = {
    "dmg": "dmgplan.dmg/1", "dmg_stdout": "dmgplan.dmg/1", "imported": "dmgplan.dmg/1", "plan": "dmgplan.plan/1",
    "plan_objects": "dmgplan.plan/1", "estimate": "dmgplan.estimate/1", "estimate_summary": "dmgplan.estimate/1",
    "plan_ft": "dmgplan.plan/1", "gait": "dmgplan.gait/1",
}


@pytest.mark.parametrize("name", sorted(KINDS))
def test_every_cli_json_output_validates(outputs, name):
    assert name in outputs, f"{name}: no output was made"
    report = validate_file(outputs[name])
    assert dict(report.kinds) == {KINDS[name]: 1}
    assert report.summary().startswith(f"ok: {outputs[name]}: ")


def test_a_batch_jsonl_validates_line_by_line(outputs):
    report = validate_file(outputs["plans"])
    assert report.lines == 7
    assert report.kinds == {"dmgplan.plan/1": 2, "dmgplan.plan-error/1": 5}
    assert "7 lines (5 dmgplan.plan-error/1, 2 dmgplan.plan/1)" in report.summary()


def test_the_shipped_schemas_are_found_by_name():
    assert {"dmgplan.dmg/1", "dmgplan.plan/1", "dmgplan.estimate/1", "dmgplan.plan-error/1"} <= set(schemas())
    from jsonschema import Draft202012Validator

    for s in schemas().values():
        Draft202012Validator.check_schema(s)


# ---------------------------------------------------------------------------------------- errors name the JSON path
def _load(outputs, name):
    return json.loads(outputs[name].read_text())


def _raises(doc, *phrases):
    with pytest.raises(DocumentError) as e:
        validate_document(doc, "doc.json")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("doc.json: ")
    for p in phrases:
        assert p in msg, msg
    return msg


def test_schema_violations_name_the_json_path(outputs):
    plan = _load(outputs, "plan")
    plan["paths"][0]["nodes"] = "all"
    _raises(plan, "$.paths[0].nodes", "dmgplan.plan/1")
    plan = _load(outputs, "plan")
    del plan["com"]
    _raises(plan, "$: ", "'com' is a required property")
    est = _load(outputs, "estimate")
    est["p_com"] = [0.0, 1.0]
    _raises(est, "$.p_com")
    dmg = _load(outputs, "dmg")
    dmg["nodes"][4]["position"] = [0.0, "x", 0.0]
    _raises(dmg, "$.nodes[4].position[1]")


def test_dmg_semantics_name_the_json_path(outputs):
    base = _load(outputs, "dmg")
    n = len(base["nodes"])
    cases = [
        (lambda d: d["edges"][7].update(v=n + 5), "$.edges[7].v", "does not exist"),
        (lambda d: d["edges"][3].update(u=d["edges"][3]["v"]), "$.edges[3]", "self-loop"),
        (lambda d: d["nodes"][2].update(id=99), "$.nodes[2].id", "in order"),
        (lambda d: d["nodes"][6].update(normal=[0.0, 0.0, 2.0]), "$.nodes[6].normal", "unit vector"),
        (lambda d: d["nodes"][1]["position"].__setitem__(2, float("nan")), "$.nodes[1].position[2]", "not a finite"),
    ]
    for edit, path, phrase in cases:
        d = json.loads(json.dumps(base))
        edit(d)
        _raises(d, path, phrase)


def test_unknown_or_missing_schema_is_named():
    _raises({"nodes": []}, "$.schema: missing", "dmgplan.dmg/1")
    _raises({"schema": "dmgplan.dmg/2"}, "$.schema: unknown document kind 'dmgplan.dmg/2'")
    _raises([1, 2], "$: expected a JSON object")


def test_jsonl_errors_name_the_line(outputs):
    lines = outputs["plans"].read_text().splitlines()
    bad = json.loads(lines[3])
    bad["exit_code"] = 7
    text = "\n".join(lines[:3] + [json.dumps(bad)] + lines[4:]) + "\n"
    with pytest.raises(DocumentError, match=r"plans: line 4: \$\.exit_code"):
        validate_text(text, "plans")
    with pytest.raises(DocumentError, match="plans: line 2: not valid JSON"):
        validate_text(lines[0] + "\n{oops\n", "plans")
    with pytest.raises(DocumentError, match="empty file"):
        validate_text("\n\n", "plans")
    with pytest.raises(DocumentError, match="not valid JSON"):
        validate_text("{\"schema\": ", "x")


def test_json_path_formatting():
    assert json_path([]) == "$"
    assert json_path(["nodes", 3, "position", 0]) == "$.nodes[3].position[0]"
    assert json_path(["regions", "1", "my key"]) == '$.regions["1"]["my key"]'


# ---------------------------------------------------------------------------------------- the command
def test_validate_command_exit_codes(outputs, tmp_path):
    exe = DMGPLAN
    good = [str(outputs[k]) for k in ("dmg", "plan", "estimate", "plans")]
    r = subprocess.run([exe, "validate", *good], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 4 and all(ln.startswith("dmgplan: ok: ") for ln in lines)
    assert subprocess.run([exe, "validate", "-q", good[0]], capture_output=True, text=True).stderr == ""
    for f, phrase in ((FILES / "dangling_edge.dmg.json", "$.edges[42].v"),
                      (FILES / "unknown_version.dmg.json", "unknown document kind"),
                      (FILES / "ft_good.csv", "not valid JSON"),
                      (tmp_path / "missing.json", "file not found")):
        r = subprocess.run([exe, "validate", str(f)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, (f, r.stderr)
        assert "Traceback" not in r.stderr and phrase in r.stderr, r.stderr
        check_one_error_line(r.stderr, 2, str(f))
