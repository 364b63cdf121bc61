# The paper's step experiment (Fig. 5, docs/method.md §8): every joint steps from 0 to 0.5 rad at
# t = 0.1 s; 3 s. `psmc paper` runs it with PD, PSMC λ = 0.1, 0.5, 1 and Tomei by --set.
name: step
description: all joints step 0 -> 0.5 rad at t = 0.1 s (Kashiri et al. 2014, Fig. 5)
controller:
  kind: psmc
  form: discrete
  lambda: 0.1
reference:
  all: {type: step, time: 0.1, size: 0.5}
duration: 3.0
