# sea7 (docs/robots.md): every joint steps by +0.2 rad at t = 0.1 s from the Panda's "ready"
# pose (0, -pi/4, 0, -3 pi/4, 0, pi/2, pi/4), inside every joint range; 3 s. The gains are set below
# (docs/robots.md).
name: sea7_step
description: sea7 (Panda-class, 7 SEA joints), all joints step +0.2 rad at t = 0.1 s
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
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [-0.785398, {type: step, time: 0.1, size: 0.2}]
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [-2.356194, {type: step, time: 0.1, size: 0.2}]
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [1.570796, {type: step, time: 0.1, size: 0.2}]
  - [0.785398, {type: step, time: 0.1, size: 0.2}]
duration: 3.0
