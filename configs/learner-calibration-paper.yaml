# The learner calibration on the paper's scene (configs/study-paper-calibration.yaml):
# criterion 3 there too, with the learners of the priced task's calibration
# (configs/learner-calibration.yaml), the one that came closest there to criterion 3 first. Chosen by
# criterion 3 only, never by E3 - E2 or H1-H6.
# Run: pudrive sweep configs/learner-calibration-paper.yaml
output: runs/learner-calibration-paper
base: study-paper-calibration.yaml
points:
  # the learned Beta acting as it trained with GAE's lambda 0.99: the first learner to pass
  # criterion 3 on E1 and E2 on the priced task (its p017; docs/calibration.md)
  - {seed: 1, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99}
  - {seed: 2, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99}
  # the learned Beta acting as it trained: the smallest worst miss on the priced task's
  # seed 1 before it (its p007). p002 failed criterion 3(a) on E2, where p000 passes it, so
  # its learner cannot come closer than p000's: p003 was not run
  - {seed: 1, policy: beta_learned, evaluation: sampled}
  - {seed: 2, policy: beta_learned, evaluation: sampled}
  # the stabilised Gaussian acting by its mean. p004 failed criterion 3 on E2 and E3, so its
  # learner cannot come closer than p000's: p005 was not run
  - {seed: 1}
  - {seed: 2}
executor: local
workers: 1
retries: 1
