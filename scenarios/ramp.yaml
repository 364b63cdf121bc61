# Constant-velocity moves: the shoulder joints ramp at 0.2 rad/s for 2 s and hold, the elbow
# joints ramp down and back up (a sum of two ramps).
name: ramp
description: ramps and holds (sum of ramp terms)
controller: {kind: psmc, lambda: 0.1}
reference:
  - {type: ramp, start: 0.5, slope: 0.2, end: 2.5}
  - {type: ramp, start: 0.5, slope: -0.1, end: 2.5}
  - [{type: ramp, start: 0.5, slope: 0.3, end: 1.5}, {type: ramp, start: 2.0, slope: -0.3, end: 3.0}]
  - [{type: ramp, start: 0.5, slope: 0.3, end: 1.5}, {type: ramp, start: 2.0, slope: -0.3, end: 3.0}]
duration: 4.0
output: {every: 2}
