# The paper's sine experiment (Fig. 6-8, docs/method.md §8): joints 1, 2 hold 0; joints 3, 4 track
# 0.5 sin(2π·0.5·t) rad from t = 0 with a +0.6 rad discontinuity at t = 2.7 s that stays; 5 s.
name: sine
description: joints 3-4 track 0.5 sin(pi t) with a +0.6 rad jump at 2.7 s (Kashiri et al. 2014, Fig. 6-8)
controller:
  kind: psmc
  form: discrete
  lambda: 0.1
reference:
  - 0
  - 0
  - [{type: sine, amplitude: 0.5, frequency: 0.5}, {type: step, time: 2.7, size: 0.6}]
  - [{type: sine, amplitude: 0.5, frequency: 0.5}, {type: step, time: 2.7, size: 0.6}]
duration: 5.0
