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
  # Tomei's motor PD, hand-tuned (psmc analyze: spectral radius 0.987): no stable gains of the
  # PSMC cascade were found for this arm, designed or by hand (docs/robots.md)
  kind: tomei
  K_P: [1500, 1500, 1000, 1000, 250, 250, 250]
  K_D: [84, 84, 54, 54, 5.4, 5.4, 5.4]
  D_a: [0, 0, 0, 0, 0, 0, 0]
  lambda: 0.1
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
