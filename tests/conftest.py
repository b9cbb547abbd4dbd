"""Shared fixtures: an isolated DMG cache for every test, the paper tray and its coarse DMGs.

DMGs are built once per session and shared: a DMG is immutable (obstacles raise costs in an
overlay of the planner's), so no test can change one for another.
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
    """The paper tray's DMG at 10 mm / 10 deg (268 nodes)."""
    return _paper_dmg10


@pytest.fixture(scope="session")
def _paper_dmg5() -> DMG:
    return build_dmg(Tray.load(), 0.005, math.radians(5))


@pytest.fixture(scope="module")
def dmg5(_paper_dmg5) -> DMG:
    """The paper tray's DMG at 5 mm / 5 deg (the planner's default resolution)."""
    return _paper_dmg5


def _planner_world(planner):
    """The world a planner was given (regions, motion and arm limits overriding the tray's), for verify."""
    from dmgplan.check.world import World

    opts = getattr(planner, "options", None)
    regions, m = getattr(opts, "regions", None), getattr(opts, "motion", None)
    motion = None if m is None else {"vmax_m_s": m.vmax, "amax_m_s2": m.amax, "wmax_rad_s": m.wmax, "alpha_max_rad_s2": m.alpha_max}
    lim = getattr(opts, "limits", None)
    return World(planner.tray, planner.dmg, regions={g: r.polygon for g, r in regions.items()} if regions else None,
                 motion=motion, limits=None if lim is None else (lim.force, lim.torque))


def _checked(plan_method):
    """Wrap a planner's ``plan`` so that every plan or gait it returns is re-checked by
    ``dmgplan.check.verify``: every check holds, except that a plan which itself says
    ``collision_free: false`` must fail exactly the motion check (the claim is what was found)."""
    import functools

    from dmgplan.check.verify import verify_plan
    from dmgplan.errors import InputError

    @functools.wraps(plan_method)
    def plan(self, *args, **kwargs):
        doc = plan_method(self, *args, **kwargs)
        try:
            rep = verify_plan(doc, self.dmg, self.tray, _planner_world(self))
        except InputError as exc:
            if "only box objects" in str(exc):  # mesh objects cannot be rebuilt from a plan
                return doc
            raise
        bad = {k: c["detail"] for k, c in rep["checks"].items() if not c["ok"]}
        if doc.get("collision_free", True):
            assert not bad, f"a plan the suite produced fails verify: {bad}"
        else:
            assert set(bad) == {"motion_collision_free"}, f"a plan that says collision_free: false: {bad}"
        return doc

    plan.__wrapped_by_verify__ = True
    return plan


@pytest.fixture(autouse=True)
def _verify_every_plan(monkeypatch):
    """Every plan and gait the test suite produces in process is verified (``dmgplan verify``'s checks)."""
    from dmgplan.gait.planner import GaitPlanner
    from dmgplan.planning.planner import Planner

    for cls in (Planner, GaitPlanner):
        if not getattr(cls.plan, "__wrapped_by_verify__", False):
            monkeypatch.setattr(cls, "plan", _checked(cls.plan))
