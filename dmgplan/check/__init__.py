"""The independent checker behind ``dmgplan verify``: a plan or gait checked against the world.

It shares no code with what it checks: its own separating-axis kernel (:mod:`dmgplan.check.sat`),
its own placement of the gripper's boxes (:mod:`dmgplan.check.gripper`), its own wrench model
(:mod:`dmgplan.check.wrench`); it reads the tray config, the DMG and the document, never the
planner's collision, balance, mechanics or planning code. Entry point:
:func:`dmgplan.check.verify.verify_plan`.
"""
