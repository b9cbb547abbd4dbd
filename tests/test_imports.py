"""Each command imports only the heavy libraries it uses, checked in fresh processes.

A command runs in a subprocess through the console-script entry point (``dmgplan_cli.main.run``);
when it has finished, the subprocess prints which of the heavy modules are in ``sys.modules``.
The test asserts presence and absence, never timing (timings are in ``benchmarks/``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

HEAVY = ["numpy", "scipy", "scipy.optimize", "scipy.sparse.csgraph", "trimesh", "networkx", "jsonschema",
         "matplotlib", "typer", "click", "rich", "fcl", "dask", "distributed"]

DRIVER = """
import json, sys
heavy = json.loads(sys.argv[1])
sys.argv = ["dmgplan"] + sys.argv[2:]
code = 0
try:
    from dmgplan_cli.main import run
    run()
except SystemExit as exc:
    code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
sys.stdout.flush()
print("\\nMODULES " + json.dumps({"code": code, "loaded": [m for m in heavy if m in sys.modules]}))
"""


def loaded(*args, cwd=None) -> tuple[int, set[str]]:
    """Run ``dmgplan ARGS`` in a fresh interpreter; (exit code, heavy modules imported)."""
    r = subprocess.run([sys.executable, "-c", DRIVER, json.dumps(HEAVY), *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, timeout=300)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("MODULES ")]
    assert line, (args, r.returncode, r.stderr[-2000:])
    rec = json.loads(line[-1][len("MODULES "):])
    return rec["code"], set(rec["loaded"])


@pytest.fixture(scope="module")
def files(tmp_path_factory, _paper_dmg10) -> dict[str, Path]:
    """A 10 mm / 10 deg DMG of the paper tray and a plan made from it."""
    d = tmp_path_factory.mktemp("imports")
    dmg = d / "paper10.dmg.json"
    _paper_dmg10.save(dmg)
    from dmgplan.core.jsonio import write_json
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner

    plan = Planner(Tray.load(), _paper_dmg10).plan((0.05, 0.02), 0.25)
    write_json(d / "plan.json", plan)
    return {"dmg": dmg, "plan": d / "plan.json", "dir": d}


def test_import_dmgplan_has_no_cli_or_plotting_libraries():
    code = "import sys, dmgplan; print(sorted(m for m in ('typer', 'click', 'rich', 'matplotlib') if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["balance", "--help"]])
def test_version_and_help_import_no_science_library(args):
    code, mods = loaded(*args)
    assert code == 0
    assert not mods & {"scipy", "trimesh", "networkx", "jsonschema", "matplotlib", "fcl", "dask"}, mods
    if len(args) == 1:
        assert "numpy" not in mods  # no command module is imported
    if args == ["--version"]:
        assert "typer" not in mods  # answered before the CLI framework loads


def test_balance_on_a_dmg_file_imports_no_mesh_schema_plot_or_cluster_library(files):
    # the first process to load the tray prepares its mesh (trimesh) and keeps it in the cache ...
    code, mods = loaded("balance", "--com", "0.05", "0.02", "--dmg", files["dmg"], "-q", "--out",
                        files["dir"] / "p0.json")
    assert code == 0 and "trimesh" in mods
    # ... so that every later one plans on arrays alone: no mesh library, no scipy at all
    code, mods = loaded("balance", "--com", "0.05", "0.02", "--dmg", files["dmg"], "-q", "--out",
                        files["dir"] / "p.json")
    assert code == 0
    assert {"numpy", "fcl"} <= mods  # what it does need: arrays, FCL
    assert not mods & {"trimesh", "scipy", "networkx", "jsonschema", "matplotlib", "dask", "distributed", "rich"}, mods
    assert (files["dir"] / "p.json").read_bytes() != b""


def test_balance_with_slsqp_imports_the_optimizer(files):
    code, mods = loaded("balance", "--com", "0.05", "0.02", "--dmg", files["dmg"], "-q", "--solver", "slsqp",
                        "--out", files["dir"] / "p2.json")
    assert code == 0 and "scipy.optimize" in mods


def test_validate_imports_jsonschema_and_no_mesh_or_plot_library(files):
    code, mods = loaded("validate", files["plan"], files["dmg"])
    assert code == 0
    assert "jsonschema" in mods
    assert not mods & {"trimesh", "scipy.optimize", "networkx", "matplotlib"}, mods


def test_info_imports_no_mesh_optimizer_schema_or_plot_library(files):
    code, mods = loaded("info", files["dmg"])
    assert code == 0
    assert not mods & {"trimesh", "scipy.optimize", "jsonschema", "matplotlib"}, mods


def test_build_imports_no_schema_or_plot_library_and_no_mesh_library_once_the_mesh_is_prepared(files):
    args = ("build", "--step", "20", "--angle-step", "20", "-q", "--out", files["dir"] / "b.dmg.json")
    code, mods = loaded(*args)
    assert code == 0
    assert "trimesh" in mods  # it reads the mesh file
    assert not mods & {"jsonschema", "matplotlib", "dask"}, mods
    first = (files["dir"] / "b.dmg.json").read_bytes()
    code, mods = loaded(*[a for a in args if a != "-q"])  # with its summary line (component count)
    assert code == 0
    assert not mods & {"trimesh", "scipy", "networkx", "jsonschema", "matplotlib", "dask"}, mods
    assert _untimed(json.loads(first)) == _untimed(json.loads((files["dir"] / "b.dmg.json").read_text()))


def _untimed(obj):
    """A JSON document without its timing fields (``time_s``, ``*_time_s``)."""
    if isinstance(obj, dict):
        return {k: _untimed(v) for k, v in obj.items() if not (k == "time_s" or k.endswith("_time_s"))}
    if isinstance(obj, list):
        return [_untimed(v) for v in obj]
    return obj


def test_show_imports_matplotlib(files):
    pytest.importorskip("matplotlib")
    code, mods = loaded("show", files["dmg"], "--out", files["dir"] / "dmg.png")
    assert code == 0 and "matplotlib" in mods


def test_command_table_matches_the_commands():
    """``dmgplan --help`` lists the commands from a table (without importing them): it must say what
    each command's own docstring says, and name every command module."""
    from dmgplan_cli import main

    commands = Path(main.__file__).parent / "commands"
    modules = {p.stem for p in commands.glob("*.py") if p.stem != "__init__"}
    assert {mod for mod, _ in main.COMMANDS.values()} == modules
    for name, (_, help_) in main.COMMANDS.items():
        cmd = main.load_command(name)
        assert cmd.name == name
        assert cmd.get_short_help_str(limit=10_000) == help_, name
    r = CliRunner().invoke(main.app, ["--help"])
    assert r.exit_code == 0
    for name in main.COMMANDS:
        assert f"  {name} " in r.stdout
