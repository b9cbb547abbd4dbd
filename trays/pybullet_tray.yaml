# PyBullet's walled serving tray (pybullet_data/tray, zlib licence): a 10 mm base and five sloped
# 10 mm walls, six separately closed boxes that interpenetrate (the loader uses their union and says
# so). The fifth wall stands inside the tray at x = -0.16..-0.08 m, parallel to the -x wall, and
# cuts the +-y walls in two. Its URDF uses the OBJ at scale 0.5, in metres.
#
# The only pinch a parallel gripper finds is across a wall (about 10 mm), so every DMG node lies
# on the inner face of a wall, in the 35 mm below its top rim, with the gripper coming from above
# the rim. The two grasp regions are the two opposite x walls.
#
# Lengths in this file (regions, start, com) are in `units` in the tray frame, i.e. AFTER
# the URDF's scale (scale applies to the mesh file only).
name: pybullet_tray
description: PyBullet walled serving tray (OBJ at URDF scale 0.5), 0.58 x 0.62 x 0.13 m, ~0.4 kg
mesh: meshes/pybullet_tray/tray_textured4.obj
units: m
scale: 0.5
mass: 0.4                        # kg (the URDF gives 0: a static object); a light plastic tray
com: [-0.01792, 0.01286, 0.04735]  # m: the centre of the union of the six boxes (uniform density),
                                   # given here because integrating it on load takes about a second
regions:                         # tray x-y plane (m)
  1: {rect: [-0.30, -0.30, -0.27, 0.30]}   # -x wall
  2: {rect: [0.27, -0.30, 0.30, 0.30]}     # +x wall
start:                           # x y z of the grasp (the pinch's mid-point in the wall), middle row
  1: [-0.2826, 0.0, 0.1152]
  2: [0.2826, 0.0, 0.1152]
limits: {payload_kg: 0.5, torque: 0.3}
gripper: yumi
dmg: {step: 10 mm, angle_step: 10 deg}  # 5 mm / 5 deg takes ~10 s
