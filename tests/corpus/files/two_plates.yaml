# a copy of the paper tray's config on the corpus plate (plate_mm.stl)
name: corpus_plate
mesh: two_plates.stl
units: mm
mass: 0.186
regions:
  1: {rect: [129, -100, 164, 100]}
  2: {rect: [129, -100, 164, 100]}
start:
  1: [-126, 0]
  2: [154, 0]
limits: {payload_kg: 0.5, torque: 0.3}
gripper: yumi
dmg: {step_mm: 20, angle_step_deg: 20}
