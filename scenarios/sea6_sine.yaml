# sea6 (docs/robots.md), the paper's sine experiment transposed: the elbow and wrist 1 track
# 0.3 sin(2 pi 0.5 t) rad about the start pose with a +0.3 rad jump at t = 2.7 s that stays;
# the other joints hold. 5 s. Gains set below (docs/robots.md).
name: sea6_sine
description: sea6, elbow and wrist 1 track 0.3 sin(pi t) with a +0.3 rad jump at 2.7 s
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  # hand-tuned gains, stable at the start pose (psmc analyze: spectral radius 0.9988): the gain
  # design misses its damping target on this arm, so the defaults refuse it (docs/robots.md)
  kind: psmc
  K_P: [635, 1080, 268, 4, 1.5, 0.12]
  K_D: [63, 108, 27, 0.4, 0.15, 0.012]
  D_a: [36, 36, 18, 0.05, 0.05, 0.05]
  lambda: 0.1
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
