"""Failure behaviour as a feature: atomic outputs, Ctrl-C, a shared DMG cache, byte-identical output.

- every output file goes through :func:`dmgplan.core.jsonio.atomic_write` (a static audit of the sources,
  and the write itself interrupted);
- SIGINT during a long ``dmgplan build`` exits 130 with a message and leaves no file;
- two ``dmgplan balance`` processes filling the same fresh cache at once both succeed;
- the same inputs and seed give byte-identical output (``DMGPLAN_DETERMINISTIC=1`` zeroes the
  timings, which are the only fields that differ between runs).
See docs/reliability.md.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import DMGPLAN, PACKAGE, ROOT

from dmgplan.core.jsonio import atomic_write, dumps
from dmgplan.dmg.graph import DMG

COARSE = ["--step", "20", "--angle-step", "20"]


def _env(cache: Path, **extra) -> dict:
    env = dict(os.environ, DMGPLAN_CACHE=str(cache), **extra)
    env.pop("DMGPLAN_DEBUG", None)
    return env


def _default_sigint():
    # a child started from a shell in the background inherits SIGINT ignored; restore the default so
    # that Python installs its KeyboardInterrupt handler, as in an interactive terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


# ---------------------------------------------------------------------------------------- atomic outputs
WRITE_CALLS = re.compile(r"\.write_text\(|\.write_bytes\(|\bopen\([^)]*['\"][wax]b?['\"]|\.open\(['\"][wax]|savefig\((?!buf\b)")


def test_every_output_goes_through_atomic_write():
    """No module of the library or the CLI writes a file except through jsonio.atomic_write (figures are
    rendered to a buffer first)."""
    offenders = []
    for base in (ROOT / "dmgplan", ROOT / "cli" / "dmgplan_cli"):
        for f in sorted(base.rglob("*.py")):
            if f.name == "jsonio.py":
                continue
            for i, line in enumerate(f.read_text().splitlines(), start=1):
                if WRITE_CALLS.search(line.split("#")[0]):
                    offenders.append(f"{f.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "plan.json"
    target.write_text("old\n")

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", boom)  # interrupted after the data, before the rename
    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, "new\n" * 1000)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_atomic_write_refuses_a_folder_and_a_missing_folder(tmp_path):
    from dmgplan.errors import InputError

    with pytest.raises(InputError, match="it is a folder"):
        atomic_write(tmp_path, "x")
    with pytest.raises(InputError, match="does not exist"):
        atomic_write(tmp_path / "no" / "x.json", "x")
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------- Ctrl-C
def _loaded(pid: int, name: str) -> bool:
    try:
        return name in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return True  # no /proc: rely on the delay alone


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigint_during_a_build_exits_130_and_leaves_no_file(tmp_path):
    out = tmp_path / "fine.dmg.json"
    # 1 mm / 2 deg: a build of several seconds, so the signal lands in it on a fast or a loaded machine
    p = subprocess.Popen([DMGPLAN, "build", "--step", "1", "--angle-step", "2", "--out", str(out)],
                         cwd=tmp_path, env=_env(tmp_path / "cache"), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, preexec_fn=_default_sigint)
    # wait until the build is under way (python-fcl is imported by the build itself), then a little more
    t0 = time.monotonic()
    while p.poll() is None and not _loaded(p.pid, "fcl") and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    time.sleep(0.3)
    assert p.poll() is None, "the build finished before it could be interrupted"
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.strip().splitlines()[-1] == "dmgplan: interrupted; no output file was written"
    # no output, no temporary file, no DMG in the cache: at most the prepared mesh, complete (the
    # signal may come before or after the tray's mesh was prepared)
    assert sorted(f.name for f in tmp_path.iterdir()) in ([], ["cache"])
    cached = sorted(str(f.relative_to(tmp_path)) for f in tmp_path.rglob("*") if f.is_file())
    assert len(cached) <= 1 and all(c.startswith("cache/meshes/") and c.endswith(".npz") for c in cached), cached
    if cached:
        import numpy as np

        with np.load(tmp_path / cached[0]) as z:
            assert {"vertices", "faces", "meta"} <= set(z.files)


# ---------------------------------------------------------------------------------------- the DMG cache
def test_two_processes_fill_one_fresh_cache(tmp_path):
    cache = tmp_path / "cache"
    # the default 5 mm / 5 deg: long enough a build that both processes miss the cache and build
    args = [DMGPLAN, "balance", "--com", "0.05", "0.02", "--step", "5", "--angle-step", "5"]
    env = _env(cache, DMGPLAN_DETERMINISTIC="1")
    procs = [subprocess.Popen([*args, "--out", str(tmp_path / f"plan{i}.json")], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for i in (1, 2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    for rc, stderr in results:
        assert rc == 0, stderr
        assert "Traceback" not in stderr
    entries = sorted(e for e in cache.iterdir() if e.is_file())
    assert [e.name.endswith(".dmg.json") for e in entries] == [True], [e.name for e in entries]
    # and one prepared mesh, which both wrote (atomically: whole files only)
    assert sorted(e.name for e in cache.iterdir() if e.is_dir()) == ["meshes"]
    assert [e.suffix for e in (cache / "meshes").iterdir()] == [".npz"]
    dmg = DMG.load(entries[0])
    assert dmg.n_nodes > 0 and dmg.n_edges > 0
    assert (tmp_path / "plan1.json").read_bytes() == (tmp_path / "plan2.json").read_bytes()
    # a third process reads the entry
    r = subprocess.run([*args, "--out", str(tmp_path / "plan3.json")], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and "DMG from cache" in r.stderr, r.stderr
    assert (tmp_path / "plan3.json").read_bytes() == (tmp_path / "plan1.json").read_bytes()


# ---------------------------------------------------------------------------------------- determinism
TIMING = re.compile(r"(^|_)time_s$")


def _zero_timings(obj):
    if isinstance(obj, dict):
        return {k: 0.0 if TIMING.search(k) and isinstance(v, (int, float)) else _zero_timings(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_zero_timings(v) for v in obj]
    return obj


RUNS = {
    "dmg.json": ["build", *COARSE],
    "log.csv": ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "100", "--noise-force", "0.05",
                "--noise-torque", "0.005", "--seed", "7"],
    "est.json": ["estimate", "log.csv", "--gate", "4"],
    "plan_built.json": ["balance", "--com", "0.05", "0.02", "--mass", "0.2", *COARSE],   # builds the DMG
    "plan_cached.json": ["balance", "--com", "0.05", "0.02", "--mass", "0.2", *COARSE],  # reads it from the cache
    "plan_ft.json": ["balance", "--ft-log", "log.csv", "--dmg", "dmg.json"],
}


def _run_all(work: Path, cache: Path, env_extra: dict, outputs=tuple(RUNS)) -> dict[str, bytes]:
    """The commands of RUNS (in order) in a fresh folder; their outputs' bytes."""
    work.mkdir()
    env = _env(cache, **env_extra)
    for name in outputs:
        args = [*RUNS[name], "--quiet", "--out", name]
        r = subprocess.run([DMGPLAN, *args], cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, (args, r.stderr)
    return {p.name: p.read_bytes() for p in sorted(work.iterdir())}


@pytest.mark.slow  # two full pipelines of fresh processes; .ci/run runs the slow tests
def test_same_inputs_same_bytes(tmp_path):
    """Two runs in fresh folders and caches, with different hash seeds: identical bytes; and the plan
    from a cached DMG equals the plan from the freshly built one."""
    a = _run_all(tmp_path / "a", tmp_path / "cache_a", {"DMGPLAN_DETERMINISTIC": "1", "PYTHONHASHSEED": "1"})
    b = _run_all(tmp_path / "b", tmp_path / "cache_b", {"DMGPLAN_DETERMINISTIC": "1", "PYTHONHASHSEED": "2"})
    assert sorted(a) == sorted(b) == ["dmg.json", "est.json", "log.csv", "plan_built.json", "plan_cached.json", "plan_ft.json"]
    for name in a:
        assert a[name] == b[name], f"{name} differs between runs"
    assert a["plan_built.json"] == a["plan_cached.json"]
    for name in ("dmg.json", "plan_built.json"):
        doc = json.loads(a[name])
        assert all(v == 0.0 for v in _timings(doc)), name
    # without the variable only the timings differ
    c = _run_all(tmp_path / "c", tmp_path / "cache_c", {}, ("dmg.json", "log.csv", "est.json", "plan_built.json"))
    for name in c:
        if name.endswith(".json"):
            assert _zero_timings(json.loads(c[name])) == json.loads(a[name]), name
        else:
            assert c[name] == a[name], name
    assert any(v > 0 for v in _timings(json.loads(c["dmg.json"])))


def _timings(obj):
    if isinstance(obj, dict):
        for k, v in obj.items():
            if TIMING.search(k) and isinstance(v, (int, float)):
                yield v
            else:
                yield from _timings(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _timings(v)


def test_dumps_zeroes_timings_only_in_deterministic_mode(monkeypatch):
    doc = {"build": {"time_s": 1.5, "nodes": 2}, "compute_time_s": 0.25, "duration_s": 3.0, "time_step": 0.1}
    monkeypatch.delenv("DMGPLAN_DETERMINISTIC", raising=False)
    assert json.loads(dumps(doc)) == doc
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "1")
    assert json.loads(dumps(doc)) == {"build": {"time_s": 0.0, "nodes": 2}, "compute_time_s": 0.0, "duration_s": 3.0,
                                      "time_step": 0.1}
    monkeypatch.setenv("DMGPLAN_DETERMINISTIC", "0")
    assert json.loads(dumps(doc)) == doc


# ---------------------------------------------------------------------------- layering
def test_library_error_messages_name_no_cli_flag():
    """The library speaks of its own parameters; only the CLI words them as flags."""
    import ast
    import re

    root = PACKAGE
    flag = re.compile(r"(?<![\w-])--[a-z][a-z-]+")
    offenders = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Raise) and node.exc is not None:
                for sub in ast.walk(node.exc):
                    if isinstance(sub, ast.Constant) and isinstance(sub.value, str) and flag.search(sub.value):
                        offenders.append(f"{path.relative_to(root)}:{sub.lineno}: {sub.value[:60]}")
    assert not offenders, "\n".join(offenders)


def test_import_dmgplan_loads_no_cli_or_plotting_module():
    code = ("import sys, dmgplan; bad = [m for m in ('typer', 'click', 'rich', 'matplotlib') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""
