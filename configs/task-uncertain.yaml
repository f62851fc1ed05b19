# The uncertain traffic's yardsticks (configs/study-uncertain.yaml's scenario and
# protocol): the scripted drivers only, no training. What perception and being told are
# worth to them, and whether the task meets the criteria of a task in which they are
# worth something (docs/calibration.md). The sweep configs/task-calibration.yaml runs it
# over the reward and limit keys.
# Run: pudrive study configs/task-uncertain.yaml
output: runs/task-uncertain
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]   # the scenario and the validation seeds
scripted_only: true
test:
  episodes: 60
  cases: [e, mpc, blind]
  condition4: false
  seed: 200000
  traces: 0
overrides:
  env:
    sumo: {sumocfg: sumo_scenario/data/uncertain.sumocfg}
    traffic: {}
