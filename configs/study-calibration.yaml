# The calibration's study: experiment 1 alone, tested on correct perception (e) and the
# blind control, beside IDM on the true state (the speed reference of the criterion).
# The base of configs/calibration.yaml; keys: agent/config.py (StudyConfig).
output: runs/study-calibration
experiments: [exp1.yaml]
workers: 1
test:
  episodes: 20
  cases: [e, blind]
  condition4: false
  seed: 200000
  traces: 1
  reference_drivers: [idm_true]
