name: exp1
scenario: 1
seed: 1
total_steps: 500000
n_envs: 1
observation_scale: true
env:
  leaders:
    cruise_speed: 2.1
  action: signed
ppo:
  learning_rate: 0.0003
  n_steps: 2048
  batch_size: 128
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.95
  clip_range: 0.2
  vf_coef: 0.5
  ent_coef: 0.01
  max_grad_norm: 0.5
  net_arch:
  - 500
  - 300
  - 100
  activation: tanh
  fused_adam: true
exploration:
  initial: 0.1
  decrement: 0.025
  every: 500000
  floor: 0.025
  reading: std
  schedule: linear
  reset_optimizer: false
validation:
  every_episodes: 100
  episodes: 20
  top_k: 3
  validated_k: 3
  include_final: true
  seed: 100000
checkpoint_every: 50000
reasons:
  ppo.learning_rate: The paper's 1e-5 did not learn within 3e5 steps in SB3 (SPEC
    section 7 measurements); 3e-4 did, with the mask scaled to [0, 1].
  observation_scale: With the raw 0-255 mask the networks saturate; scaling inside
    the policy keeps the env's observation space as the paper's.
  ppo.batch_size: Not stated by the paper; 128 instead of SB3's 64 halves the per-minibatch
    overhead, and learned the task as fast in a 3e5-step probe.
  ppo.n_epochs: Not stated by the paper; 5 instead of SB3's 10. The update's forward
    and backward passes through the 500-300-100 networks are compute-bound and cost
    about as much as simulating and acting; halving the epochs keeps the study within
    an hour on two cores. The agents reached their success plateau within the first
    quarter of the budget with 10 epochs, so the budget absorbs the slower learning
    per step.
  validation.include_final: 'The paper''s rule picks among the checkpoints of the
    three highest training returns. Here those came from the early, std-0.1 phase,
    where the stochastic policy brakes by its noise and the deterministic one (used
    for testing) drove into the leader (the first full study: experiment 1''s three
    candidates had 0 % validation success while its final policy had 100 %). The final
    policy is validated as a fourth candidate; the same validation rule then chooses.'
