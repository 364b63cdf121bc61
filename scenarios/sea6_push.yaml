# sea6 (docs/robots.md), interaction (docs/interaction.md): the arm holds its start pose and
# someone pushes the middle of the forearm sideways, a 40 N half-sine pulse of 0.2 s at 1.0 s
# along +y (it loads the shoulder pan and lift). 3 s. Gains set below (docs/robots.md).
name: sea6_push
description: sea6 holds a pose; a 40 N, 0.2 s half-sine push on the forearm
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  # designed by `psmc tune --urdf models/sea6.urdf --actuators models/sea6.yaml` at T = 1 ms
  # (worst spectral radius 0.996741 over 64 poses (x2: 0.997240, x0.5: 0.998063), min zeta 0.636; docs/gain_design.md, docs/robots.md)
  kind: psmc
  K_P: [243.46, 403.587, 61.2591, 0.540094, 0.0900034, 0.0101839]
  K_D: [62.8121, 79.7542, 12.8466, 0.147866, 0.0365956, 0.00344958]
  D_a: [0, 0, 0, 0, 0, 0]
  lambda: [0.257998, 0.197614, 0.209709, 0.273778, 0.406602, 0.338728]
  lq: {mu: 100}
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
