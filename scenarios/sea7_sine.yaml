# sea7 (docs/robots.md), the paper's sine experiment transposed: the elbow (joint 4) and
# wrist joint 6 track 0.3 sin(2 pi 0.5 t) rad about the ready pose with a +0.3 rad jump at
# t = 2.7 s that stays (joint 4 stays in [-3.07, -0.07], joint 6 in [-0.02, 3.75]); 5 s.
# No controller gains set (default_params).
name: sea7_sine
description: sea7, joints 4 and 6 track 0.3 sin(pi t) with a +0.3 rad jump at 2.7 s
model:
  urdf: ../models/sea7.urdf
  actuators: ../models/sea7.yaml
controller:
  kind: psmc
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
