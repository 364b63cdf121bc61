# sea7 (docs/robots.md): every joint steps by +0.2 rad at t = 0.1 s from the Panda's "ready"
# pose (0, -pi/4, 0, -3 pi/4, 0, pi/2, pi/4), inside every joint range; 3 s. No controller
# gains set: the robot's defaults (default_params, designed for the robot).
name: sea7_step
description: sea7 (Panda-class, 7 SEA joints), all joints step +0.2 rad at t = 0.1 s
model:
  urdf: ../models/sea7.urdf
  actuators: ../models/sea7.yaml
controller:
  kind: psmc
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
