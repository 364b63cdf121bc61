# The step experiment with realistic sensors (docs/method.md §6): 17-bit motor and 14-bit link encoders,
# Gaussian velocity noise, and a one-sample delay. Seeded, so two runs are bit-identical.
name: noisy_step
description: step of docs/method.md §8 with quantised encoders, velocity noise and a one-sample delay
controller: {kind: psmc, lambda: 0.1}
reference:
  all: {type: step, time: 0.1, size: 0.5}
duration: 3.0
sensors:
  motor_counts_per_rev: 131072
  link_counts_per_rev: 16384
  motor_velocity_noise: 0.002
  link_velocity_noise: 0.005
  delay: true
  seed: 7
