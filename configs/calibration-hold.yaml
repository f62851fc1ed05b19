# Calibration after the leaders' hold was corrected to 1.5 s: the shipped
# default (pedals) fails the criterion on seeds 1-2 at the full budget (acting by the mean,
# 7 % and 62 % success on e), although its stochastic training
# episodes succeed: the pedals' "larger of throttle and brake" is discontinuous where the
# two are equal, so the mean action the protocol tests cannot do what its samples do.
# This probe trains the one-value action (continuous in its mean) on the same two seeds;
# the pedals points are the studies' experiment 1. Run: pudrive sweep configs/calibration-hold.yaml
output: runs/calibration-hold
base: study-calibration.yaml
grid:
  seed: [1, 2]
  env.action: [signed]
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
