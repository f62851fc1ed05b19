# The priced task: the uncertain traffic (configs/study-uncertain.yaml) with a reward
# that pays for time and prices a collision, so that seeing and being told are worth
# something to a driver. Chosen by the scripted drivers alone (docs/calibration.md,
# results/task-calibration-fine): of the settings that meet the four criteria of a task
# in which seeing pays, the one closest to the paper's reward (the smallest β̃, then α).
# The paper's reward stays the reproduction's default (configs/study.yaml). The learner is
# the learner calibration's closest setting to criterion 3 (docs/calibration.md, "The
# shipped learner": the learned Beta acting as it trained, lambda 0.99; p017-p018 at 1e6,
# p019-p020 at this, the paper's 2e6 steps), chosen by criterion 3 only, never by E3 - E2
# or H1-H6; tested on 200 paired episodes a case, as the calibration tested criterion 3.
# Run: pudrive study configs/study-priced.yaml (5 seeds: configs/study-priced-seeds.yaml)
output: runs/study-priced
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]
workers: 0
cores: 0
test:
  episodes: 200
  cases: [a, b, c, d, e, mpc, blind]
  condition4: true
  seed: 200000
  traces: 3
overrides:
  env:
    sumo: {sumocfg: sumo_scenario/data/uncertain.sumocfg}
    traffic: {}
    limits: {t_max: 2500}
    reward: {beta_tilde: 5.0, alpha: 1000.0}
    action: signed
  policy: beta_learned
  exploration: {initial: 0.37}
  evaluation: sampled
  learner: {normalize_observations: true, normalize_rewards: true, lr_schedule: linear}
  ppo: {target_kl: 0.02, ent_coef: 0.0, gae_lambda: 0.99}
  reasons:
    env.traffic: >-
      The uncertain traffic: in the paper's scene the mask gives the perturbation away
      and a blind constant speed succeeds in every episode (results/task-calibration-paper),
      so neither seeing nor being told can be worth anything there.
    env.limits.t_max: >-
      With the paper's 7500 steps a clean drive earns about 0.4 points per second saved,
      so seeing (31 s sooner) is worth 5 % of the return; 2500 steps (the route at
      0.6 m/s) prices time (results/task-calibration, results/task-calibration-fine).
    env.reward.beta_tilde: >-
      The time bonus's weight: 5 instead of 2 makes the time saved by seeing worth 17 %
      of idm_true's return and by being told 7.5 % (criteria i and ii); the smallest
      weight of the fine grid that meets all four criteria.
    env.reward.alpha: >-
      A collision's price: 1000 instead of 50, so that a large time bonus does not make
      crashing cheap (criterion iv: the best blind speed collides in 7 %); the smallest
      of the fine grid that meets all four with β̃ 5.
    env.action: >-
      One signed value (throttle for a >= 0, brake below) instead of two pedals: the axis
      a Beta policy draws on, as Roach's PPO drives (agent/learners/beta.py).
    policy: >-
      A Beta policy whose alpha and beta (each 1 + softplus of the actor's output) are
      learned (Chou et al. 2017; Roach): every sample is a valid action, none clipped. The
      learner calibration's closest point to criterion 3 (docs/calibration.md, p019-p020).
    exploration.initial: >-
      The calibration's stabilised learner's starting std (0.37); with beta_learned the
      concentration is learned and this only sets the unused fixed-concentration buffer.
    evaluation: >-
      Validated, selected and tested as it trained, drawing from the Beta (seeded by the
      episode): on three of four MPC agents the Beta's mean, never taken in training,
      drove faster and collided more than its draws (docs/calibration.md, p004-p007).
    learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous control).
    learner.normalize_rewards: >-
      SB3's VecNormalize: returns near 1000 with a -1000 cliff at gamma 0.999 make the
      critic's targets large.
    learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
    ppo.target_kl: >-
      Stop an update's epochs once its approximate KL passes 1.5 x 0.02 (SB3's rule; RL
      Zoo's PPO configs use 0.01-0.05).
    ppo.ent_coef: >-
      No entropy bonus (SB3's, RL Zoo's and CleanRL's default on continuous control): with
      the project's 0.01 the learned spread grew over training (docs/calibration.md, p000-p001).
    ppo.gae_lambda: >-
      GAE's lambda 0.99 instead of 0.95: with the critic explaining little of the return,
      advantages that lean on the observed returns passed criterion 3 on E1 and E2 on both
      seeds at 1e6 where 0.95 did not (docs/calibration.md, p017-p018).
