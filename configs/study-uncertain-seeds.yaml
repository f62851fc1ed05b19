# The uncertain-traffic study (configs/study-uncertain.yaml) over 5 training seeds, for
# the value of information with the seed as the unit (BCa CIs over seeds).
# Run: pudrive sweep configs/study-uncertain-seeds.yaml
output: runs/study-uncertain-seeds
base: study-uncertain.yaml
grid:
  seed: [1, 2, 3, 4, 5]
executor: local
workers: 0
retries: 1
criterion:
  experiment: exp1
  case: e
  reference: idm_true
  min_success: 0.8
  min_reach: 0.9
  min_speed_ratio: 0.85
