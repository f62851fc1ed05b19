# The learner calibration's study on the paper's scene (configs/learner-calibration-paper.yaml):
# the paper's scenario and reward (configs/study.yaml) with the stabilised learner of
# configs/study-priced-calibration.yaml (no entropy bonus: docs/calibration.md, the first
# point), tested only on what criterion 3 reads (each experiment on its training case
# beside the scripted yardsticks with the same information) and on the blind case, 200
# paired episodes each.
# Run: pudrive study configs/study-paper-calibration.yaml
output: runs/study-paper-calibration
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]
workers: 0
cores: 0
test:
  episodes: 200
  cases: [e, mpc, blind]
  condition4: false
  seed: 200000
  traces: 0
overrides:
  total_steps: 1000000
  env: {action: signed}
  policy: gaussian_learned
  exploration: {initial: 0.37}
  evaluation: deterministic
  learner: {normalize_observations: true, normalize_rewards: true, lr_schedule: linear}
  ppo: {target_kl: 0.02, ent_coef: 0.0}
  reasons:
    total_steps: >-
      The learner calibration narrows its points at 1e6 steps on two seeds
      (docs/calibration.md); the chosen point then trains at the paper's 2e6.
    exploration.initial: >-
      The learned log-std's starting value, -1 (std 0.37): the probe of a stabilised
      learner on the priced task that converged started there.
    env.action: >-
      The signed axis of the stabilised learner (configs/study-priced-calibration.yaml),
      whose calibration on the priced task this one repeats on the paper's scene.
    policy: >-
      A learned state-independent log-std (SB3's default Gaussian, RL Zoo's and CleanRL's
      PPO), from std 0.37 (log-std -1): with the paper's fixed std ending at 0.025 a
      shift of the mean by a few hundredths is a large change of the policy.
    learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous control).
    learner.normalize_rewards: >-
      SB3's VecNormalize: returns near 800 with a -150 cliff at gamma 0.999 make the
      critic's targets large.
    learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
    ppo.target_kl: >-
      Stop an update's epochs once its approximate KL passes 1.5 x 0.02 (SB3's rule; RL
      Zoo's PPO configs use 0.01-0.05).
    ppo.ent_coef: >-
      SB3, RL Zoo and CleanRL train a learned std with no entropy bonus; with the
      project's 0.01 the std grew from 0.37 to 0.75 on the priced task (its first point).
    evaluation: SB3's evaluation acts with the mean of a learned Gaussian.
