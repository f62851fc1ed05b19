# The paper's study over 5 seeds (each seed a full study run; every experiment of a point
# trains with that seed, so point seed=1 is the default study), for a sweep executor:
# pudrive sweep configs/study-seeds.yaml [--executor ray --address ...]
# On one 2-core machine a point takes about as long as the default study. The report
# gives H1-H6 across seeds and the calibration criterion over experiment 1's seeds.
output: runs/study-seeds
base: study.yaml
grid:
  seed: [1, 2, 3, 4, 5]
executor: local
workers: 0
retries: 1
criterion:          # agent/analyse/calibration.py (CriterionConfig's thresholds)
  experiment: exp1
  case: e
  reference: idm_true
  min_success: 0.8
  min_reach: 0.9
  min_speed_ratio: 0.85
