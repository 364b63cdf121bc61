# sea6 (docs/robots.md), interaction (docs/interaction.md): the arm holds its start pose and
# someone pushes the middle of the forearm sideways, a 40 N half-sine pulse of 0.2 s at 1.0 s
# along +y (it loads the shoulder pan and lift). 3 s. No controller gains set (default_params).
name: sea6_push
description: sea6 holds a pose; a 40 N, 0.2 s half-sine push on the forearm
model:
  urdf: ../models/sea6.urdf
  actuators: ../models/sea6.yaml
controller:
  kind: psmc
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
