# The learner calibration's study (configs/learner-calibration.yaml): the priced task of
# configs/study-priced.yaml (the same scenario and reward) with the stabilised learner,
# tested only on what criterion 3 reads (each experiment on its training case beside the
# scripted yardsticks with the same information) and on the blind case, 200 paired
# episodes each (at 40 a learner exactly at its driver's level fails criterion 3 by
# chance in four tests of ten: docs/calibration.md).
# Run: pudrive study configs/study-priced-calibration.yaml
output: runs/study-priced-calibration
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
  env:
    sumo: {sumocfg: sumo_scenario/data/uncertain.sumocfg}
    traffic: {}
    limits: {t_max: 2500}
    reward: {beta_tilde: 5.0, alpha: 1000.0}
    action: signed
  policy: gaussian_learned
  exploration: {initial: 0.37}
  evaluation: deterministic
  learner: {normalize_observations: true, normalize_rewards: true, lr_schedule: linear}
  ppo: {target_kl: 0.02}
  reasons:
    total_steps: >-
      The learner calibration narrows its points at 1e6 steps on two seeds
      (docs/calibration.md); the chosen point then trains at the paper's 2e6.
    exploration.initial: >-
      The learned log-std's starting value, -1 (std 0.37): the probe of a stabilised
      learner on the priced task that converged started there.
    env.traffic: The priced task (configs/study-priced.yaml).
    env.limits.t_max: The priced task (configs/study-priced.yaml).
    env.reward.beta_tilde: The priced task (configs/study-priced.yaml).
    env.reward.alpha: The priced task (configs/study-priced.yaml).
    policy: >-
      A learned state-independent log-std (SB3's default Gaussian, RL Zoo's and CleanRL's
      PPO), from std 0.37 (log-std -1): with the paper's fixed std ending at 0.025 a
      shift of the mean by a few hundredths is a large change of the policy.
    learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous control).
    learner.normalize_rewards: >-
      SB3's VecNormalize: returns near 1000 with a -3000 cliff at gamma 0.999 make the
      critic's targets large.
    learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
    ppo.target_kl: >-
      Stop an update's epochs once its approximate KL passes 1.5 x 0.02 (SB3's rule; RL
      Zoo's PPO configs use 0.01-0.05).
    evaluation: SB3's evaluation acts with the mean of a learned Gaussian.
