# Interaction (docs/interaction.md): the arm holds a pose (shoulder forward 0.4 rad,
# elbow bent 0.8 rad) and someone pushes the forearm sideways: a 60 N half-sine pulse of 0.2 s
# at 1.0 s on the middle of the forearm, along +y (it loads shoulder abduction and upper-arm
# rotation). `psmc paper` runs it with PD (K_I = 0), PID, PSMC λ = 0.1 and Tomei.
name: push
description: a 60 N, 0.2 s half-sine push on the forearm while holding a pose
controller:
  kind: psmc
  lambda: 0.1
  K_I: [400, 400, 200, 200]
initial:
  q: [0.4, 0, 0, 0.8]
reference: [0.4, 0, 0, 0.8]
duration: 3.0
interaction:
  - type: push
    name: push
    body: forearm
    point: [0, 0, -0.16]
    force: [0, 60, 0]       # N, world frame
    profile: half_sine
    window: [1.0, 1.2]
