# PSMC's λ on the paper's step (Fig. 5, docs/method.md §8), with PD as the reference: overshoot,
# settling and peak motor torque per joint for λ from 0.05 to 1 (docs/studies.md). PD has no λ:
# its five rows are the same run, the reference each λ is read against.
#   psmc sweep studies/lambda_sweep.yaml --out out/lambda_sweep
name: lambda_sweep
description: PSMC over lambda on the paper's step, PD as the reference
scenario: ../scenarios/step.yaml
grid:
  controller.kind: [psmc, pd]
  controller.lambda: [0.05, 0.1, 0.2, 0.5, 1.0]
