name: bad
units: m
max_opening: wide
finger_length: 0.040
boxes:
  - {name: palm, attach: palm, center: [0.050, 0.0, 0.0], size: [0.030, 0.060, 0.070]}
