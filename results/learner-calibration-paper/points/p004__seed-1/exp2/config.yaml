name: exp2
condition: 2
seed: 1
total_steps: 1000000
n_envs: 1
observation_scale: true
env:
  action: signed
learner:
  learning_rate: 0.0003
  lr_schedule: linear
  fused_adam: true
  max_grad_norm: 0.5
  gamma: 0.999
  net_arch:
  - 500
  - 300
  - 100
  activation: tanh
  past_mask_features: 0
  normalize_observations: true
  observation_clip: 10.0
  normalize_rewards: true
  reward_clip: 10.0
ppo:
  n_steps: 2048
  batch_size: 128
  n_epochs: 5
  gae_lambda: 0.95
  clip_range: 0.2
  vf_coef: 0.5
  ent_coef: 0.0
  target_kl: 0.02
exploration:
  initial: 0.37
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
  selection_episodes: 0
  selection_seed: 150000
evaluation: deterministic
policy: gaussian_learned
algorithm: ppo
recurrent:
  lstm_hidden_size: 256
  n_lstm_layers: 1
  shared_lstm: false
  enable_critic_lstm: true
checkpoint_every: 50000
reasons:
  learner.learning_rate: "The paper's 1e-5 did not learn within 3e5 steps in SB3 (specification\
    \ \xA77 measurements); 3e-4 did, with the mask scaled to [0, 1]."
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
  env.action: The signed axis of the stabilised learner (configs/study-priced-calibration.yaml),
    whose calibration on the priced task this one repeats on the paper's scene.
  evaluation: SB3's evaluation acts with the mean of a learned Gaussian.
  exploration.schedule: 'The paper''s values ("reduced linearly") on a line instead
    of steps: with steps, one seed''s training collapsed at the 1.5e6-step drop from
    0.05 to 0.025 (a 2e6-step probe of the default study). Every calibration point
    used the line.'
  validation.validated_k: The paper validates every 100 episodes; the 3 best of those
    validated checkpoints are candidates beside the top-3 by training return, whose
    deterministic policies mostly collided in validation. Both stage-2 calibration
    models were such checkpoints (episodes 900 and 1,800, validated at 100 % and 65
    %), not the final policies.
  leaders.cruise_speed: The paper's code drove the vehicles ahead at 25 % of Town
    2's 30 km/h (about 2.1 m/s); at the first decided 4 m/s the agents crawled 44-84
    m behind, beyond the mask's 40 m, so perception could not matter. At 2.1 m/s every
    calibration point kept the front vehicle in the mask's reach in 100 % of the late
    steps.
  total_steps: The learner calibration narrows its points at 1e6 steps on two seeds
    (docs/calibration.md); the chosen point then trains at the paper's 2e6.
  exploration.initial: 'The learned log-std''s starting value, -1 (std 0.37): the
    probe of a stabilised learner on the priced task that converged started there.'
  policy: 'A learned state-independent log-std (SB3''s default Gaussian, RL Zoo''s
    and CleanRL''s PPO), from std 0.37 (log-std -1): with the paper''s fixed std ending
    at 0.025 a shift of the mean by a few hundredths is a large change of the policy.'
  learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous control).
  learner.normalize_rewards: 'SB3''s VecNormalize: returns near 800 with a -150 cliff
    at gamma 0.999 make the critic''s targets large.'
  learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
  ppo.target_kl: Stop an update's epochs once its approximate KL passes 1.5 x 0.02
    (SB3's rule; RL Zoo's PPO configs use 0.01-0.05).
  ppo.ent_coef: SB3, RL Zoo and CleanRL train a learned std with no entropy bonus;
    with the project's 0.01 the std grew from 0.37 to 0.75 on the priced task (its
    first point).
