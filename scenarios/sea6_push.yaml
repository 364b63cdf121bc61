# sea6 (docs/robots.md), interaction (docs/interaction.md): the arm holds its start pose and
# someone pushes the middle of the forearm sideways, a 40 N half-sine pulse of 0.2 s at 1.0 s
# along +y (it loads the shoulder pan and lift). 3 s. Gains set below (docs/robots.md).
name: sea6_push
description: sea6 holds a pose; a 40 N, 0.2 s half-sine push on the forearm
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
reference: [0, -1.2, 1.4, -1.77, -1.5708, 0]
duration: 3.0
interaction:
  - type: push
    name: push
    body: forearm_link
    point: [0, 0, 0.2]      # on the forearm, 0.2 m from the elbow
    force: [0, 40, 0]       # N, world frame
    profile: half_sine
    window: [1.0, 1.2]
