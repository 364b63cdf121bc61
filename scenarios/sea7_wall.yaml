# sea7 (docs/robots.md), interaction (docs/interaction.md): from the ready pose joint 1 swings
# the arm sideways into a padded wall. The reference ramps joint 1 from 0 to -0.7 rad over
# 0.7 s; the flange (0.31 m from the base axis) meets the wall y = -0.12 m at q1 ≈ -0.4 rad and
# is held there while the position error grows. At 2.5 s the reference returns to -0.3 rad (out
# of the wall) and the arm recovers. 5 s. Gains set below (docs/robots.md).
name: sea7_wall
description: sea7 swings its flange into a compliant wall, is blocked, then the reference returns
model:
  urdf: ../models/sea7.urdf
  actuators: ../models/sea7.yaml
controller:
  # designed by `psmc tune --urdf models/sea7.urdf --actuators models/sea7.yaml` at T = 1 ms
  # (worst spectral radius 0.996468 over 64 poses (x2: 0.996478, x0.5: 0.997403), min zeta 0.506; docs/gain_design.md, docs/robots.md)
  kind: psmc
  K_P: [144.677, 629.313, 171.011, 414.614, 4.23032, 3.71672, 0.150451]
  K_D: [41.7982, 87.0525, 28.1317, 35.6123, 0.634328, 0.532702, 0.0224752]
  D_a: [400, 195.959, 250, 250, 0.790569, 0, 0]
  lambda: [0.288908, 0.13833, 0.164502, 0.0858928, 0.149948, 0.143326, 0.149386]
  lq: {mu: 100}
initial:
  q: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
reference:
  - [{type: ramp, start: 0.2, slope: -1.0, end: 0.9}, {type: ramp, start: 2.5, slope: 1.0, end: 2.9}]
  - -0.785398
  - 0
  - -2.356194
  - 0
  - 1.570796
  - 0.785398
duration: 5.0
interaction:
  - type: wall
    name: wall
    body: panda_link7
    point: [0, 0, 0.107]    # the flange (panda_link8, merged into link 7), in the link 7 frame
    shape: plane
    position: [0, -0.12, 0] # a point on the wall
    normal: [0, 1, 0]       # towards the free side (the flange starts at y = 0)
    stiffness: 2000         # N/m: a padded obstacle, as in scenarios/wall.yaml
    damping: 100            # N s/m
