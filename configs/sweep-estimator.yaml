# How good must uncertainty estimation be before it helps? Experiment 3 (the informed
# agent) trained and tested with an estimator that misses a perturbation with the given
# rate; compare its success rate and brake frequency across points in the sweep report.
# Run: pudrive sweep configs/sweep-estimator.yaml
output: runs/sweep-estimator
base: study-exp3.yaml
grid:
  env.uncertainty.miss_rate: [0.0, 0.1, 0.3, 0.5]
executor: local
workers: 0
retries: 1
