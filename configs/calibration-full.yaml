# Calibration, stage 2: the two actions at the full budget (2e6 steps), leaders at
# 2.1 m/s, the smooth std schedule and the validated checkpoints as candidates (as in
# configs/base.yaml), one seed each. At 5e5 steps (stage 1, configs/calibration.yaml)
# the one-value action met the criterion and the pedals did not yet; what counts is the
# budget the study trains with. Run: pudrive sweep configs/calibration-full.yaml
output: runs/calibration-full
base: study-calibration.yaml
grid:
  seed: [1]
  env.action: [signed, pedals]
executor: local
workers: 2
retries: 0
criterion:
  experiment: exp1
  case: e
  reference: idm_true
  min_success: 0.8
  min_reach: 0.9
  min_speed_ratio: 0.85
