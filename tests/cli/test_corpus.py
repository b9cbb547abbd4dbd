"""The bad-input corpus (tests/corpus/): every case through the installed CLI, as a subprocess.

For each case of tests/corpus/cases.yaml: the exit code is the expected one (2 bad input, 1
infeasible, 0 ok), there is never a traceback, an error is exactly one ``dmgplan: error:`` line on
stderr, the last (after optional ``dmgplan: warning:`` lines; an infeasible problem, found after work
began, may also show ``dmgplan:`` status lines such as mesh repairs), the expected phrase is in the
message, and a failed command leaves no file behind (no output, no temporary file).
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from support import CORPUS, DMGPLAN, check_one_error_line

FILES = CORPUS / "files"
CASES = yaml.safe_load((CORPUS / "cases.yaml").read_text())


@pytest.fixture(scope="session")
def corpus_cache(tmp_path_factory) -> Path:
    """One DMG cache per test process, shared by its corpus cases (they all build at 20 mm / 20 deg)."""
    return tmp_path_factory.mktemp("corpus-cache")


def run_case(case: dict, tmp: Path, cache: Path) -> subprocess.CompletedProcess:
    subst = {"{files}": str(FILES), "{tmp}": str(tmp), "{out}": str(tmp / "out.json")}
    args = []
    for word in shlex.split(case["args"]):
        for k, v in subst.items():
            word = word.replace(k, v)
        args.append(word)
    env = dict(os.environ, DMGPLAN_CACHE=str(cache), COLUMNS="100")
    env.pop("DMGPLAN_DEBUG", None)
    return subprocess.run([DMGPLAN, *args], cwd=tmp, env=env, capture_output=True, text=True, timeout=120)


def check_case(case: dict, r: subprocess.CompletedProcess, tmp: Path) -> None:
    """All the corpus rules for one case; raises AssertionError with a readable reason."""
    where = f"[{case['id']}] dmgplan {case['args']}\nexit {r.returncode}\nstderr:\n{r.stderr}"
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, where
    assert r.returncode == case["exit"], where
    phrase = case.get("phrase")
    if phrase is not None:
        assert phrase.lower() in r.stderr.lower(), f"phrase {phrase!r} missing: {where}"
    leftovers = sorted(p.name for p in tmp.iterdir() if p.name.endswith(".tmp"))
    assert not leftovers, f"temporary files left: {leftovers}: {where}"
    if r.returncode != 0:
        written = sorted(p.name for p in tmp.iterdir())
        assert case.get("output") or not written, f"a failed command left files {written}: {where}"
        if case.get("lines", "one") == "one":
            check_one_error_line(r.stderr, r.returncode, where)


@pytest.mark.slow  # a fresh process per case; .ci/run runs the slow tests
@pytest.mark.parametrize("case", [pytest.param(c, id=c["id"]) for c in CASES])
def test_corpus_case(case, tmp_path, corpus_cache):
    work = tmp_path / "work"
    work.mkdir()
    r = run_case(case, work, corpus_cache)
    check_case(case, r, work)


def test_corpus_is_well_formed():
    """Unique ids, known keys, every referenced corpus file exists, 50+ cases, errors have a phrase."""
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids)), [i for i in ids if ids.count(i) > 1]
    assert len(CASES) >= 50
    allowed = {"id", "why", "args", "exit", "phrase", "lines", "output"}
    for c in CASES:
        assert set(c) <= allowed, (c["id"], set(c) - allowed)
        assert c["exit"] in (0, 1, 2), c["id"]
        if c["exit"] != 0:
            assert c.get("phrase"), f"{c['id']}: an error case needs a phrase"
        for word in shlex.split(c["args"]):
            if word.startswith("{files}/") and "no_such" not in word:
                assert (FILES / word[len("{files}/"):]).exists(), (c["id"], word)


def test_corpus_files_are_reproducible(tmp_path):
    """make_corpus.py writes exactly the committed files (byte for byte)."""
    sys.path.insert(0, str(CORPUS))
    try:
        import make_corpus
    finally:
        sys.path.pop(0)
    files = make_corpus.all_files()
    committed = {p.name for p in FILES.iterdir() if p.is_file()}
    assert committed == set(files), sorted(committed ^ set(files))
    for name, content in files.items():
        data = content if isinstance(content, bytes) else content.encode()
        assert (FILES / name).read_bytes() == data, name
