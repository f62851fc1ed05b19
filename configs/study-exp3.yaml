# Experiment 3 alone, for sweeps over its settings. No reference drivers: they do not
# read the uncertainty component, so every point would test them again on the same episodes
# (the default study has them).
output: runs/study-exp3
experiments: [exp3.yaml]
workers: 0
test:
  episodes: 60
  cases: [a, b, c, d, e, mpc]
  condition4: true
  seed: 200000
  traces: 3
  reference_drivers: []
overrides: {}
