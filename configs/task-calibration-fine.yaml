# The scripted calibration's second, finer grid on the uncertain traffic, around the
# first grid's closest point (t_max 2500: perception passed at β̃ 20 and information at
# β̃ 2, both with α 500): β̃ between them and a dearer collision. The scripted drivers
# only (configs/task-uncertain.yaml); chosen by the scripted figures alone
# (docs/calibration.md), never by an agent's result.
# Run: pudrive sweep configs/task-calibration-fine.yaml
output: runs/task-calibration-fine
base: task-uncertain.yaml
grid:
  env.limits.t_max: [2500]
  env.reward.beta_tilde: [5.0, 10.0, 20.0]
  env.reward.alpha: [1000.0, 2000.0]
executor: local
retries: 1
