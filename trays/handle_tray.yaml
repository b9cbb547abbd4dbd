# A procedural serving tray with the features of real ones: a 360 x 240 mm ABS plate, 5 mm thick,
# with a 6 mm rim raised 12 mm above it all round, a 110 x 40 mm handle slot through the plate near
# each short end (24 mm from the end) and four 24 x 24 mm feet 8 mm tall. The mesh is written by
# trays/make_shapes.py (dmgplan.geometry.columns.handle_tray); the STL is in millimetres. Tray frame:
# the plate's centre is the origin, its bottom at z = 0, the short ends at x = -180 and 180 mm.
# Lengths in this file are in the file's `units` (mm).
name: handle_tray
description: Serving tray 360 x 240 mm, 5 mm ABS plate, raised rim, two handle slots, four feet (0.51 kg)
mesh: meshes/handle_tray.stl
units: mm
mass: 0.511                      # kg: 491.1 cm^3 of ABS (1.04 g/cm^3)
regions:                         # the reachable band at each short end (35 mm deep): the handles
  1: {rect: [-180, -120, -145, 120]}
  2: {rect: [145, -120, 180, 120]}
start:                           # the middle of each handle bar (between the slot and the end)
  1: [-165, 0]
  2: [165, 0]
limits: {payload_kg: 0.5, torque: 0.3}   # ABB YuMi, per arm
gripper: yumi
dmg: {step_mm: 5, angle_step_deg: 5}
robot:                           # where the bundled YuMi holds it (docs/robot.md): the handle bars are grasped
  # from above, which the arms reach with the tray higher and farther out than the YuMi's default pose
  tray_pose: {xyz: [500, 0, 350], rpy: [0, 0, 90]}
  arms: [right, left]
