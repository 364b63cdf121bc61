# sea6 (docs/robots.md), the paper's sine experiment transposed: the elbow and wrist 1 track
# 0.3 sin(2 pi 0.5 t) rad about the start pose with a +0.3 rad jump at t = 2.7 s that stays;
# the other joints hold. 5 s. No controller gains set: the robot's defaults (default_params).
name: sea6_sine
description: sea6, elbow and wrist 1 track 0.3 sin(pi t) with a +0.3 rad jump at 2.7 s
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  kind: psmc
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
