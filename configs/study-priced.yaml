# The priced task: the uncertain traffic (configs/study-uncertain.yaml) with a reward
# that pays for time and prices a collision, so that seeing and being told are worth
# something to a driver. Chosen by the scripted drivers alone (docs/calibration.md,
# results/task-calibration-fine): of the settings that meet the four criteria of a task
# in which seeing pays, the one closest to the paper's reward (the smallest β̃, then α).
# The paper's reward stays the reproduction's default (configs/study.yaml).
# Run: pudrive study configs/study-priced.yaml
output: runs/study-priced
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]
workers: 0
cores: 0
test:
  episodes: 60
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
