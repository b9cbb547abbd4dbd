# a gripper that cannot open wider than 2 mm: it cannot pinch a 5 mm plate anywhere
name: tiny
units: m
max_opening: 0.002
finger_length: 0.040
boxes:
  - {name: finger1, attach: finger1, center: [0.015, 0.0, 0.004], size: [0.040, 0.020, 0.008]}
  - {name: palm, attach: palm, center: [0.050, 0.0, 0.0], size: [0.030, 0.060, 0.070]}
