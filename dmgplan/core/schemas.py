"""The names of every JSON document dmgplan writes (the top-level ``"schema"`` key).

Each document names its format and version, so that a reader (``dmgplan validate``, ``dmgplan
show``, a user's script) can tell what it holds. The JSON Schemas themselves are the files
``dmgplan/schemas/*.schema.json`` (:mod:`dmgplan.io.validate`).
"""

DMG = "dmgplan.dmg/1"
"""A Dexterous Manipulation Graph (``dmgplan build``, docs/dmg.md)."""

PLAN = "dmgplan.plan/1"
"""A balance plan (``dmgplan balance``, docs/plan.md)."""

PLAN_ERROR = "dmgplan.plan-error/1"
"""One failed row of a batch of plans."""

GAIT = "dmgplan.gait/1"
"""A gait (``dmgplan gait``, docs/gaits.md)."""

ESTIMATE = "dmgplan.estimate/1"
"""A COM estimate (``dmgplan estimate``, docs/estimation.md)."""

POSES = "dmgplan.poses/1"
"""Gripper poses in the robot base frame (``dmgplan export``)."""

PLACE = "dmgplan.place/1"
"""Where to put an object on a held tray (``dmgplan place``, docs/plan.md)."""

VERIFY = "dmgplan.verify/1"
"""The report of an independent re-check of a plan or gait (``dmgplan verify``, docs/plan.md)."""

JOINTS = "dmgplan.joints/1"
"""Joint trajectories of a two-arm robot for a plan (``dmgplan joints``, docs/robot.md)."""

PATH = "dmgplan.path/1"
"""One gripper's shortest in-hand path between two DMG nodes (``dmgplan path``, docs/dmg.md)."""
