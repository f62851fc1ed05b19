# The scripted calibration of a task that prices time, on the paper's scene: the
# scripted drivers only (configs/task-paper.yaml), at the paper's reward and at the
# uncertain traffic's priced settings (configs/task-calibration.yaml). Chosen by the
# scripted figures alone (docs/calibration.md), never by an agent's result.
# Run: pudrive sweep configs/task-calibration-paper.yaml
output: runs/task-calibration-paper
base: task-paper.yaml
points:
  - {env.limits.t_max: 7500, env.reward.beta_tilde: 2.0, env.reward.alpha: 50.0}
  - {env.limits.t_max: 2500, env.reward.beta_tilde: 20.0, env.reward.alpha: 50.0}
  - {env.limits.t_max: 2500, env.reward.beta_tilde: 20.0, env.reward.alpha: 500.0}
executor: local
retries: 1
