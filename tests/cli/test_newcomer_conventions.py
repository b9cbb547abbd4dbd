"""One convention per concept on every command, and the small habits of a command line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from dmgplan_cli.main import COMMANDS, app, load_command
from typer.testing import CliRunner

COARSE = ["--step", "20", "--angle-step", "20"]
TRAY_COMMANDS = ["build", "balance", "gait", "place", "estimate", "simulate", "show", "export", "verify"]


def run(*args, input=None):
    r = CliRunner().invoke(app, [str(a) for a in args], input=input)
    return r.exit_code, r.stdout, r.stderr


def _flags(name: str) -> set[str]:
    return {o for p in load_command(name).params for o in getattr(p, "opts", [])}


@pytest.mark.parametrize("name", TRAY_COMMANDS)
def test_every_command_taking_a_tray_has_tray_units_and_scale(name):
    assert {"--tray", "--units", "--scale"} <= _flags(name)


def test_shared_flags_read_the_same_everywhere():
    """A flag used by several commands is declared once: the same help text on every command."""
    helps: dict[str, set[str]] = {}
    for name in COMMANDS:
        for p in load_command(name).params:
            for o in getattr(p, "opts", []):
                if o in ("--units", "--scale", "--com", "--com-mm", "--object-box", "--object-mass", "--quiet",
                         "--step", "--angle-step", "--no-cache", "--topics", "--sensor-frame"):
                    helps.setdefault(o, set()).add(p.help)
    assert helps and all(len(h) == 1 for h in helps.values()), helps


def test_positional_tray_and_tray_option_are_the_same(tmp_path):
    a = run("build", "l_plate", *COARSE, "--out", tmp_path / "a.json", "-q")
    b = run("build", "--tray", "l_plate", *COARSE, "--out", tmp_path / "b.json", "-q")
    assert a[0] == b[0] == 0
    assert json.loads((tmp_path / "a.json").read_text())["nodes"] == json.loads((tmp_path / "b.json").read_text())["nodes"]
    code, _, err = run("balance", "paper_tray", "--tray", "l_plate", "--com", 0, 0, *COARSE)
    assert code == 2 and "two trays given" in err


def test_object_box_everywhere_and_obstacle_box_as_a_hidden_alias(tmp_path):
    dmg = tmp_path / "d.json"
    assert run("build", *COARSE, "--out", dmg, "-q")[0] == 0
    box = ["0.0", "-0.09", "0.02", "0.04", "0.04", "0.03"]
    new = run("path", "--dmg", dmg, "--from", 3, "--to", 60, "--object-box", *box)
    old = run("path", "--dmg", dmg, "--from", 3, "--to", 60, "--obstacle-box", *box)
    assert new[0] == old[0] == 0 and new[1] == old[1]
    assert "--obstacle-box" not in CliRunner().invoke(app, ["path", "--help"], env={"COLUMNS": "200"}).stdout


@pytest.mark.parametrize("step", ["20", "20mm", "0.02m", "2cm"])
def test_dmg_steps_take_an_explicit_unit(tmp_path, step):
    code, _, err = run("build", "--step", step, "--angle-step", "20deg", "--out", tmp_path / "d.json")
    assert code == 0, err
    assert "at 20 mm / 20 deg" in err


def test_a_bad_step_names_its_unit():
    code, _, err = run("build", "--step", "5 furlongs")
    assert code == 2 and "--step must be a positive length: mm, or with a unit (5mm, 0.005m)" in err


def test_place_step_is_the_dmg_step_and_grid_step_the_grid(tmp_path):
    code, _, err = run("place", "--size", 0.06, 0.06, 0.08, "--mass", 0.3, "--grid-step", 20, "--dmg-step", 20,
                       "--out", tmp_path / "p.json")
    assert code == 0, err
    doc = json.loads((tmp_path / "p.json").read_text())
    assert run("build", "--step", "20", "--out", tmp_path / "d.json", "-q")[0] == 0
    assert doc["dmg"]["nodes"] == len(json.loads((tmp_path / "d.json").read_text())["nodes"])
    assert "computed in" in err and " mm:" in err


def test_messages_name_their_units(tmp_path):
    code, _, err = run("balance", "--com", 0.05, 0.02, "--mass", 0.25, *COARSE, "-o", tmp_path / "p.json")
    assert code == 0 and "plan duration" in err and " mm" in err and "N m" in err
    code, _, err = run("simulate", "--com", 0.04, -0.03, "--samples", 3, "-o", tmp_path / "l.csv")
    assert "COM [40.0, -30.0, 2.5] mm" in err


def test_balance_and_gait_group_their_options_in_panels():
    for name in ("balance", "gait"):
        panels = {getattr(p, "rich_help_panel", None) for p in load_command(name).params}
        assert len(panels - {None}) >= 5, panels


def test_python_m_runs_the_cli():
    for mod in ("dmgplan_cli.main", "dmgplan_cli"):
        p = subprocess.run([sys.executable, "-m", mod, "--help"], capture_output=True, text=True, timeout=60)
        assert p.returncode == 0 and "Commands" in p.stdout, p.stderr


def test_did_you_mean():
    code, _, err = run("balanc")
    assert code == 2 and "Did you mean 'balance'?" in err


def test_verbose_and_log_level(tmp_path):
    code, _, err = run("build", *COARSE, "--out", tmp_path / "d.json", "--log-level", "warning")
    assert code == 0 and err == ""
    code, _, err = run("build", *COARSE, "--out", tmp_path / "d.json", "--log-level", "loud")
    assert code == 2 and "--log-level must be one of debug, info, warning, error" in err
    code, _, err = run("-v", "build", *COARSE, "--out", tmp_path / "d.json")
    assert code == 0 and "built paper_tray" in err


def test_shell_completion(monkeypatch):
    """``--show-completion SHELL`` prints the script (the shell named: a test's process has no login shell to detect)."""
    monkeypatch.setenv("_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION", "1")
    r = CliRunner().invoke(app, ["--show-completion", "bash"])
    assert r.exit_code == 0 and "complete -o default -F _dmgplan_completion dmgplan" in r.stdout, (r.output, r.exception)


def test_validate_checks_every_file_and_reads_stdin(tmp_path):
    good, bad = tmp_path / "d.json", tmp_path / "bad.json"
    assert run("build", *COARSE, "--out", good, "-q")[0] == 0
    bad.write_text('{"schema": "dmgplan.plan/1"}\n')
    code, _, err = run("validate", bad, good, tmp_path / "missing.json")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 4, err   # one line per file, then the count
    assert "bad.json" in lines[0] and "ok" in lines[1] and "missing.json" in lines[2]
    code, _, err = run("validate", "-", input=good.read_text())
    assert code == 0 and "stdin" in err


def test_export_and_verify_read_stdin(tmp_path):
    plan = tmp_path / "p.json"
    assert run("balance", "--com", 0.05, 0.02, "--mass", 0.25, *COARSE, "-o", plan, "-q")[0] == 0
    code, out, err = run("export", "-", "--format", "csv", input=plan.read_text())
    assert code == 0 and out.count("\n") > 10, err
    code, out, err = run("verify", "-", input=plan.read_text())
    assert code == 0 and json.loads(out)["ok"], err


def test_verify_without_dmg_does_not_speak_of_a_dmg_given(tmp_path):
    plan = tmp_path / "p.json"
    assert run("balance", "--com", 0.05, 0.02, *COARSE, "-o", plan, "-q")[0] == 0
    doc = json.loads(plan.read_text())
    doc["dmg"]["identity"] = "0" * 16
    plan.write_text(json.dumps(doc))
    code, _, err = run("verify", plan)
    assert code == 2 and "DMG given" not in err and "give the plan's DMG with --dmg FILE" in err


def test_help_paragraphs_are_not_cut_mid_sentence():
    """Docstring lines are joined into paragraphs: the terminal wraps them, never the source's line ends."""
    for name in COMMANDS:
        text = load_command(name).help
        for para in text.split("\n\n"):
            assert "\n" not in para, (name, para)


def test_estimate_and_import_dmg_help_have_examples():
    for name in ("estimate", "import-dmg"):
        assert "Example: dmgplan " + name in load_command(name).help


def test_the_command_list_is_not_cut_at_80_columns():
    """``dmgplan --help`` at 80 columns: every command's sentence whole (wrapped, never cut with "...")."""
    r = CliRunner().invoke(app, ["--help"], env={"COLUMNS": "80"}, terminal_width=80)
    assert r.exit_code == 0
    text = r.stdout[r.stdout.index("Commands:"):]
    assert "..." not in text and "\\[" not in text
    assert all(len(line) <= 80 for line in text.splitlines())
    joined = " ".join(text.split())
    for name, (_, help_) in COMMANDS.items():
        assert " ".join(help_.replace("\\[", "[").split()) in joined, name


def test_every_command_with_a_dmg_step_has_the_angle_step():
    for name in COMMANDS:
        flags = _flags(name)
        if "--step" in flags:
            assert "--angle-step" in flags, name
