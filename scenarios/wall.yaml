# Interaction (docs/interaction.md): the shoulder swings the straight arm forward into
# a compliant (padded) wall in front of it. The reference ramps joint 1 from 0 to 0.9 rad over 0.6 s; the
# forearm tip (0.62 m from the shoulder) meets the wall x = -0.35 m at q1 ≈ 0.6 rad and is held
# there while the position error grows. At 2.5 s the reference returns to 0.3 rad (out of the
# wall); the arm leaves the wall and recovers. `psmc paper` runs it with PD (K_I = 0), PID,
# PSMC λ = 0.1 (both with the K_I below) and Tomei.
name: wall
description: the arm swings into a compliant wall, is blocked, then the reference returns
controller:
  kind: psmc
  lambda: 0.1
  K_I: [400, 400, 200, 200]
reference:
  - [{type: ramp, start: 0.2, slope: 1.5, end: 0.8}, {type: ramp, start: 2.5, slope: -1.5, end: 2.9}]
  - 0
  - 0
  - 0
duration: 5.0
interaction:
  - type: wall
    name: wall
    body: forearm
    point: [0, 0, -0.32]    # the tip of the forearm, in the forearm frame
    shape: plane
    position: [-0.35, 0, 0] # a point on the wall
    normal: [1, 0, 0]       # towards the free side (the arm starts at x = 0)
    stiffness: 2000         # N/m: a padded obstacle (docs/interaction.md: 5-20 kN/m upset the torque loop)
    damping: 100            # N s/m
