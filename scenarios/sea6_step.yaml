# sea6 (docs/robots.md): every joint steps by +0.2 rad at t = 0.1 s from a non-singular pose
# (elbow bent 1.4 rad, wrist 2 at -pi/2); 3 s. The controller gains are the robot's defaults
# (default_params, designed for the robot): this file sets none.
name: sea6_step
description: sea6 (UR5-class, 6 SEA joints), all joints step +0.2 rad at t = 0.1 s
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  kind: psmc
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
