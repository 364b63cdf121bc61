# sea6 (docs/robots.md): every joint steps by +0.2 rad at t = 0.1 s from a non-singular pose
# (elbow bent 1.4 rad, wrist 2 at -pi/2); 3 s. The gains are set below (docs/robots.md).
name: sea6_step
description: sea6 (UR5-class, 6 SEA joints), all joints step +0.2 rad at t = 0.1 s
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
  - [0, {type: step, time: 0.1, size: 0.2}]
  - [-1.2, {type: step, time: 0.1, size: 0.2}]
  - [1.4, {type: step, time: 0.1, size: 0.2}]
  - [-1.77, {type: step, time: 0.1, size: 0.2}]
  - [-1.5708, {type: step, time: 0.1, size: 0.2}]
  - [0, {type: step, time: 0.1, size: 0.2}]
duration: 3.0
