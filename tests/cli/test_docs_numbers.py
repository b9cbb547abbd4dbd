"""The tutorial's numbers are a fresh run's: regenerated and compared in CI (timings aside)."""

from __future__ import annotations

import importlib.util

import pytest
from support import DOCS, ROOT

SCRIPT = DOCS / "make_figures.py"


def _load():
    spec = importlib.util.spec_from_file_location("make_figures_check", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_timings_are_masked_and_other_numbers_compared():
    mf = _load()
    assert mf.masked("built in 0.12 s; plan duration 4.8 s; median 8.1 ms") == ["built <time>; plan duration 4.8 s; <time>"]
    assert mf.masked("build       1.312 s, dmgplan 0.1.0") == ["<time>, dmgplan 0.1.0"]
    assert mf.drift("COM z 2.53 mm\nbuilt in 1.0 s\n", "COM z 0.84 mm\nbuilt in 2.0 s\n") == ["-COM z 2.53 mm",
                                                                                              "+COM z 0.84 mm"]
    assert mf.drift(f"{mf.MEASURED_ON} x86_64, 2026-01-01\n", f"{mf.MEASURED_ON} arm64, 2027-01-01\n") == []


def test_the_tutorial_imports_the_authors_dmg_from_a_path_that_exists():
    text = (SCRIPT.parent / "tutorial.md").read_text()
    for line in text.splitlines():
        if line.startswith("$ dmgplan import-dmg "):
            folder = line.split()[3]
            assert (ROOT / folder).is_dir(), line


@pytest.mark.slow
def test_docs_tutorial_matches_a_fresh_full_run(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    monkeypatch.setenv("DMGPLAN_CACHE", str(tmp_path / "cache"))
    mf = _load()
    code = mf.main(["--check"])
    assert code == 0, capsys.readouterr().out
