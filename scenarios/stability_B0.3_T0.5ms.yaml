# Spec §7: compact4 with B3 = B4 = 0.3 kg m^2 and the paper's PSMC (lambda = 0.1), as in
# scenarios/stability_B0.3_T1ms.yaml, but sampled at 2 kHz. `psmc analyze` reports a spectral
# radius below 1 (the joint-3 mode near 130 rad/s now decays at about 1.2 1/s) and the run
# settles.
name: stability_B0.3_T0.5ms
description: compact4 with B3 = B4 = 0.3, PSMC lambda = 0.1 at T = 0.5 ms, 0.1 rad step (stable sampled loop, spec 7)
model:
  B: [0.6, 0.6, 0.3, 0.3]
controller:
  kind: psmc
  form: discrete
  lambda: 0.1
  T: 0.0005
reference:
  all: {type: step, time: 0.1, size: 0.1}
duration: 6.0
