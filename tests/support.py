"""What tests share besides fixtures: the repository's folders and one way to run the ``dmgplan`` command.

Test modules import it as ``support`` (``tests/`` is on ``sys.path`` through ``tests/conftest.py``):

    from support import DATA, run_cli
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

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
    import math

    import numpy as np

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
