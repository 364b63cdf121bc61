# docs/method.md §7: compact4 with B3 = B4 = 0.3 kg m^2 and the paper's PSMC (lambda = 0.1), as in
# scenarios/stability_B0.3_T1ms.yaml, but sampled at 2 kHz. `psmc analyze` reports a spectral
# radius below 1 (the joint-3 mode near 130 rad/s now decays at about 1.2 1/s) and the run
# settles.
name: stability_B0.3_T0.5ms
description: compact4 with B3 = B4 = 0.3, PSMC lambda = 0.1 at T = 0.5 ms, 0.1 rad step (stable sampled loop, spec 7)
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
  T: 0.0005
reference:
  all: {type: step, time: 0.1, size: 0.1}
duration: 6.0
