"""A newcomer's first hour, item by item: each test runs what a new user runs and checks what they see.

One test per item (``test_item01_...`` to ``test_item12_...``); the detailed cases of each item are in
the other ``test_newcomer_*.py`` modules. ``--out`` is tried against a FIFO, a symbolic link and a
pseudo-terminal this test opens itself, all in a temporary folder: no test writes to a device path
of the machine. Commands run through the command line (in-process, as typed), and through the
installed ``dmgplan`` where a terminal or a pipe matters.
"""

from __future__ import annotations

import json
import os
import shlex
import stat
import subprocess
import time
from pathlib import Path

import pytest
import trimesh
from dmgplan_cli.main import app, load_command
from support import DMGPLAN, DOCS, ROOT, fifo_reader, on_a_terminal
from typer.testing import CliRunner

COARSE = ["--step", "20", "--angle-step", "20"]


def run(*args, input=None, cwd: Path | None = None):
    """``dmgplan ARGS`` as typed (in-process); (exit code, stdout, stderr)."""
    old = Path.cwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        r = CliRunner().invoke(app, [str(a) for a in args], input=input)
    finally:
        os.chdir(old)
    return r.exit_code, r.stdout, r.stderr






@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A user's folder: their 300 x 200 x 6 mm plate (mm and m), a coarse DMG, a plan, a log and its estimate."""
    d = tmp_path_factory.mktemp("first_hour")
    trimesh.creation.box((300, 200, 6)).export(d / "plate_mm.stl")
    trimesh.creation.box((0.3, 0.2, 0.006)).export(d / "plate_m.stl")
    for args in (["build", *COARSE, "--out", "d.json"],
                 ["balance", "--dmg", "d.json", "--com", 0.05, 0.02, "--mass", 0.25, "--out", "plan.json"],
                 ["simulate", "--com", 0.04, -0.03, "--mass", 0.3, "--samples", 100, "--noise-force", 0.05,
                  "--seed", 1, "--out", "log.csv"],
                 ["estimate", "log.csv", "--out", "est.json"]):
        code, _, err = run(*args, "-q", cwd=d)
        assert code == 0, err
    return d


def test_item01_out_writes_through_a_fifo_a_symlink_and_a_pty(work, tmp_path):
    # a FIFO with a reader: the reader gets the whole document, the FIFO stays a FIFO
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list = []
    th = fifo_reader(fifo, got)
    p = subprocess.run([DMGPLAN, "estimate", str(work / "log.csv"), "--summary", "--out", str(fifo), "-q"],
                       capture_output=True, text=True, timeout=120)
    th.join(30)
    assert p.returncode == 0, p.stderr
    assert json.loads(got[0])["schema"] == "dmgplan.estimate/1" and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    # a symbolic link: its target is written, the link stays
    (tmp_path / "target.json").write_text("old\n")
    (tmp_path / "link.json").symlink_to("target.json")
    code, _, err = run("balance", "--dmg", work / "d.json", "--com", 0.05, 0.02, "--mass", 0.25, "-o",
                       tmp_path / "link.json", "-q")
    assert code == 0, err
    assert (tmp_path / "link.json").is_symlink()
    assert json.loads((tmp_path / "target.json").read_text())["schema"] == "dmgplan.plan/1"
    # a terminal (this test's own pseudo-terminal, reached through a link in the folder): written through
    master, slave = os.openpty()
    try:
        tty = tmp_path / "tty"
        tty.symlink_to(os.ttyname(slave))
        p = subprocess.run([DMGPLAN, "estimate", str(work / "log.csv"), "--summary", "--out", str(tty), "-q"],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        os.set_blocking(master, False)
        shown = b""
        deadline = time.monotonic() + 10
        while b'"schema"' not in shown and time.monotonic() < deadline:
            try:
                shown += os.read(master, 65536)
            except BlockingIOError:
                time.sleep(0.05)
        assert b'"schema": "dmgplan.estimate/1"' in shown and stat.S_ISCHR(os.stat(tty).st_mode) and tty.is_symlink()
    finally:
        os.close(slave)
        os.close(master)
    # a folder is refused, '-' is stdout
    code, _, err = run("estimate", work / "log.csv", "--out", tmp_path)
    assert code == 2 and "--out" in err and "it is a folder" in err
    code, out, _ = run("estimate", work / "log.csv", "--summary", "--out", "-", "-q")
    assert code == 0 and json.loads(out)["schema"] == "dmgplan.estimate/1"


def test_item02_a_mesh_in_millimetres_and_a_minimal_yaml(work):
    code, _, err = run("balance", work / "plate_mm.stl", "--com", 0.01, 0.0, "--mass", 0.1, *COARSE)
    assert code == 2 and "--units" in err and "no unit given and the mesh is 300 units across" in err
    for given in (["--units", "mm"], ["--scale", "0.001", "--units", "m"]):
        code, _, err = run("balance", "--tray", work / "plate_mm.stl", *given, "--com", 0.01, 0.0, "--mass", 0.1,
                           *COARSE, "-o", work / "p2.json")
        assert code == 0, (given, err)
    (work / "min.yaml").write_text("mesh: plate_mm.stl\nunits: mm\n")
    code, _, err = run("balance", work / "min.yaml", "--com", 0.01, 0.0, "--mass", 0.1, *COARSE, "-o", work / "p3.json")
    assert code == 0 and "min: assumed gripper: yumi (none given); mass 0.972 kg" in err, err
    (work / "bad.yaml").write_text("units: mm\nregions: {1: {rect: [-150, -100, 0, 100]}}\n")
    code, _, err = run("build", work / "bad.yaml")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "2 required key(s) missing" in err and "'mesh'" in err and "'regions.2'" in err


def test_item03_assumed_defaults_are_said_and_an_impossible_load_is_plain(work):
    code, _, err = run("build", work / "plate_mm.stl", "--units", "mm", *COARSE, "-o", work / "pd.json")
    assert code == 0 and err.count("assumed gripper: yumi (none given)") == 1, err
    args = ("balance", work / "plate_m.stl", "--com", 0.05, 0.02, "--mass", 0.25, *COARSE, "-o", work / "pm.json")
    code, _, err = run(*args)
    # 0.972 kg of aluminium + 0.25 kg = 1.222 kg: 11.98 N, more than two 4.90 N arms carry in any grasp pair
    assert code == 0 and "mass 0.972 kg (the mesh's volume x aluminium, 2700 kg/m^3)" in err
    assert "the load (1.222 kg, 11.98 N) is beyond what the two arms can carry in any grasp pair" in err
    plan = json.loads((work / "pm.json").read_text())
    assert plan["beyond_capacity"].startswith("the load (1.222 kg") and len(plan["tray"]["assumed"]) == 5
    code, _, err = run(*args[:-1], work / "pm_strict.json", "--strict")
    assert code == 1 and err.strip().splitlines()[-1].startswith("dmgplan: error: the load (1.222 kg")
    assert not (work / "pm_strict.json").exists()


def test_item04_one_com_rule_and_one_wording_everywhere(work):
    said = set()
    for cmd in (["balance", *COARSE], ["gait", *COARSE], ["simulate", "--samples", "3"]):
        code, _, err = run(*cmd, "--com", 0.3, 0.0, "--mass", 0.02, "-o", work / "c.out")
        assert code == 0, err
        said.add(next(x for x in err.splitlines() if "outside the tray's footprint" in x))
        code, _, err = run(*cmd, "--com", 0.05, 0.02, 0.5, "--mass", 0.2, "-o", work / "c.out")
        assert code == 2 and "--com: the COM [0.05, 0.02, 0.5] m is far outside the tray" in err, err
    assert said == {"dmgplan: warning: the COM [0.3, 0.0, 0.0025] m lies 136 mm outside the tray's footprint "
                    "(x -0.136..0.164, y -0.100..0.100 m, tray frame): an overhanging load; is it in metres?"}
    # a box without a mass and no --mass: planned with 0 kg of objects, and said
    code, _, err = run("balance", "--com", 0.05, 0.02, "--mode", "force", "--object-box", 0.1, 0.0, 0.055, 0.06, 0.06,
                       0.1, *COARSE, "-o", work / "f.json")
    assert code == 0 and "box1 weigh(s) 0 kg" in err and "the objects' mass is 0 but the COM" in err


def test_item05_terminals_get_summaries_and_pipes_compact_json(work):
    code, shown = on_a_terminal(["estimate", "log.csv"], work, env={"DMGPLAN_CACHE": str(work / "cache")})
    assert code == 0 and len(shown.strip().splitlines()) == 2, shown
    assert "is not printed on a terminal" in shown and "dmgplan: COM [" in shown
    p = subprocess.run([DMGPLAN, "estimate", "log.csv", "-q"], cwd=work, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and json.loads(p.stdout)["n_samples"] == 100 and p.stdout.count("\n") < 60
    code, out, _ = run("estimate", work / "log.csv", "--series", "-q")
    doc = json.loads(out)  # one line per sample of each series, not one per number
    assert len(doc["samples"]["t"]) == 100 and out.count("\n") * 3 < json.dumps(doc, indent=1).count("\n")
    code, out, _ = run("path", "--dmg", work / "d.json", "--from", 3, "--to", 60, "-q")
    assert all(len(line) < 200 for line in out.splitlines())
    assert out.count("\n") * 3 < json.dumps(json.loads(out), indent=1).count("\n")  # one line per point, not per number


def test_item06_labelled_progress_bars_on_a_terminal_only(work):
    code, shown = on_a_terminal(["build", "--step", "8", "--angle-step", "10", "--out", "b8.json"], work, env={"DMGPLAN_CACHE": str(work / "cache")})
    assert code == 0, shown
    assert "building the DMG of paper_tray" in shown and "elapsed," in shown and " left" in shown
    code, shown = on_a_terminal(["show", "plan.json", "--out", "plan.gif", "--max-frames", "30"], work, env={"DMGPLAN_CACHE": str(work / "cache")})
    assert code == 0 and "drawing plan.gif" in shown and "frames" in shown, shown
    assert "encoding 30 frames as GIF (plan.gif)" in shown, shown  # the encoding has a label of its own
    p = subprocess.run([DMGPLAN, "build", "--step", "9", "--angle-step", "10", "--out", "b9.json"],
                       cwd=work, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "building the DMG" not in p.stderr  # no bar off a terminal


def test_item07_one_convention(work):
    a = run("build", "l_plate", *COARSE, "--out", work / "a.json", "-q")
    b = run("build", "--tray", "l_plate", *COARSE, "--out", work / "b.json", "-q")
    assert a[0] == b[0] == 0
    assert json.loads((work / "a.json").read_text())["nodes"] == json.loads((work / "b.json").read_text())["nodes"]
    nodes = set()
    for step in ("20", "20mm", "0.02m"):
        assert run("build", "--step", step, "--angle-step", "20deg", "--out", work / "s.json", "-q")[0] == 0
        nodes.add(len(json.loads((work / "s.json").read_text())["nodes"]))
    assert len(nodes) == 1
    box = [0.0, -0.09, 0.02, 0.04, 0.04, 0.03]
    new = run("path", "--dmg", work / "d.json", "--from", 3, "--to", 60, "--object-box", *box, "-q")
    old = run("path", "--dmg", work / "d.json", "--from", 3, "--to", 60, "--obstacle-box", *box, "-q")
    assert new[0] == 0 and new[1] == old[1]
    code, _, err = run("place", "--size", 0.06, 0.06, 0.08, "--mass", 0.3, *COARSE, "--grid-step", 40, "-o",
                       work / "pl.json")
    assert code == 0 and json.loads((work / "pl.json").read_text())["grid"]["step_m"] == 0.04
    assert "mm:" in err and "computed in" in err and "% of the limits" in err
    code, _, err = run("balance", "--dmg", work / "d.json", "--com", 0.05, 0.02, "--mass", 0.25, "-o", work / "q.json")
    assert "plan duration" in err and " N m" in err


def test_item08_show_draws_every_document(work):
    assert run("path", "--dmg", work / "d.json", "--from", 3, "--to", 60, "--out", work / "path.json", "-q")[0] == 0
    assert run("verify", work / "plan.json", "--out", work / "verify.json", "-q")[0] == 0
    (work / "coms.csv").write_text("x,y,mass\n0.01,0,0.1\n0.03,0.01,0.2\n")
    assert run("balance", "--com-file", work / "coms.csv", "--dmg", work / "d.json", "--out", work / "b.jsonl",
               "-q")[0] == 0
    for src, out, kind in (("est.json", "e.svg", "estimate"), ("b.jsonl", "b.pdf", "batch"), ("d.json", "d.png", "dmg"),
                           ("path.json", "p.svg", "path"), ("verify.json", "v.pdf", "verify"),
                           ("log.csv", "l.png", "log"), ("plan.json", "plan.pdf", "plan")):
        code, _, err = run("show", work / src, "--out", work / out)
        assert code == 0 and f"({kind})" in err, (src, err)
        assert (work / out).read_bytes()[:4] in (b"\x89PNG", b"<?xm", b"%PDF")


def _svg_texts(path: Path) -> str:
    return path.read_text()  # matplotlib writes each text as a comment before its glyphs


def test_item09_figures_say_what_they_draw(work):
    pytest.importorskip("matplotlib")
    assert run("show", work / "plan.json", "--out", work / "plan.svg", "-q")[0] == 0
    svg = _svg_texts(work / "plan.svg")
    for label in ("gripper outline at the start (dashed)", "gripper outline at the target (solid)", "targets joined"):
        assert f"<!-- {label} -->" in svg, label
    assert run("place", "--size", 0.06, 0.06, 0.08, "--mass", 0.3, *COARSE, "--grid-step", 20, "-o", work / "pl.json",
               "-q")[0] == 0
    assert run("show", work / "pl.json", "--out", work / "pl.svg", "-q")[0] == 0
    assert "<!-- off the tray's face -->" in _svg_texts(work / "pl.svg")
    code, _, err = run("estimate", work / "log.csv", "--plot", work / "conv.svg", "--truth", 0.04, -0.03, 0.0025, "-q",
                       "-o", work / "e.json")
    assert code == 0, err
    assert "<!-- true COM -->" in _svg_texts(work / "conv.svg") and "<!-- 2 sigma (clipped) -->" in _svg_texts(work / "conv.svg")
    code, _, err = run("show", work / "plan.json", "--out", work / "a.gif", "--max-frames", 5)
    from PIL import Image

    assert code == 0 and f"{1000 / Image.open(work / 'a.gif').info['duration']:.1f} fps" in err
    from dmgplan.model.tray import Tray
    from dmgplan.viz.animate import animation_figure

    top = animation_figure(json.loads((work / "plan.json").read_text()), Tray.load()).fig.axes[0]
    assert top.get_legend() is not None and len(top.get_legend().get_texts()) >= 3


def test_item10_docs_numbers_come_from_runs_and_drift_is_caught(tmp_path):
    import importlib.util
    import sys

    sys.path.insert(0, str(DOCS))
    spec = importlib.util.spec_from_file_location("make_docs_first_hour", DOCS / "make_docs.py")
    md = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(md)
    # every page showing a command's output is generated from a run
    for page in sorted(DOCS.glob("*.md")):
        if page.name.endswith(".template.md"):
            continue
        text = page.read_text()
        if "\n$ dmgplan " in text or "\ndmgplan: " in text:
            assert text.startswith("<!-- Generated by docs/make_"), f"{page.name} shows outputs but is not generated"
    # a fresh run of a page matches it, and a changed number (not a timing) is caught
    work = tmp_path / "w"
    work.mkdir()
    for sub in ("trays", "tests/data"):
        (work / sub).parent.mkdir(parents=True, exist_ok=True)
        (work / sub).symlink_to(ROOT / sub, target_is_directory=True)
    fresh = md.render("dmg_import", (DOCS / "dmg_import.template.md").read_text(), work)
    committed = md.page_path("dmg_import").read_text()
    assert md.mf.drift(committed, fresh) == []
    assert md.mf.drift(committed.replace("84 nodes on 80", "85 nodes on 80"), fresh)
    assert md.mf.drift("built in 0.27 s\n", "built in 0.61 s\n") == []  # a timing is not compared
    for name in md.PAGES:  # a page with timings names the machine and date they were measured on
        text = md.page_path(name).read_text()
        if any(md.mf.TIMING.search(x) and "$ dmgplan" not in x for x in text.splitlines()):
            assert md.mf.MEASURED_ON in text or "Measured on" in text or "measured on" in text, name
    tutorial = (DOCS / "tutorial.md").read_text()
    folders = [x.split()[3] for x in tutorial.splitlines() if x.startswith("$ dmgplan import-dmg ")]
    assert folders and all((ROOT / f).is_dir() for f in folders)


def _examples(name: str) -> list[str]:
    return [p[len("Example: "):].strip() for p in (load_command(name).help or "").split("\n\n")
            if p.startswith("Example: dmgplan ")]


def test_item11_the_gait_help_example_runs_as_shown(tmp_path):
    """The example the issue found failing; every other command's examples: tests/cli/test_help_examples.py (slow)."""
    lines = _examples("gait")
    assert lines
    for line in lines:
        code, _, err = run(*shlex.split(line)[1:], cwd=tmp_path)
        assert code == 0, f"{line}: {err}"
    assert json.loads((tmp_path / "gait.json").read_text())["schema"] == "dmgplan.gait/1"


def test_item12_small_habits(work):
    code, _, err = run("balanc")
    assert code == 2 and "No such command 'balanc'. Did you mean 'balance'?" in err
    code, out, _ = run("--show-completion", "bash")
    assert code == 0 and "_dmgplan_completion()" in out
    code, _, err = run("validate", work / "plan.json", "-", work / "d.json", input=(work / "est.json").read_text())
    assert code == 0 and len([x for x in err.splitlines() if x.startswith("dmgplan: ok: ")]) == 3, err
    code, _, err = run("-v", "balance", "--com", 0.05, 0.02, "--mass", 0.2, *COARSE, "-o", work / "vb.json")
    assert code == 0 and "dmgplan: debug: tray paper_tray: mesh" in err and "dmgplan: debug: DMG of paper_tray" in err
    code, _, err = run("balance", "--com", 0.05, 0.02, "--mass", 0.2, *COARSE, "-o", work / "vb.json")
    assert code == 0 and "debug" not in err
    code, _, err = run("validate", work / "plan.json", "--log-level", "warning")
    assert code == 0 and err == ""
    code, out, err = run("verify", work / "plan.json")
    assert code == 0 and "the DMG given" not in out + err
    said = set()
    for cmd in (["balance", "--com", 0.0, 0.0, *COARSE], ["gait", "--com", 0.0, 0.0, *COARSE],
                ["simulate", "--com", 0.0, 0.0], ["place", "--size", 0.05, 0.05, 0.05, *COARSE]):
        code, _, err = run(*cmd, "--mass", -1)
        assert code == 2, err
        said.add(err.strip())
    # one wording; place's new box must weigh something (> 0), the others' objects may weigh nothing (>= 0)
    assert said == {"dmgplan: error: --mass must be a finite number >= 0 kg, got -1",
                    "dmgplan: error: --mass must be a finite number > 0 kg, got -1"}, said
    for name in ("estimate", "import-dmg"):
        assert _examples(name), name
    code, out, _ = run("import-dmg", "--help")
    assert code == 0 and "Example: dmgplan import-dmg" in " ".join(out.split())
