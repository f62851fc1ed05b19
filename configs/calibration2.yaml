# Calibration 2, stage 1 (the tested-as-trained issue): action/policy x observation for
# experiment 1 at 1e6 steps on two seeds, narrowing before the full budget.
# Each point: experiment 1 tested on e and blind beside idm_true (configs/
# study-calibration.yaml), deterministic and sampled. Criterion 2 per seed: (a) the
# calibration criterion below on e; (b) tested as trained, the chosen model's test
# success on e within 15 points of the 100 training episodes before its checkpoint
# (agent/analyse/as_trained.py). Never H2-H6; the blind control is reported, not part of it.
# The recurrent learner's points are the last two.
# Run: pudrive sweep configs/calibration2.yaml
output: runs/calibration2
base: study-calibration.yaml
points:
  - {env.action: signed, policy: beta, env.history: [], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: beta, env.history: [16, 11, 6, 1], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [16, 11, 6, 1], seed: 1, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [16, 11, 6, 1], seed: 1, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: beta, env.history: [], seed: 2, total_steps: 1000000}
  - {env.action: signed, policy: beta, env.history: [16, 11, 6, 1], seed: 2, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [], seed: 2, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [16, 11, 6, 1], seed: 2, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [16, 11, 6, 1], seed: 2, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [], seed: 2, total_steps: 1000000}
  # appended after the first Beta points collapsed to an edge of the axis (the learned
  # concentration keeps alpha, beta >= 1; a deviation from the paper's fixed exploration)
  - {env.action: signed, policy: beta_learned, env.history: [], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: beta_learned, env.history: [16, 11, 6, 1], seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: beta_learned, env.history: [], seed: 2, total_steps: 1000000}
  - {env.action: signed, policy: beta_learned, env.history: [16, 11, 6, 1], seed: 2, total_steps: 1000000}
  # the recurrent learner (built after the points above; a deviation from the paper's
  # single-frame MLP): its memory instead of the past masks
  - {algorithm: recurrent_ppo, env.action: signed, env.history: [], seed: 1, total_steps: 1000000}
  - {algorithm: recurrent_ppo, env.action: pedals, env.history: [], seed: 1, total_steps: 1000000}
  # the protocol acting as the policy trained (evaluation: sampled, in validation and test;
  # the issue's advice, and every deterministic point above failed (b) or (a) on seed 1)
  - {env.action: pedals, policy: gaussian, env.history: [], evaluation: sampled, seed: 1, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [], evaluation: sampled, seed: 2, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [], evaluation: sampled, seed: 1, total_steps: 1000000}
  - {env.action: signed, policy: gaussian, env.history: [], evaluation: sampled, seed: 2, total_steps: 1000000}
  # the sampled points' validations flip between 0 and 100 % from one to the next while
  # training succeeds in about half: the policy changes from update to update; a third of
  # the learning rate (nearer the paper's 1e-5) for steadier updates (ppo.learning_rate is
  # learner.learning_rate's former name, kept here because the points' folders carry it)
  - {env.action: pedals, policy: gaussian, env.history: [], evaluation: sampled, ppo.learning_rate: 1.0e-4, seed: 1, total_steps: 1000000}
  - {env.action: pedals, policy: gaussian, env.history: [], evaluation: sampled, ppo.learning_rate: 1.0e-4, seed: 2, total_steps: 1000000}
executor: local
workers: 2
retries: 0
criterion:
  experiment: exp1
  case: e
  reference: idm_true
  min_success: 0.8
  min_reach: 0.9
  min_speed_ratio: 0.85
