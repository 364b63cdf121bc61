# sea7 (docs/robots.md): every joint steps by +0.2 rad at t = 0.1 s from the Panda's "ready"
# pose (0, -pi/4, 0, -3 pi/4, 0, pi/2, pi/4), inside every joint range; 3 s. The gains are set below
# (docs/robots.md).
name: sea7_step
description: sea7 (Panda-class, 7 SEA joints), all joints step +0.2 rad at t = 0.1 s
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
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [-0.785398, {type: step, time: 0.1, size: 0.2}]
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [-2.356194, {type: step, time: 0.1, size: 0.2}]
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [1.570796, {type: step, time: 0.1, size: 0.2}]
  - [0.785398, {type: step, time: 0.1, size: 0.2}]
duration: 3.0
