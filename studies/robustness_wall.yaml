# Robustness of contact against a mis-identified plant (docs/studies.md): the wall scenario
# (the forearm tip pressed against a padded wall, docs/interaction.md) with PSMC (λ = 0.1) and
# PD, each without and with the integral K_I = 300 on every joint, on both torque loops (eq. 31
# and the passive one, docs/controllers.md), 100 plant draws each. The controller keeps
# compact4's nominal model; the plant's link masses and inertias and motor inertias B are drawn
# uniformly within ±20 %, its K_t within ±10 %.
#   psmc sweep studies/robustness_wall.yaml --out out/robustness_wall --plot peak_force_N_wall
name: robustness_wall
description: peak contact force and recovery on the wall, PSMC, PD and PID on both torque loops, against a perturbed plant
scenario: ../scenarios/wall.yaml
grid:
  controller.kind: [psmc, pd]
  controller.K_I: [0, 300]
  controller.torque_loop: [fl_lq, passive]
monte_carlo:
  draws: 100
  seed: 2027
  plant_model:
    link_mass: {relative: 0.2}
    link_inertia: {relative: 0.2}
    B: {relative: 0.2}
    K_t: {relative: 0.1}
