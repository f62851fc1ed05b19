# Experiment 3 alone (and the reference drivers), for sweeps over its settings.
output: runs/study-exp3
experiments: [exp3.yaml]
workers: 0
test:
  episodes: 60
  cases: [a, b, c, d, e, mpc]
  scenario4: true
  seed: 200000
  traces: 3
overrides: {}
