# A procedural tray, so that nothing is tuned to a rectangle: an L-shaped acrylic plate, two arms
# 300 x 120 mm at right angles, 5 mm thick, with an 80 mm round hole at the elbow (a concave corner,
# a hole and corners that give two arcs). The mesh is written by trays/make_shapes.py
# (dmgplan.geometry.shapes.l_plate_with_hole); the STL is in millimetres. Tray frame: the hole's centre is
# the origin, the outer corner at (-60, -60), the arms run along +x and +y to 240 mm, z = 0..5 mm.
# Lengths in this file are in the file's `units` (mm).
name: l_plate
description: L-shaped acrylic plate, 300 x 120 mm arms, 5 mm thick, 80 mm hole at the elbow (0.31 kg)
mesh: meshes/l_plate.stl
units: mm
mass: 0.313                      # kg: 262.9 cm^3 of acrylic (1.19 g/cm^3)
regions:                         # the reachable band at the end of each arm (35 mm deep)
  1: {rect: [205, -60, 240, 60]}         # end of the arm along +x
  2: {polygon: [[-60, 205], [60, 205], [60, 240], [-60, 240]]}   # end of the arm along +y
start:                           # middle of each arm's end
  1: [230, 0]
  2: [0, 230]
limits: {payload_kg: 0.5, torque: 0.3}   # ABB YuMi, per arm
gripper: yumi
dmg: {step_mm: 10, angle_step_deg: 10}  # default resolution (5 mm / 5 deg works too, about 5-8 s)
robot:                           # where the bundled YuMi holds it (docs/robot.md): its frame is at the hole,
  # so the YuMi's default tray pose would put the plate's +x arm in front of the left arm; turned by -45 deg
  # the line between the start grasps runs along the robot's y axis, gripper 1 on the right
  tray_pose: {xyz: [240, 0, 250], rpy: [0, 0, -45]}
  arms: [right, left]
