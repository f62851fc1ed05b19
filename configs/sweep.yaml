# A sweep: each point is a full train-and-test study run of `base`, with the point's
# values as --set overrides (experiment keys apply to every experiment of the study).
# Keys: agent/run/sweep.py (SweepConfig). Run: pudrive sweep configs/sweep.yaml
#   [--executor ray --address HOST:PORT]
output: runs/sweep
base: smoke.yaml                # relative to this file
grid:
  seed: [1, 2]
  # traffic and the leaders' braking live in the route XML: sweep over route files
  # (paths relative to the working directory, the repository root)
  env.sumo.route_files:
    - [sumo_scenario/data/road.rou.xml]
    - [sumo_scenario/data/dense.rou.xml]
points: []                      # further points, e.g. {env.mpc.intervals: [20, 50]}
executor: local                 # or ray
workers: 0                      # local: points at once (0: one per core)
retries: 1                      # a failed point is tried once more
