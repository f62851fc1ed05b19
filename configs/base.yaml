# What the experiments share: the budget, the learner's and PPO's settings, exploration,
# validation and selection. Each configs/expN.yaml names this file as its base and says only what differs.
# Keys: agent/config.py (ExperimentConfig). Paper values: specification §7.
seed: 1            # every experiment's; `--set seed=N` (and configs/study-seeds.yaml) varies it
total_steps: 2000000
# Training envs: 1 runs SUMO in the trainer's process (fastest); more run each SUMO in a
# worker process. A rollout is n_envs x ppo.n_steps steps.
n_envs: 1
# Scale the mask to [0, 1] inside the policy; the env's observation space stays raw.
observation_scale: true
# EnvConfig overrides (SUMO files, limits, reward, MPC intervals, ...). The calibration
# (configs/calibration.yaml, README) chose the paper's code's two-pedal action.
env:
  action: pedals
# Validation and test act as the policy trained: drawn from its own distribution at its
# checkpoint's std (calibration 2, docs/calibration.md; the paper's protocol: the mean).
evaluation: sampled
learner:           # what every learner reads (algorithm: ppo or recurrent_ppo)
  learning_rate: 3.0e-4
  gamma: 0.999
  max_grad_norm: 0.5
  net_arch: [500, 300, 100]
  activation: tanh
ppo:               # the PPO update
  n_steps: 2048
  batch_size: 128
  n_epochs: 5
  gae_lambda: 0.95
  clip_range: 0.2
  vf_coef: 0.5
  ent_coef: 0.01
exploration:       # fixed Gaussian std, lowered on a schedule, never learned
  initial: 0.1
  decrement: 0.025
  every: 500000
  floor: 0.025
  reading: std     # 'variance' reproduces the paper's code (std = sqrt(0.1))
  schedule: linear # the paper's line 0.1 - 0.025 per 5e5 steps, without the steps
validation:
  every_episodes: 100
  episodes: 20
  top_k: 3
  include_final: true   # also validate the final policy (see reasons)
  validated_k: 3        # and the checkpoints of the 3 best periodic validations
  seed: 100000
checkpoint_every: 50000
reasons:
  learner.learning_rate: >-
    The paper's 1e-5 did not learn within 3e5 steps in SB3 (specification §7 measurements);
    3e-4 did, with the mask scaled to [0, 1].
  observation_scale: >-
    With the raw 0-255 mask the networks saturate; scaling inside the policy keeps the
    env's observation space as the paper's.
  ppo.batch_size: >-
    Not stated by the paper; 128 instead of SB3's 64 halves the per-minibatch overhead,
    and learned the task as fast in a 3e5-step probe.
  ppo.n_epochs: >-
    Not stated by the paper; 5 instead of SB3's 10. The update's forward and backward
    passes through the 500-300-100 networks are compute-bound and cost about as much as
    simulating and acting; halving the epochs keeps the study within an hour on two
    cores. The agents reached their success plateau within the first quarter of the
    budget with 10 epochs, so the budget absorbs the slower learning per step.
  validation.include_final: >-
    The paper's rule picks among the checkpoints of the three highest training returns.
    Here those came from the early, std-0.1 phase, where the stochastic policy brakes by
    its noise and the deterministic one (used for testing) drove into the leader (the
    first full study: experiment 1's three candidates had 0 % validation success while
    its final policy had 100 %). The final policy is validated as a fourth candidate; the
    same validation rule then chooses.
  env.action: >-
    The paper's code, not its text: two outputs, throttle and brake, each mapped to
    [0, 1], the larger applied. The calibration (README; results/calibration*): at 2e6
    steps both actions met the criterion on seed 1 (signed 100 % success, speed 0.93 of
    idm_true; pedals 90 %, 1.01), but with one value training collapsed once the std
    reached its floor (every training episode stuck from 1.55e6 steps), while the pedal
    agent's training success rose steadily to 75-88 %.
  evaluation: >-
    Calibration 2 (docs/calibration.md; results/calibration2): acting by its mean, experiment 1
    met the criterion on e (success, reach, speed) in 2 of 12 points and seeds, and in 4
    others the same checkpoints succeeded in 80-100 % sampled where their mean collided every
    time; its test success swung with the seed (7, 62, 100 % over seeds 1-3 of the first
    3-seed study). Sampled, in validation and test,
    every point met the criterion on e on both seeds (90-100 % success, in reach 100 %, speed
    0.94-1.01 of idm_true's), and a chosen checkpoint sampled on fresh episodes of its
    training env succeeded as in its test (30 of 30). Tested as trained (within 15 points of
    the 100 training episodes before the checkpoint) still failed on every seed, by 18-57
    points, the checkpoint testing better: those episodes span 50-80 updates, and the
    policy changes from one update to the next.
  exploration.schedule: >-
    The paper's values ("reduced linearly") on a line instead of steps: with steps, one
    seed's training collapsed at the 1.5e6-step drop from 0.05 to 0.025 (a 2e6-step
    probe of the default study). Every calibration point used the line.
  validation.validated_k: >-
    The paper validates every 100 episodes; the 3 best of those validated checkpoints are
    candidates beside the top-3 by training return, whose deterministic policies mostly
    collided in validation. Both stage-2 calibration models were such checkpoints
    (episodes 900 and 1,800, validated at 100 % and 65 %), not the final policies.
  leaders.cruise_speed: >-
    The paper's code drove the vehicles ahead at 25 % of Town 2's 30 km/h (about
    2.1 m/s); at the first decided 4 m/s the agents crawled 44-84 m behind, beyond the mask's
    40 m, so perception could not matter. At 2.1 m/s every calibration point kept the
    front vehicle in the mask's reach in 100 % of the late steps.
