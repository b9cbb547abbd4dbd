"""Docs that run: every command of README's tour and of docs/cli.md, and README's Python code.

The commands are taken from the documents themselves, in order, and run as subprocesses in one
temporary folder per document. Earlier commands create the files that later ones read, as a reader
following the page would. The folder holds a copy of the repository's ``trays/`` and
``tests/data/``, so the documents' relative paths resolve, and a fresh DMG cache.

What counts as a command:

- README, the first ``bash`` block under ``## Tour``: every non-blank line that is not a comment;
- docs/cli.md, every ``console`` block: every line starting with ``$ ``. Other lines are output.

The expected exit code is 0 unless the document says otherwise, either with a trailing comment
``# exits N`` on the command line or, in a console block, with the ``$ echo $?`` line that follows
the command and the number printed under it. A command whose output in the document starts with
``dmgplan: error:`` must state its exit code in one of these ways.

README's ``## From Python`` section: its ``python`` blocks are run, in order, as one script.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from support import ROOT

README = ROOT / "README.md"
CLI_MD = ROOT / "docs" / "cli.md"

_FENCE = re.compile(r"^```(\w*)\s*$")
_EXITS = re.compile(r"#\s*exits\s+(\d+)\s*$")
_TIMEOUT_S = 300


@dataclass
class Command:
    """A shell command of a document, the exit code it should give, and where it is."""

    line: str
    expect: int
    where: str


def code_blocks(text: str) -> list[tuple[str, int, list[str]]]:
    """Fenced blocks of a markdown text: (language, line number of the first line, lines)."""
    blocks, lang, start, body = [], None, 0, []
    for i, line in enumerate(text.splitlines(), 1):
        m = _FENCE.match(line)
        if lang is None and m:
            lang, start, body = m.group(1), i + 1, []
        elif lang is not None and line.startswith("```"):
            blocks.append((lang, start, body))
            lang = None
        elif lang is not None:
            body.append(line)
    assert lang is None, "unterminated code block"
    return blocks


def _section(text: str, heading: str) -> str:
    """The text from ``heading`` (a level-2 heading) to the next level-2 heading."""
    m = re.search(rf"^{re.escape(heading)}\s*$(.*?)(?=^## |\Z)", text, re.M | re.S)
    assert m, f"no section {heading!r}"
    return m.group(1)


def _expect(line: str) -> int:
    m = _EXITS.search(line)
    return int(m.group(1)) if m else 0


def readme_tour(text: str) -> list[Command]:
    """Commands of README's tour: the first bash block under ``## Tour``."""
    lang, start, body = next(b for b in code_blocks(_section(text, "## Tour")) if b[0] == "bash")
    return [Command(s.strip(), _expect(s), f"README.md tour: {s.strip()}")
            for s in body if s.strip() and not s.lstrip().startswith("#")]


def console_commands(text: str, name: str) -> list[Command]:
    """``$ `` commands of the console blocks of a document, with their exit codes."""
    cmds = []
    for lang, start, body in code_blocks(text):
        if lang != "console":
            continue
        i = 0
        while i < len(body):
            line = body[i]
            if not line.startswith("$ "):
                i += 1
                continue
            cmd, expect, j = line[2:].strip(), _expect(line), i + 1
            output = []
            while j < len(body) and not body[j].startswith("$ "):
                output.append(body[j])
                j += 1
            if j < len(body) and body[j].strip() == "$ echo $?":
                assert j + 1 < len(body) and body[j + 1].strip().isdigit(), f"{name}:{start + j}: `echo $?` without a code"
                expect = int(body[j + 1].strip())
                j += 2
            if any(o.startswith("dmgplan: error:") for o in output):
                assert expect != 0, f"{name}:{start + i}: `{cmd}` shows an error but states no exit code"
            cmds.append(Command(cmd, expect, f"{name}:{start + i}: {cmd}"))
            i = j
    return cmds


def python_blocks(text: str, heading: str) -> str:
    """The ``python`` blocks of a section, joined."""
    return "\n".join("\n".join(body) for lang, _, body in code_blocks(_section(text, heading)) if lang == "python")


@pytest.fixture
def workdir(tmp_path) -> Path:
    """A folder laid out like the repository root for the documents' relative paths."""
    shutil.copytree(ROOT / "trays", tmp_path / "trays", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests" / "data", tmp_path / "tests" / "data")
    return tmp_path


def _env(workdir: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("DMGPLAN_")}
    env["DMGPLAN_CACHE"] = str(workdir / "cache")
    # `dmgplan` and `python` in a document are the ones of this interpreter's environment
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def run_all(cmds: list[Command], workdir: Path) -> list[str]:
    """Run the commands in order; return a description of each one that gave the wrong exit code."""
    bash = shutil.which("bash")
    assert bash, "bash is needed to run the documents' commands"
    env, failures = _env(workdir), []
    for c in cmds:
        p = subprocess.run([bash, "-o", "pipefail", "-c", c.line], cwd=workdir, env=env, capture_output=True,
                           text=True, timeout=_TIMEOUT_S)
        if p.returncode != c.expect:
            failures.append(f"{c.where}\n  exit {p.returncode}, expected {c.expect}\n  stderr: {p.stderr.strip()[-600:]}")
    return failures


# ---------------------------------------------------------------------------- the extraction itself
def test_extraction_reads_exit_codes_and_skips_output():
    """Hand-made documents: the rules of the module docstring, independent of the real docs."""
    doc = "\n".join([
        "```console", "$ dmgplan a", "some output", "$ dmgplan b --bad", "dmgplan: error: no", "$ echo $?", "2",
        "$ dmgplan c   # exits 1", "```", "```", "$ not console", "```",
    ])
    got = [(c.line, c.expect) for c in console_commands(doc, "x.md")]
    assert got == [("dmgplan a", 0), ("dmgplan b --bad", 2), ("dmgplan c   # exits 1", 1)]
    readme = "## Tour\n\n```bash\ndmgplan x   # comment\n\n# a comment line\ndmgplan y  # exits 1\n```\n## Next\n"
    assert [(c.line, c.expect) for c in readme_tour(readme)] == [("dmgplan x   # comment", 0), ("dmgplan y  # exits 1", 1)]


def test_an_error_without_a_stated_exit_code_is_refused():
    with pytest.raises(AssertionError, match="states no exit code"):
        console_commands("```console\n$ dmgplan z\ndmgplan: error: bad\n```\n", "x.md")


def test_the_documents_have_commands():
    """Guards the extraction against a renamed heading or fence: the tests below would pass empty."""
    tour = readme_tour(README.read_text())
    cli = console_commands(CLI_MD.read_text(), "docs/cli.md")
    assert len(tour) >= 15 and all(c.line.startswith(("dmgplan ", "printf ")) for c in tour)
    assert len(cli) >= 20 and sum(c.expect != 0 for c in cli) >= 4
    assert "Planner(" in python_blocks(README.read_text(), "## From Python")


# ---------------------------------------------------------------------------- running the docs
@pytest.mark.slow  # many fresh Python processes; .ci/run runs the slow tests too
def test_readme_tour_runs(workdir):
    failures = run_all(readme_tour(README.read_text()), workdir)
    assert not failures, "README's tour:\n" + "\n".join(failures)
    assert (workdir / "plan.json").is_file() and (workdir / "plans.jsonl").is_file()


_WRITE = re.compile(r"^<!-- write (\S+)\n(.*?)^-->\n", re.S | re.M)


@pytest.mark.slow  # many fresh Python processes; .ci/run runs the slow tests too
def test_cli_md_runs(workdir):
    # the files the page's template writes (the page shows them with `$ cat FILE` where it uses them)
    for name, body in _WRITE.findall((ROOT / "docs" / "cli.template.md").read_text()):
        (workdir / name).write_text(body)
    failures = run_all(console_commands(CLI_MD.read_text(), "docs/cli.md"), workdir)
    assert not failures, "docs/cli.md:\n" + "\n".join(failures)


@pytest.mark.slow  # many fresh Python processes; .ci/run runs the slow tests too
def test_readme_python_runs(workdir):
    code = python_blocks(README.read_text(), "## From Python")
    p = subprocess.run([sys.executable, "-c", code], cwd=workdir, env=_env(workdir), capture_output=True, text=True,
                       timeout=_TIMEOUT_S)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip(), "the README's Python code printed nothing"


# ---------------------------------------------------------------------------- links into theory.md
_THEORY_LINK = re.compile(r"theory\.md#([A-Za-z0-9_-]+)")
_ANCHOR = re.compile(r'<a id="([A-Za-z0-9_-]+)"></a>')


def test_every_link_into_theory_md_has_its_anchor():
    """Docstrings, docs and tests cite sections of docs/theory.md by anchor (``#wrench-model``); each must exist."""
    anchors = set(_ANCHOR.findall((ROOT / "docs" / "theory.md").read_text()))
    assert {"wrench-model", "problem-1", "algorithm-1", "kalman-filter", "control-basis", "tray-gaits"} <= anchors
    files = [README, *(p for d in ("dmgplan", "cli", "docs", "tests", "benchmarks", "examples")
                      for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".md", ".json"))]
    missing = sorted({f"{p.relative_to(ROOT)}: #{a}" for p in files for a in _THEORY_LINK.findall(p.read_text())
                      if a not in anchors})
    assert not missing, "links to missing sections of docs/theory.md:\n" + "\n".join(missing)
