"""What tests share besides fixtures: the repository's folders and one way to run the ``dmgplan`` command.

Test modules import it as ``support`` (``tests/`` is on ``sys.path`` through ``tests/conftest.py``):

    from support import DATA, run_cli
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent
"""The ``tests/`` folder."""
ROOT = TESTS.parent
"""The checkout's root (README.md, pyproject.toml)."""
DATA = TESTS / "data"
"""Reference data files (the authors' DMG of the paper tray)."""
AUTHORS_DMG = DATA / "dmg_tray_13_20"
"""The authors' DMG of the paper tray (their text format), step 13 / 20 deg."""
CORPUS = TESTS / "corpus"
"""The bad-input corpus (cases.yaml and its files)."""
TRAYS = ROOT / "trays"
"""Bundled tray configs, meshes and gripper models."""
MESHES = TRAYS / "meshes"
"""Bundled tray meshes."""
PACKAGE = ROOT / "dmgplan"
"""The library's sources."""
EXAMPLES = ROOT / "examples"
"""The paper experiments' scripts."""
DOCS = ROOT / "docs"
"""The documentation (and its scripts)."""


def _find_exe() -> str:
    """The ``dmgplan`` console script of this interpreter's environment, else the one on PATH."""
    here = Path(sys.executable).with_name("dmgplan")
    if here.is_file():
        return str(here)
    found = shutil.which("dmgplan")
    if found is None:
        raise RuntimeError(f"no dmgplan console script next to {sys.executable} or on PATH: pip install -e .")
    return found


DMGPLAN = _find_exe()
"""The path of the ``dmgplan`` console script every subprocess test runs."""


def run_cli(*args: object, cwd: Path | str | None = None, env: Mapping[str, str] | None = None,
            timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:
    """Run ``dmgplan ARGS...`` as a subprocess; text output captured, never raises on an exit code.

    ``env`` replaces the environment (as :func:`subprocess.run`); other keywords go to it too.
    """
    return subprocess.run([DMGPLAN, *map(str, args)], cwd=cwd, env=None if env is None else dict(env),
                          capture_output=True, text=True, timeout=timeout, **kwargs)


def check_one_error_line(stderr: str, code: int, where: str = "") -> None:
    """stderr ends with the only ``dmgplan: error:`` line; before it only ``dmgplan: warning:`` lines,
    and for an infeasible problem (exit 1, found after work began) also ``dmgplan:`` status lines."""
    lines = stderr.strip().splitlines()
    assert lines and lines[-1].startswith("dmgplan: error: "), f"the last line is not the error: {where}"
    before = lines[:-1]
    assert not any(ln.startswith("dmgplan: error:") for ln in before), f"more than one error line: {where}"
    allowed = "dmgplan: warning: " if code == 2 else "dmgplan: "
    stray = [ln for ln in before if not ln.startswith(allowed)]
    assert not stray, f"lines other than warnings before the error: {stray}: {where}"


def free_arc_planner(dmg, com, mass):
    """A planner on ``dmg`` with the arcs of the nodes of one plan's paths (for ``com`` (m), ``mass`` (kg))
    widened to the full circle (the builder's form of it: ``[0, 2 pi (k - 1) / k]``), so that a gripper can turn
    either way there; the rotation-direction tests need such nodes and the bundled trays have none."""
    import dataclasses

    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner

    tray = Tray.load()
    plain = Planner(tray, dmg).plan(com, mass)
    k = dmg.resolution.angle_samples
    start, end = np.array(dmg.arc_start), np.array(dmg.arc_end)
    for p in plain["paths"]:
        for n in p["nodes"]:
            start[n], end[n] = 0.0, 2 * math.pi * (k - 1) / k
    return Planner(tray, dataclasses.replace(dmg, arc_start=start, arc_end=end))


def boxes_intersect(c1, R1, h1, c2, R2, h2) -> bool:
    """Oriented boxes (centre, axes as columns, half extents; m) intersect, touching included: the
    15 axes of the separating-axis theorem, written here so that tests share no code with the
    planner's FCL checks."""
    t = np.asarray(c2, float) - np.asarray(c1, float)
    if np.linalg.norm(t) > np.linalg.norm(h1) + np.linalg.norm(h2):
        return False
    axes = [R1[:, i] for i in range(3)] + [R2[:, j] for j in range(3)]
    axes += [np.cross(R1[:, i], R2[:, j]) for i in range(3) for j in range(3)]
    for ax in axes:
        n = np.linalg.norm(ax)
        if n < 1e-9:
            continue
        ax = ax / n
        if abs(t @ ax) > np.sum(np.abs(R1.T @ ax) * h1) + np.sum(np.abs(R2.T @ ax) * h2):
            return False
    return True


def gripper_boxes(gripper, p, theta: float, width: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(centre, axes, half extents)`` of a gripper's boxes at a contact ``p`` on a top face (normal
    +z), its x axis at ``theta`` (rad) from +x, pinching ``width`` (m)."""
    x = np.array([math.cos(theta), math.sin(theta), 0.0])
    R = np.stack([x, np.array([-x[1], x[0], 0.0]), np.array([0.0, 0.0, 1.0])], axis=1)
    return [(np.asarray(p, float) + R @ c, R, s / 2) for _, c, s in gripper.boxes_at(width)]


def on_a_terminal(args: list[str], cwd: Path, timeout: float = 180,
                  env: Mapping[str, str] | None = None) -> tuple[int, str]:
    """The installed ``dmgplan ARGS`` with stdout and stderr on a fresh pseudo-terminal of the test's own
    (never the machine's): (exit code, what it showed). ``env`` adds to the environment."""
    import os
    import time

    master, slave = os.openpty()
    full = dict(os.environ, COLUMNS="120", TERM="xterm", **(env or {}))
    p = subprocess.Popen([DMGPLAN, *args], stdout=slave, stderr=slave, stdin=subprocess.DEVNULL, cwd=cwd, env=full)
    os.close(slave)
    chunks, t0 = [], time.monotonic()
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
        if time.monotonic() - t0 > timeout:
            p.kill()
            break
    os.close(master)
    return p.wait(timeout), b"".join(chunks).decode("utf-8", "replace")


def fifo_reader(fifo: Path, got: list):
    """A started daemon thread that reads the FIFO ``fifo`` to its end and appends the bytes to ``got``."""
    import threading

    def read():
        with open(fifo, "rb") as fh:
            got.append(fh.read())

    th = threading.Thread(target=read, daemon=True)
    th.start()
    return th
