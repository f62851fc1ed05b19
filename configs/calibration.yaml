# Calibration, stage 1 (narrowing, 5e5 steps, one seed): does experiment 1's agent drive
# with the leaders, inside the mask's reach? Swept: the leaders' cruise speed (the
# paper's code drove them at about 2.1 m/s, the first decided default was 4 m/s) and the action
# (one signed value, the paper's text; two pedals, the paper's code). Every point uses
# the smooth std schedule and the periodically validated checkpoints as candidates.
# The criterion never looks at H2-H6: success on e, the true front vehicle in
# the mask's reach, speed against idm_true. Run: pudrive sweep configs/calibration.yaml
output: runs/calibration
base: study-calibration.yaml
grid:
  env.leaders.cruise_speed: [2.1, 4.0]
  env.action: [signed, pedals]
  exploration.schedule: [linear]
  validation.validated_k: [3]
  total_steps: [500000]
  seed: [1]
executor: local
workers: 2
retries: 0
criterion:          # agent/analyse/calibration.py (CriterionConfig's thresholds)
  experiment: exp1
  case: e
  reference: idm_true
  min_success: 0.8
  min_reach: 0.9
  min_speed_ratio: 0.85
