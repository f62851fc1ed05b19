# The scripted calibration of a task that prices time, on the paper's scene: the
# scripted drivers only (configs/task-paper.yaml), over the reward and limit keys.
# Chosen by the scripted figures alone (docs/calibration.md), never by an agent's result.
# Run: pudrive sweep configs/task-calibration-paper.yaml
output: runs/task-calibration-paper
base: task-paper.yaml
grid:
  env.limits.t_max: [7500, 2500]
  env.reward.beta_tilde: [2.0, 20.0]
  env.reward.alpha: [50.0, 500.0]
executor: local
retries: 1
