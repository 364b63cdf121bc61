# sea7 (docs/robots.md), the paper's sine experiment transposed: the elbow (joint 4) and
# wrist joint 6 track 0.3 sin(2 pi 0.5 t) rad about the ready pose with a +0.3 rad jump at
# t = 2.7 s that stays (joint 4 stays in [-3.07, -0.07], joint 6 in [-0.02, 3.75]); 5 s.
# Gains set below (docs/robots.md).
name: sea7_sine
description: sea7, joints 4 and 6 track 0.3 sin(pi t) with a +0.3 rad jump at 2.7 s
model:
  urdf: ../models/sea7.urdf
  actuators: ../models/sea7.yaml
controller:
  # designed by `psmc tune --urdf models/sea7.urdf --actuators models/sea7.yaml` at T = 1 ms
  # (worst spectral radius 0.996468 over 64 poses (x2: 0.996478, x0.5: 0.997403), min zeta 0.506; docs/gain_design.md, docs/robots.md)
  kind: psmc
  K_P: [144.677, 629.313, 171.011, 414.614, 4.23032, 3.71672, 0.150451]
  K_D: [41.7982, 87.0525, 28.1317, 35.6123, 0.634328, 0.532702, 0.0224752]
  D_a: [400, 195.959, 250, 250, 0.790569, 0, 0]
  lambda: [0.288908, 0.13833, 0.164502, 0.0858928, 0.149948, 0.143326, 0.149386]
  lq: {mu: 100}
initial:
  q: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
reference:
  - 0
  - -0.785398
  - 0
  - [-2.356194, {type: sine, amplitude: 0.3, frequency: 0.5}, {type: step, time: 2.7, size: 0.3}]
  - 0
  - [1.570796, {type: sine, amplitude: 0.3, frequency: 0.5}, {type: step, time: 2.7, size: 0.3}]
  - 0.785398
duration: 5.0
