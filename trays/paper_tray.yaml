# The tray of the wrench-balancing paper: a 300 x 200 x 5 mm aluminium plate, 186 g.
# The STL is in millimetres and its origin is NOT the plate centre: x -136..164, y -100..100, z 0..5.
# Lengths in this file are in the file's `units`, except the DMG resolution, which names its unit.
name: paper_tray
description: Wrench-balancing paper tray, 300 x 200 x 5 mm aluminium plate (186 g)
mesh: meshes/dmg_tray.stl
units: mm
mass: 0.186                      # kg, the tray alone; objects are added on the command line
gravity: [0, 0, -9.80665]        # m/s^2 in the tray frame
regions:                         # g1, g2: where each gripper may grasp (tray x-y plane)
  1: {rect: [-136, -100, -101, 100]}     # band along the left short edge (35 mm deep)
  2: {rect: [129, -100, 164, 100]}       # band along the right short edge
start:                           # default start grasps: middle of the two short edges
  1: [-126, 0]
  2: [154, 0]
limits:                          # per arm: ABB YuMi, 0.5 kg payload
  payload_kg: 0.5
  torque: 0.3                    # N m
gripper: yumi
dmg: {step_mm: 5, angle_step_deg: 5}  # default resolution: 5 mm, 5 degrees (the unit is in the key)
# robot:                         # optional: where the bundled YuMi holds this tray, when not at its default
#   tray_pose: {xyz: [400, 0, 100], rpy: [0, 0, 90]}   # the tray frame in yumi_body (units above, degrees)
#   arms: [right, left]          # the arms of gripper 1 and 2 (trays/l_plate.yaml, docs/robot.md)
