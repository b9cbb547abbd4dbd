# Tall variant of the paper tray: same 300 x 200 mm footprint, 15 mm thick (say plywood, 0.54 kg).
name: paper_tray_tall
description: Paper tray footprint, 15 mm thick (plywood, 0.54 kg)
mesh: meshes/dmg_tray_tall.stl
units: mm
mass: 0.54
regions:
  1: {rect: [-136, -100, -101, 100]}
  2: {rect: [129, -100, 164, 100]}
start:
  1: [-126, 0]
  2: [154, 0]
limits: {payload_kg: 0.5, torque: 0.3}
gripper: yumi
dmg: {step_mm: 5, angle_step_deg: 5}
