"""Every example in every ``--help`` runs as shown (in a fresh folder, in the order a user would follow)."""

from __future__ import annotations

import os
import shlex
import subprocess

import pytest
from dmgplan_cli.main import COMMANDS, load_command
from support import DMGPLAN, ROOT

EXE = DMGPLAN
ORDER = ["build", "info", "path", "import-dmg", "simulate", "estimate", "balance", "gait", "place", "show", "export", "joints",
         "verify", "validate"]


def examples(name: str) -> list[str]:
    """The command lines of the ``Example: dmgplan ...`` paragraphs of a command's help."""
    return [p[len("Example: "):].strip() for p in (load_command(name).help or "").split("\n\n")
            if p.startswith("Example: dmgplan ")]


def test_every_command_has_an_example():
    assert set(ORDER) == set(COMMANDS)
    for name in COMMANDS:
        assert examples(name), f"dmgplan {name} --help has no 'Example: dmgplan {name} ...' paragraph"
        assert all(e.startswith(f"dmgplan {name}") for e in examples(name)), examples(name)


@pytest.mark.slow
def test_every_help_example_runs_as_shown(tmp_path):
    import trimesh

    trimesh.creation.box((300, 200, 6)).export(tmp_path / "tray.stl")         # a user's own plate, in mm
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data", target_is_directory=True)
    env = dict(os.environ, DMGPLAN_CACHE=str(tmp_path / "cache"))
    env.pop("DMGPLAN_DEBUG", None)
    (tmp_path / "coms.csv").write_text("x,y\n0.01,0.0\n0.03,0.01\n")
    failures = []
    for name in ORDER:
        for line in examples(name):
            p = subprocess.run([EXE, *shlex.split(line)[1:]], cwd=tmp_path, env=env, capture_output=True, text=True,
                               timeout=600)
            if p.returncode != 0:
                failures.append(f"{line}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
            if name == "balance" and not (tmp_path / "plans.jsonl").exists():
                subprocess.run([EXE, "balance", "--com-file", "coms.csv", "--out", "plans.jsonl", "-q"], cwd=tmp_path,
                               env=env, check=True, timeout=600)
    assert not failures, "\n".join(failures)
