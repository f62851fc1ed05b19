# The priced task's study (configs/study-priced.yaml, its shipped learner) over 5 training
# seeds: the value of information with the seed as the unit (BCa CIs over seeds), and
# criterion 3 on every seed.
# Run: pudrive sweep configs/study-priced-seeds.yaml
output: runs/study-priced-seeds
base: study-priced.yaml
grid:
  seed: [1, 2, 3, 4, 5]
executor: local
workers: 0
retries: 1
