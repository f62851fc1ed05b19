# The study's whole pipeline at a budget that finishes in about two minutes: for CI and
# first contact. Same experiments and protocol, tiny numbers; the agents act by their
# mean (see reasons), the study's default samples.
output: runs/smoke
experiments: [exp1.yaml, exp2.yaml, exp3.yaml]
workers: 0
test:
  episodes: 2
  cases: [a, b, c, d, e, mpc, blind]
  condition4: true
  seed: 200000
  traces: 1
  blind_search: {speeds: [1.0, 2.0, 4.0], episodes: 2}
redundancy: {episodes: 4}
overrides:
  total_steps: 2048
  ppo: {n_steps: 512, batch_size: 64, n_epochs: 2}
  validation: {every_episodes: 2, episodes: 2}
  checkpoint_every: 1024
  evaluation: deterministic
  env:
    limits: {t_max: 1200, t_bound: 300}
  reasons:
    total_steps: A smoke run of the pipeline, not a result; a budget that finishes in minutes.
    ppo.n_steps: A smoke run's tiny budget (see total_steps).
    ppo.batch_size: A smoke run's tiny budget (see total_steps).
    ppo.n_epochs: A smoke run's tiny budget (see total_steps).
    env.limits.t_max: A smoke run's short episodes (see total_steps).
    env.limits.t_bound: A smoke run's short episodes (see total_steps).
    evaluation: >-
      A smoke run's barely trained agents: acting by their mean they reach the leaders
      within its short episodes, so that every stage, the collision gallery too, has
      something to show; sampled they dither between the pedals and crawl.
