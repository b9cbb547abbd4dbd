# YuMi-like parallel gripper (ABB YuMi smart gripper, simplified to boxes).
# Gripper frame: origin at the contact of finger 1's pad, z = outward surface normal,
# x = from the contact towards the palm (the gripper points along -x into the object), y = z cross x.
# attach: finger1 boxes sit above the contact (z >= clearance), finger2 boxes are shifted down by the
# opening (they pinch the opposite face), palm boxes are centred on the pinch mid-plane.
name: yumi
units: m
max_opening: 0.050        # distance between the finger pads when fully open
finger_length: 0.040      # tip to palm
clearance: 0.0001         # pad-to-surface gap used in collision checks
symmetric: true           # identical fingers: a pinch from either face is the same grasp
boxes:
  - {name: finger1, attach: finger1, center: [0.015, 0.0, 0.004], size: [0.040, 0.020, 0.008]}
  - {name: finger2, attach: finger2, center: [0.015, 0.0, -0.004], size: [0.040, 0.020, 0.008]}
  - {name: palm,    attach: palm,    center: [0.050, 0.0, 0.0],    size: [0.030, 0.060, 0.070]}
  - {name: body,    attach: palm,    center: [0.095, 0.0, 0.0],    size: [0.060, 0.050, 0.050]}
