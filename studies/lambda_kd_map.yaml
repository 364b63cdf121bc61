# The λ × K_D map behind property (v) of docs/psmc.md (docs/method.md §3): on the paper's step
# (Fig. 5), PSMC's overshoot over λ (eq. 12) and the derivative gain, against PD with the same
# gains. Property (v) predicts that PSMC overshoots less than PD where λ > K_D/K_P. K_D is scaled
# on every joint from the paper's [50, 50, 20, 20] (K_P = [200, 200, 100, 100], so K_D/K_P is
# 0.25 f on joints 1-2 and 0.2 f on joints 3-4 for a scale f). PD has no λ: its rows along λ
# are one run each, the reference of every cell. Results and conclusions: docs/studies.md.
#   psmc sweep studies/lambda_kd_map.yaml --out out/lambda_kd_map
#   /usr/bin/python3 tools/plot_study.py out/lambda_kd_map overshoot_pct_1 --versus controller.kind=pd
name: lambda_kd_map
description: PSMC overshoot over lambda x K_D on the paper's step, PD with the same gains as the reference
scenario: ../scenarios/step.yaml
grid:
  controller.lambda: [0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0]
  controller.K_D: [[6.25, 6.25, 2.5, 2.5], [12.5, 12.5, 5, 5], [25, 25, 10, 10], [50, 50, 20, 20], [75, 75, 30, 30], [100, 100, 40, 40], [150, 150, 60, 60]]
  controller.kind: [psmc, pd]
