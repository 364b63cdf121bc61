# Interaction (docs/interaction.md): a person grabs the forearm while the arm moves.
# The arm holds shoulder 0.3 rad, elbow 0.8 rad; at 0.8 s the forearm's middle is clamped by a
# stiff spring-damper to where it is; the reference then moves the shoulder by +0.4 rad
# (1.0–1.4 s) against the hand; at 2.5 s the forearm is released and the arm catches up.
# `psmc paper` runs it with PD (K_I = 0), PID, PSMC λ = 0.1 and Tomei, and the first three on
# both torque loops. On the paper's torque loop (eq. 31, `torque_loop: fl_lq`) the loop with the
# links held is unstable (docs/controllers.md, "Torque loops"): the guard refuses it unless
# --allow-unstable, so this file uses the passive torque loop.
name: clamp
description: the forearm is held while the shoulder is commanded to move, then released
controller:
  kind: psmc
  torque_loop: passive
  lambda: 0.1
  K_I: [400, 400, 200, 200]
initial:
  q: [0.3, 0, 0, 0.8]
reference:
  - [0.3, {type: ramp, start: 1.0, slope: 1.0, end: 1.4}]
  - 0
  - 0
  - 0.8
duration: 4.5
interaction:
  - type: clamp
    name: hand
    body: forearm
    point: [0, 0, -0.16]
    stiffness: 20000        # N/m
    damping: 200            # N s/m
    window: [0.8, 2.5]
