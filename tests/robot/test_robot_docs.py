"""docs/robot.md runs: every ``$ `` command of its ``console`` blocks (but ``pip``), in order, in one
folder, with the exit code the page gives (``$ echo $?`` and the number under it; else 0)."""

from __future__ import annotations

import os
import re
import subprocess

import pytest
from support import DOCS

pytest.importorskip("pinocchio")

DOC = DOCS / "robot.md"


def commands(text: str) -> list[tuple[str, int]]:
    out: list[tuple[str, int]] = []
    in_console = False
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("```"):
            in_console = not in_console and line.strip() == "```console"
            continue
        if not in_console or not line.startswith("$ "):
            continue
        cmd = line[2:]
        if cmd.startswith("pip "):
            continue
        if cmd == "echo $?":
            out[-1] = (out[-1][0], int(lines[i + 1].strip()))
            continue
        out.append((cmd, 0))
    return out


def test_the_page_has_its_commands():
    cmds = [c for c, _ in commands(DOC.read_text())]
    assert any(c.startswith("dmgplan joints") for c in cmds) and any("--robot yumi" in c for c in cmds)
    assert any(code == 1 for _, code in commands(DOC.read_text()))


@pytest.mark.slow
def test_every_command_of_docs_robot_runs(tmp_path):
    env = {**os.environ, "DMGPLAN_CACHE": str(tmp_path / "cache")}
    for cmd, code in commands(DOC.read_text()):
        r = subprocess.run(cmd, shell=True, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == code, (cmd, r.stdout[-500:], r.stderr[-500:])
        assert "Traceback" not in r.stderr
        assert not re.search(r"warning", r.stderr, re.I), (cmd, r.stderr)
