# sea6 (docs/robots.md), the paper's sine experiment transposed: the elbow and wrist 1 track
# 0.3 sin(2 pi 0.5 t) rad about the start pose with a +0.3 rad jump at t = 2.7 s that stays;
# the other joints hold. 5 s. Gains set below (docs/robots.md).
name: sea6_sine
description: sea6, elbow and wrist 1 track 0.3 sin(pi t) with a +0.3 rad jump at 2.7 s
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  # designed by `psmc tune --urdf models/sea6.urdf --actuators models/sea6.yaml` at T = 1 ms
  # (worst spectral radius 0.996741 over 64 poses (x2: 0.997240, x0.5: 0.998063), min zeta 0.636; docs/gain_design.md, docs/robots.md)
  kind: psmc
  K_P: [243.46, 403.587, 61.2591, 0.540094, 0.0900034, 0.0101839]
  K_D: [62.8121, 79.7542, 12.8466, 0.147866, 0.0365956, 0.00344958]
  D_a: [0, 0, 0, 0, 0, 0]
  lambda: [0.257998, 0.197614, 0.209709, 0.273778, 0.406602, 0.338728]
  lq: {mu: 100}
initial:
  q: [0, -1.2, 1.4, -1.77, -1.5708, 0]
reference:
  - 0
  - -1.2
  - [1.4, {type: sine, amplitude: 0.3, frequency: 0.5}, {type: step, time: 2.7, size: 0.3}]
  - [-1.77, {type: sine, amplitude: 0.3, frequency: 0.5}, {type: step, time: 2.7, size: 0.3}]
  - -1.5708
  - 0
duration: 5.0
