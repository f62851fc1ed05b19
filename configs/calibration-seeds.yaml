# Calibration, stage 3: the chosen point (the shipped configs/base.yaml and route file:
# pedals, leaders at 2.1 m/s, the smooth std, validated candidates) at the full budget
# over three training seeds; it passes when experiment 1 meets the criterion over all
# three. Point seed=1 is stage 2's pedals point (the same training), and experiment 1 at
# seed s is the same training as in point seed=s of configs/study-seeds.yaml.
# Run: pudrive sweep configs/calibration-seeds.yaml
output: runs/calibration-seeds
base: study-calibration.yaml
grid:
  seed: [1, 2, 3]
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
