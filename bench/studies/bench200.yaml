# The speed study of docs/studies.md ("Speed"): the paper's 3 s step, PSMC and PD x 100 plant
# draws (B, link masses and inertias +-20 %, K_t +-10 %). bench/sweep_speed.py times it on 1
# and 2 threads and over a Dask LocalCluster of 2 worker processes.
name: bench200
scenario: ../../scenarios/step.yaml
grid:
  controller.kind: [psmc, pd]
monte_carlo:
  draws: 100
  seed: 2026
  plant_model:
    link_mass: {relative: 0.2}
    link_inertia: {relative: 0.2}
    B: {relative: 0.2}
    K_t: {relative: 0.1}
