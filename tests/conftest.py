"""Shared fixtures: an isolated DMG cache for every test, the paper tray and its coarse DMGs.

DMGs are built once per session (pristine) and handed to each module as a copy, so that a module
attaching obstacles (which change edge costs) cannot affect another.
"""

from __future__ import annotations

import math

import pytest

from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.graph import DMG
from dmgplan.model.tray import Tray


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path, monkeypatch):
    """Every test gets its own empty DMG cache folder (nothing is written to the home folder)."""
    monkeypatch.setenv("DMGPLAN_CACHE", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def tray() -> Tray:
    """The bundled paper tray (300 x 200 x 5 mm, 186 g)."""
    return Tray.load()


@pytest.fixture(scope="session")
def _paper_dmg10() -> DMG:
    return build_dmg(Tray.load(), 0.010, math.radians(10))


@pytest.fixture(scope="module")
def dmg10(_paper_dmg10) -> DMG:
    """The paper tray's DMG at 10 mm / 10 deg (268 nodes), a fresh copy per module."""
    return _paper_dmg10.copy()


@pytest.fixture(scope="session")
def _paper_dmg5() -> DMG:
    return build_dmg(Tray.load(), 0.005, math.radians(5))


@pytest.fixture(scope="module")
def dmg5(_paper_dmg5) -> DMG:
    """The paper tray's DMG at 5 mm / 5 deg (the planner's default resolution), a fresh copy per module."""
    return _paper_dmg5.copy()
