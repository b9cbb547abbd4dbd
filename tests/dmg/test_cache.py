"""The on-disk DMG cache (dmgplan.dmg.cache); every test points DMGPLAN_CACHE at a temporary folder."""

from __future__ import annotations

import json
import logging
import math
import os
import subprocess
import sys
import textwrap
import time

import pytest

from dmgplan.dmg.cache import cache_dir, cache_key, load_or_build
from dmgplan.dmg.graph import DMG
from dmgplan.model.tray import Tray

STEP, ANGLE = 0.02, math.radians(20)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("DMGPLAN_CACHE", str(d))
    return d


def _entries(cache):
    return sorted(p for p in cache.glob("*.dmg.json"))


def test_cache_dir_follows_the_environment(cache):
    assert cache_dir() == cache


def test_second_call_hits_the_cache(tray, cache):
    first, hit1 = load_or_build(tray, STEP, ANGLE)
    assert not hit1
    files = _entries(cache)
    assert len(files) == 1 and files[0].name.startswith("paper_tray-")
    assert cache_key(tray, STEP, ANGLE) in files[0].name
    stamp = files[0].stat().st_mtime_ns
    second, hit2 = load_or_build(tray, STEP, ANGLE)
    assert hit2
    assert second.equals(first) and first.equals(second)
    assert files[0].stat().st_mtime_ns == stamp  # read, not rewritten
    # another resolution is another entry
    _, hit3 = load_or_build(tray, 0.01, math.radians(10))
    assert not hit3 and len(_entries(cache)) == 2
    # use_cache=False neither reads nor writes
    _, hit4 = load_or_build(tray, STEP, ANGLE, use_cache=False)
    assert not hit4 and len(_entries(cache)) == 2


def test_key_depends_on_what_matters(tray):
    k = cache_key(tray, STEP, ANGLE)
    assert k == cache_key(tray, STEP, ANGLE)
    assert k != cache_key(tray, 0.01, ANGLE)
    assert k != cache_key(tray, STEP, math.radians(10))
    assert k != cache_key(tray, STEP, ANGLE, slide_step=0.001)
    tall = Tray.load("paper_tray_tall")
    assert cache_key(tall, STEP, ANGLE) != k  # another mesh hash


@pytest.mark.parametrize("damage", ["truncate", "garbage", "schema", "empty"])
def test_corrupted_entry_is_rebuilt_with_a_warning(tray, cache, caplog, damage):
    good, _ = load_or_build(tray, STEP, ANGLE)
    (f,) = _entries(cache)
    text = f.read_text()
    if damage == "truncate":
        f.write_text(text[: len(text) // 2])
    elif damage == "garbage":
        f.write_bytes(b"\x00\xff not json")
    elif damage == "schema":
        d = json.loads(text)
        d["schema"] = "dmgplan.dmg/999"
        f.write_text(json.dumps(d))
    else:
        f.write_text("")
    with caplog.at_level(logging.WARNING, logger="dmgplan"):
        again, hit = load_or_build(tray, STEP, ANGLE)
    assert not hit
    assert again.equals(good)
    assert any("rebuilding" in r.getMessage() and r.levelno == logging.WARNING for r in caplog.records)
    # the entry was rewritten and is valid again
    assert DMG.load(f).equals(good)
    assert load_or_build(tray, STEP, ANGLE)[1]


def test_unwritable_cache_still_returns_the_dmg(tray, cache, caplog, monkeypatch):
    """A cache folder that cannot be written (read-only home, full disk) only costs a warning."""
    import dmgplan.core.jsonio

    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(dmgplan.core.jsonio.tempfile, "mkstemp", refuse)
    with caplog.at_level(logging.WARNING, logger="dmgplan"):
        dmg, hit = load_or_build(tray, STEP, ANGLE)
    assert not hit and dmg.n_nodes > 0
    assert any("cache" in r.getMessage() for r in caplog.records if r.levelno == logging.WARNING)
    assert _entries(cache) == []


def test_cache_folder_that_is_a_file(tray, tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("DMGPLAN_CACHE", str(blocker / "sub"))
    dmg, hit = load_or_build(tray, STEP, ANGLE)
    assert not hit and dmg.n_nodes > 0


WORKER = textwrap.dedent(
    """
    import math, os, sys, time
    from dmgplan.dmg.cache import load_or_build
    from dmgplan.model.tray import Tray
    tray = Tray.load("paper_tray")
    go, ready = sys.argv[1], sys.argv[2]
    open(ready, "w").close()
    while not os.path.exists(go):
        time.sleep(0.005)
    dmg, hit = load_or_build(tray, 0.005, math.radians(5))
    print(dmg.n_nodes, dmg.n_edges, hit)
    """
)


def test_two_processes_building_at_once(cache, tmp_path):
    """Both build the 5 mm DMG at the same moment into one cache folder: both succeed, the entry is
    one valid JSON document (atomic rename), and a third reader gets it from the cache."""
    go = tmp_path / "go"
    env = {**os.environ, "DMGPLAN_CACHE": str(cache)}
    procs = [
        subprocess.Popen([sys.executable, "-c", WORKER, str(go), str(tmp_path / f"ready{i}")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        for i in range(2)
    ]
    try:
        # wait until both have imported dmgplan and loaded the tray, then start them together
        deadline = time.monotonic() + 60
        while not all((tmp_path / f"ready{i}").exists() for i in range(2)):
            assert time.monotonic() < deadline and all(p.poll() is None for p in procs), "workers did not start"
            time.sleep(0.01)
        go.write_text("go")
        outs = [p.communicate(timeout=120) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    for p, (_out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    results = [o.split() for o, _ in outs]
    assert results[0][:2] == results[1][:2]
    # both really built (the 5 mm build takes about a second, the start differs by milliseconds)
    assert [r[2] for r in results] == ["False", "False"]
    files = _entries(cache)
    assert len(files) == 1
    json.loads(files[0].read_text())  # valid JSON
    assert not list(cache.glob(".*.tmp"))  # no temp files left behind
    dmg, hit = load_or_build(Tray.load("paper_tray"), 0.005, math.radians(5))
    assert hit and [str(dmg.n_nodes), str(dmg.n_edges)] == results[0][:2]
