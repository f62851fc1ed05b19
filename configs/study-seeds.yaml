# The paper's study over 5 seeds per experiment (each seed a full study run), for a
# sweep executor: pudrive sweep configs/study-seeds.yaml --executor ray --address ...
# On one 2-core machine this is about five times the single study's runtime.
output: runs/study-seeds
base: study.yaml
grid:
  seed: [1, 2, 3, 4, 5]
executor: local
workers: 0
retries: 1
