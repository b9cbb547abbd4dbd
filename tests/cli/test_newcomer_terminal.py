"""What a terminal shows: compact JSON, the summary instead of a document on a terminal, labelled progress.

The terminal is a pseudo-terminal this test opens itself (os.openpty); nothing touches the machine's
own device files.
"""

from __future__ import annotations

import json
import subprocess

from dmgplan_cli.main import app
from support import DMGPLAN, on_a_terminal
from typer.testing import CliRunner

EXE = [DMGPLAN]
COARSE = ["--step", "20", "--angle-step", "20"]




def test_no_document_dumped_on_a_terminal_but_data_stays_on_a_pipe(tmp_path):
    code, shown = on_a_terminal(["balance", "--com", "0.05", "0.02", *COARSE], tmp_path)
    assert code == 0, shown
    assert "is not printed on a terminal" in shown and '"schema"' not in shown
    assert "targets g1->node" in shown  # the summary is what a person reads
    r = subprocess.run(EXE + ["balance", "--com", "0.05", "0.02", *COARSE, "-q"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 0 and json.loads(r.stdout)["schema"] == "dmgplan.plan/1"


def test_json_is_compact(tmp_path):
    assert CliRunner().invoke(app, ["build", *COARSE, "--out", str(tmp_path / "d.json"), "-q"]).exit_code == 0
    r = CliRunner().invoke(app, ["path", "--dmg", str(tmp_path / "d.json"), "--from", "3", "--to", "60", "-q"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    one_number_per_line = json.dumps(doc, indent=1).count("\n")
    assert r.stdout.count("\n") * 3 < one_number_per_line  # one line per point, not per number
    assert all(len(line) < 200 for line in r.stdout.splitlines())
    r = CliRunner().invoke(app, ["simulate", "--com", "0.04", "-0.03", "--samples", "500", "--seed", "1",
                                 "--noise-force", "0.05", "--out", str(tmp_path / "log.csv"), "-q"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(app, ["estimate", str(tmp_path / "log.csv"), "-q"])
    assert r.exit_code == 0 and r.stdout.count("\n") < 60  # the per-sample series only with --series
    r = CliRunner().invoke(app, ["estimate", str(tmp_path / "log.csv"), "-q", "--series"])
    doc = json.loads(r.stdout)
    assert len(doc["samples"]["t"]) == 500
    assert r.stdout.count("\n") * 3 < json.dumps(doc, indent=1).count("\n")  # one line per sample at most


def test_labelled_progress_bars_on_a_terminal(tmp_path):
    code, shown = on_a_terminal(["build", "--step", "8", "--angle-step", "10", "--out", "d.json"], tmp_path)
    assert code == 0, shown
    assert "building the DMG of paper_tray" in shown and "points" in shown
    assert "elapsed," in shown and " left" in shown  # the time taken and the time left, each named
    (tmp_path / "coms.csv").write_text("x,y\n" + "".join(f"{0.01 * i:.2f},0.0\n" for i in range(-5, 6)))
    code, shown = on_a_terminal(["balance", "--com-file", "coms.csv", *COARSE, "--out", "p.jsonl"], tmp_path)
    assert code == 0, shown
    assert "11 rows planned" in shown
    assert CliRunner().invoke(app, ["balance", "--com", "0.05", "0.02", "--mass", "0.25", *COARSE, "-q",
                                    "--out", str(tmp_path / "plan.json")]).exit_code == 0
    code, shown = on_a_terminal(["show", "plan.json", "--out", "plan.gif"], tmp_path)
    assert code == 0, shown
    assert "drawing plan.gif" in shown and "frames/s" in shown and "elapsed," in shown  # an animation's frames
    # no bar when stderr is not a terminal
    r = subprocess.run(EXE + ["build", *COARSE, "--out", "e.json"], capture_output=True, text=True, cwd=tmp_path)
    assert "building the DMG" not in r.stderr
