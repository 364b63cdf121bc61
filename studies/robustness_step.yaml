# Robustness of the nominal controllers against a mis-identified plant (docs/studies.md): the
# paper's step with PSMC (λ = 0.1) and PD, each without and with the integral K_I = 300 on
# every joint (PD with K_I is a PID, docs/interaction.md), 200 plant draws per controller. The
# controller keeps compact4's nominal model; the plant's link masses and inertias and motor
# inertias B are drawn uniformly within ±20 %, its K_t within ±10 %.
#   psmc sweep studies/robustness_step.yaml --out out/robustness_step
name: robustness_step
description: PSMC, PD and PID against a plant with ±20 % masses, inertias and B, ±10 % K_t
scenario: ../scenarios/step.yaml
grid:
  controller.kind: [psmc, pd]
  controller.K_I: [0, 300]
monte_carlo:
  draws: 200
  seed: 2026
  plant_model:
    link_mass: {relative: 0.2}
    link_inertia: {relative: 0.2}
    B: {relative: 0.2}
    K_t: {relative: 0.1}
