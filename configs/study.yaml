# The paper's study: experiments 1-3 trained for 2e6 steps each, tested by the paper's
# protocol, reported against its findings. Keys: agent/config.py (StudyConfig).
output: runs/study
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]   # relative to this file
workers: 0          # experiments trained side by side (0: all at once)
cores: 0            # of them, how many compute at once; the others wait their turn (0: all cores)
test:
  episodes: 60
  cases: [a, b, c, d, e, mpc, blind]
  condition4: true   # the informed agent on correct perception with zero information
  seed: 200000
  traces: 3         # per-step traces kept per model and case, for the figures
overrides: {}       # keys applied to every experiment
