# AN UNSTABLE LOOP ON PURPOSE: `psmc run` refuses it (exit 3, the loop guard, docs/stability.md);
# run it with `psmc run scenarios/stability_B0.3_T1ms.yaml --allow-unstable` (it then ends with
# exit 4, status "diverged"; add --allow-faults for exit 0).
#
# docs/method.md §7: compact4 with the elbow-side motor inertias B3 = B4 = 0.3 kg m^2 (instead of 0.1) and
# the paper's PSMC (lambda = 0.1) sampled at 1 kHz. Linearised about the initial rest state
# (`psmc analyze`), the continuous-time loop is stable but the 1 ms sampled loop is not: one mode
# of joint 3 near 130 rad/s has |z| slightly above 1 (a slow growth, about 0.16 1/s). The small
# step excites it; the oscillation grows until, after about 4.5 s, it turns violent and the
# controller faults. Compare scenarios/stability_B0.3_T0.5ms.yaml, where the same oscillation
# decays. (The paper's 0.5 rad step is not used: with B3 = B4 = 0.3 it diverges after about
# 0.4 s at every sample period and in continuous form too, so it says nothing about sampling;
# see docs/stability.md.)
name: stability_B0.3_T1ms
description: compact4 with B3 = B4 = 0.3, PSMC lambda = 0.1 at T = 1 ms, 0.1 rad step (unstable sampled loop on purpose, run it with --allow-unstable)
model:
  B: [0.6, 0.6, 0.3, 0.3]
# The paper's gains, written out: this robot is not the built-in compact4 (its B differs), so
# without them its defaults would come from the gain design (docs/gain_design.md), not the
# paper; these files exist to show the paper's gains on the heavier motors.
controller:
  kind: psmc
  form: discrete
  K_P: [200, 200, 100, 100]
  K_D: [50, 50, 20, 20]
  D_a: [20, 20, 10, 10]
  lambda: 0.1
  T: 0.001
reference:
  all: {type: step, time: 0.1, size: 0.1}
duration: 6.0
