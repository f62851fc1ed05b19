study:
  output: runs/study-priced-seeds/points/p002__seed-3
  experiments:
  - exp1.yaml
  - exp2.yaml
  - exp3.yaml
  workers: 0
  cores: 2
  test_workers: 2
  driver_parts: runs/study-priced-seeds/driver_parts
  test:
    episodes: 200
    cases:
    - a
    - b
    - c
    - d
    - e
    - mpc
    - blind
    condition4: true
    seed: 200000
    traces: 3
    information_controls: true
    both_ways:
    - e
    - mpc
    - blind
    reference_drivers:
    - idm_true
    - idm_mask
    - idm_informed
    - blind_best
    blind_search:
      speeds:
      - 0.5
      - 0.75
      - 1.0
      - 1.25
      - 1.5
      - 1.75
      - 2.0
      - 2.25
      - 2.5
      - 2.75
      - 3.0
      - 3.25
      - 3.5
      - 3.75
      - 4.0
      - 4.25
      - 4.5
      - 4.75
      - 5.0
      - 5.25
      - 5.5
      - 5.75
      - 6.0
      - 6.25
      - 6.5
      - 6.75
      - 7.0
      - 7.25
      - 7.5
      - 7.75
      - 8.0
      episodes: 20
  redundancy:
    episodes: 40
    seed: 300000
    train_share: 0.7
    every: 1
  overrides:
    env:
      sumo:
        sumocfg: sumo_scenario/data/uncertain.sumocfg
      traffic: {}
      limits:
        t_max: 2500
      reward:
        beta_tilde: 5.0
        alpha: 1000.0
      action: signed
    policy: beta_learned
    exploration:
      initial: 0.37
    evaluation: sampled
    learner:
      normalize_observations: true
      normalize_rewards: true
      lr_schedule: linear
    ppo:
      target_kl: 0.02
      ent_coef: 0.0
      gae_lambda: 0.99
    reasons:
      env.traffic: 'The uncertain traffic: in the paper''s scene the mask gives the
        perturbation away and a blind constant speed succeeds in every episode (results/task-calibration-paper),
        so neither seeing nor being told can be worth anything there.'
      env.limits.t_max: With the paper's 7500 steps a clean drive earns about 0.4
        points per second saved, so seeing (31 s sooner) is worth 5 % of the return;
        2500 steps (the route at 0.6 m/s) prices time (results/task-calibration, results/task-calibration-fine).
      env.reward.beta_tilde: 'The time bonus''s weight: 5 instead of 2 makes the time
        saved by seeing worth 17 % of idm_true''s return and by being told 7.5 % (criteria
        i and ii); the smallest weight of the fine grid that meets all four criteria.'
      env.reward.alpha: "A collision's price: 1000 instead of 50, so that a large\
        \ time bonus does not make crashing cheap (criterion iv: the best blind speed\
        \ collides in 7 %); the smallest of the fine grid that meets all four with\
        \ \u03B2\u0303 5."
      env.action: 'One signed value (throttle for a >= 0, brake below) instead of
        two pedals: the axis a Beta policy draws on, as Roach''s PPO drives (agent/learners/beta.py).'
      policy: 'A Beta policy whose alpha and beta (each 1 + softplus of the actor''s
        output) are learned (Chou et al. 2017; Roach): every sample is a valid action,
        none clipped. The learner calibration''s closest point to criterion 3 (docs/calibration.md,
        p019-p020).'
      exploration.initial: The calibration's stabilised learner's starting std (0.37);
        with beta_learned the concentration is learned and this only sets the unused
        fixed-concentration buffer.
      evaluation: 'Validated, selected and tested as it trained, drawing from the
        Beta (seeded by the episode): on three of four MPC agents the Beta''s mean,
        never taken in training, drove faster and collided more than its draws (docs/calibration.md,
        p004-p007).'
      learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous
        control).
      learner.normalize_rewards: 'SB3''s VecNormalize: returns near 1000 with a -1000
        cliff at gamma 0.999 make the critic''s targets large.'
      learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
      ppo.target_kl: Stop an update's epochs once its approximate KL passes 1.5 x
        0.02 (SB3's rule; RL Zoo's PPO configs use 0.01-0.05).
      ppo.ent_coef: 'No entropy bonus (SB3''s, RL Zoo''s and CleanRL''s default on
        continuous control): with the project''s 0.01 the learned spread grew over
        training (docs/calibration.md, p000-p001).'
      ppo.gae_lambda: 'GAE''s lambda 0.99 instead of 0.95: with the critic explaining
        little of the return, advantages that lean on the observed returns passed
        criterion 3 on E1 and E2 on both seeds at 1e6 where 0.95 did not (docs/calibration.md,
        p017-p018).'
  scripted_only: false
experiments:
  exp1:
    name: exp1
    condition: 1
    seed: 3
    total_steps: 2000000
    n_envs: 1
    observation_scale: true
    env:
      action: signed
      sumo:
        sumocfg: sumo_scenario/data/uncertain.sumocfg
      traffic: {}
      limits:
        t_max: 2500
      reward:
        beta_tilde: 5.0
        alpha: 1000.0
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
      gae_lambda: 0.99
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
    evaluation: sampled
    policy: beta_learned
    algorithm: ppo
    recurrent:
      lstm_hidden_size: 256
      n_lstm_layers: 1
      shared_lstm: false
      enable_critic_lstm: true
    checkpoint_every: 50000
    reasons:
      learner.learning_rate: "The paper's 1e-5 did not learn within 3e5 steps in SB3\
        \ (specification \xA77 measurements); 3e-4 did, with the mask scaled to [0,\
        \ 1]."
      observation_scale: With the raw 0-255 mask the networks saturate; scaling inside
        the policy keeps the env's observation space as the paper's.
      ppo.batch_size: Not stated by the paper; 128 instead of SB3's 64 halves the
        per-minibatch overhead, and learned the task as fast in a 3e5-step probe.
      ppo.n_epochs: Not stated by the paper; 5 instead of SB3's 10. The update's forward
        and backward passes through the 500-300-100 networks are compute-bound and
        cost about as much as simulating and acting; halving the epochs keeps the
        study within an hour on two cores. The agents reached their success plateau
        within the first quarter of the budget with 10 epochs, so the budget absorbs
        the slower learning per step.
      validation.include_final: 'The paper''s rule picks among the checkpoints of
        the three highest training returns. Here those came from the early, std-0.1
        phase, where the stochastic policy brakes by its noise and the deterministic
        one (used for testing) drove into the leader (the first full study: experiment
        1''s three candidates had 0 % validation success while its final policy had
        100 %). The final policy is validated as a fourth candidate; the same validation
        rule then chooses.'
      env.action: 'One signed value (throttle for a >= 0, brake below) instead of
        two pedals: the axis a Beta policy draws on, as Roach''s PPO drives (agent/learners/beta.py).'
      evaluation: 'Validated, selected and tested as it trained, drawing from the
        Beta (seeded by the episode): on three of four MPC agents the Beta''s mean,
        never taken in training, drove faster and collided more than its draws (docs/calibration.md,
        p004-p007).'
      exploration.schedule: 'The paper''s values ("reduced linearly") on a line instead
        of steps: with steps, one seed''s training collapsed at the 1.5e6-step drop
        from 0.05 to 0.025 (a 2e6-step probe of the default study). Every calibration
        point used the line.'
      validation.validated_k: The paper validates every 100 episodes; the 3 best of
        those validated checkpoints are candidates beside the top-3 by training return,
        whose deterministic policies mostly collided in validation. Both stage-2 calibration
        models were such checkpoints (episodes 900 and 1,800, validated at 100 % and
        65 %), not the final policies.
      leaders.cruise_speed: The paper's code drove the vehicles ahead at 25 % of Town
        2's 30 km/h (about 2.1 m/s); at the first decided 4 m/s the agents crawled
        44-84 m behind, beyond the mask's 40 m, so perception could not matter. At
        2.1 m/s every calibration point kept the front vehicle in the mask's reach
        in 100 % of the late steps.
      env.traffic: 'The uncertain traffic: in the paper''s scene the mask gives the
        perturbation away and a blind constant speed succeeds in every episode (results/task-calibration-paper),
        so neither seeing nor being told can be worth anything there.'
      env.limits.t_max: With the paper's 7500 steps a clean drive earns about 0.4
        points per second saved, so seeing (31 s sooner) is worth 5 % of the return;
        2500 steps (the route at 0.6 m/s) prices time (results/task-calibration, results/task-calibration-fine).
      env.reward.beta_tilde: 'The time bonus''s weight: 5 instead of 2 makes the time
        saved by seeing worth 17 % of idm_true''s return and by being told 7.5 % (criteria
        i and ii); the smallest weight of the fine grid that meets all four criteria.'
      env.reward.alpha: "A collision's price: 1000 instead of 50, so that a large\
        \ time bonus does not make crashing cheap (criterion iv: the best blind speed\
        \ collides in 7 %); the smallest of the fine grid that meets all four with\
        \ \u03B2\u0303 5."
      policy: 'A Beta policy whose alpha and beta (each 1 + softplus of the actor''s
        output) are learned (Chou et al. 2017; Roach): every sample is a valid action,
        none clipped. The learner calibration''s closest point to criterion 3 (docs/calibration.md,
        p019-p020).'
      exploration.initial: The calibration's stabilised learner's starting std (0.37);
        with beta_learned the concentration is learned and this only sets the unused
        fixed-concentration buffer.
      learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous
        control).
      learner.normalize_rewards: 'SB3''s VecNormalize: returns near 1000 with a -1000
        cliff at gamma 0.999 make the critic''s targets large.'
      learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
      ppo.target_kl: Stop an update's epochs once its approximate KL passes 1.5 x
        0.02 (SB3's rule; RL Zoo's PPO configs use 0.01-0.05).
      ppo.ent_coef: 'No entropy bonus (SB3''s, RL Zoo''s and CleanRL''s default on
        continuous control): with the project''s 0.01 the learned spread grew over
        training (docs/calibration.md, p000-p001).'
      ppo.gae_lambda: 'GAE''s lambda 0.99 instead of 0.95: with the critic explaining
        little of the return, advantages that lean on the observed returns passed
        criterion 3 on E1 and E2 on both seeds at 1e6 where 0.95 did not (docs/calibration.md,
        p017-p018).'
  exp2:
    name: exp2
    condition: 2
    seed: 3
    total_steps: 2000000
    n_envs: 1
    observation_scale: true
    env:
      action: signed
      sumo:
        sumocfg: sumo_scenario/data/uncertain.sumocfg
      traffic: {}
      limits:
        t_max: 2500
      reward:
        beta_tilde: 5.0
        alpha: 1000.0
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
      gae_lambda: 0.99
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
    evaluation: sampled
    policy: beta_learned
    algorithm: ppo
    recurrent:
      lstm_hidden_size: 256
      n_lstm_layers: 1
      shared_lstm: false
      enable_critic_lstm: true
    checkpoint_every: 50000
    reasons:
      learner.learning_rate: "The paper's 1e-5 did not learn within 3e5 steps in SB3\
        \ (specification \xA77 measurements); 3e-4 did, with the mask scaled to [0,\
        \ 1]."
      observation_scale: With the raw 0-255 mask the networks saturate; scaling inside
        the policy keeps the env's observation space as the paper's.
      ppo.batch_size: Not stated by the paper; 128 instead of SB3's 64 halves the
        per-minibatch overhead, and learned the task as fast in a 3e5-step probe.
      ppo.n_epochs: Not stated by the paper; 5 instead of SB3's 10. The update's forward
        and backward passes through the 500-300-100 networks are compute-bound and
        cost about as much as simulating and acting; halving the epochs keeps the
        study within an hour on two cores. The agents reached their success plateau
        within the first quarter of the budget with 10 epochs, so the budget absorbs
        the slower learning per step.
      validation.include_final: 'The paper''s rule picks among the checkpoints of
        the three highest training returns. Here those came from the early, std-0.1
        phase, where the stochastic policy brakes by its noise and the deterministic
        one (used for testing) drove into the leader (the first full study: experiment
        1''s three candidates had 0 % validation success while its final policy had
        100 %). The final policy is validated as a fourth candidate; the same validation
        rule then chooses.'
      env.action: 'One signed value (throttle for a >= 0, brake below) instead of
        two pedals: the axis a Beta policy draws on, as Roach''s PPO drives (agent/learners/beta.py).'
      evaluation: 'Validated, selected and tested as it trained, drawing from the
        Beta (seeded by the episode): on three of four MPC agents the Beta''s mean,
        never taken in training, drove faster and collided more than its draws (docs/calibration.md,
        p004-p007).'
      exploration.schedule: 'The paper''s values ("reduced linearly") on a line instead
        of steps: with steps, one seed''s training collapsed at the 1.5e6-step drop
        from 0.05 to 0.025 (a 2e6-step probe of the default study). Every calibration
        point used the line.'
      validation.validated_k: The paper validates every 100 episodes; the 3 best of
        those validated checkpoints are candidates beside the top-3 by training return,
        whose deterministic policies mostly collided in validation. Both stage-2 calibration
        models were such checkpoints (episodes 900 and 1,800, validated at 100 % and
        65 %), not the final policies.
      leaders.cruise_speed: The paper's code drove the vehicles ahead at 25 % of Town
        2's 30 km/h (about 2.1 m/s); at the first decided 4 m/s the agents crawled
        44-84 m behind, beyond the mask's 40 m, so perception could not matter. At
        2.1 m/s every calibration point kept the front vehicle in the mask's reach
        in 100 % of the late steps.
      env.traffic: 'The uncertain traffic: in the paper''s scene the mask gives the
        perturbation away and a blind constant speed succeeds in every episode (results/task-calibration-paper),
        so neither seeing nor being told can be worth anything there.'
      env.limits.t_max: With the paper's 7500 steps a clean drive earns about 0.4
        points per second saved, so seeing (31 s sooner) is worth 5 % of the return;
        2500 steps (the route at 0.6 m/s) prices time (results/task-calibration, results/task-calibration-fine).
      env.reward.beta_tilde: 'The time bonus''s weight: 5 instead of 2 makes the time
        saved by seeing worth 17 % of idm_true''s return and by being told 7.5 % (criteria
        i and ii); the smallest weight of the fine grid that meets all four criteria.'
      env.reward.alpha: "A collision's price: 1000 instead of 50, so that a large\
        \ time bonus does not make crashing cheap (criterion iv: the best blind speed\
        \ collides in 7 %); the smallest of the fine grid that meets all four with\
        \ \u03B2\u0303 5."
      policy: 'A Beta policy whose alpha and beta (each 1 + softplus of the actor''s
        output) are learned (Chou et al. 2017; Roach): every sample is a valid action,
        none clipped. The learner calibration''s closest point to criterion 3 (docs/calibration.md,
        p019-p020).'
      exploration.initial: The calibration's stabilised learner's starting std (0.37);
        with beta_learned the concentration is learned and this only sets the unused
        fixed-concentration buffer.
      learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous
        control).
      learner.normalize_rewards: 'SB3''s VecNormalize: returns near 1000 with a -1000
        cliff at gamma 0.999 make the critic''s targets large.'
      learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
      ppo.target_kl: Stop an update's epochs once its approximate KL passes 1.5 x
        0.02 (SB3's rule; RL Zoo's PPO configs use 0.01-0.05).
      ppo.ent_coef: 'No entropy bonus (SB3''s, RL Zoo''s and CleanRL''s default on
        continuous control): with the project''s 0.01 the learned spread grew over
        training (docs/calibration.md, p000-p001).'
      ppo.gae_lambda: 'GAE''s lambda 0.99 instead of 0.95: with the critic explaining
        little of the return, advantages that lean on the observed returns passed
        criterion 3 on E1 and E2 on both seeds at 1e6 where 0.95 did not (docs/calibration.md,
        p017-p018).'
  exp3:
    name: exp3
    condition: 3
    seed: 3
    total_steps: 2000000
    n_envs: 1
    observation_scale: true
    env:
      action: signed
      sumo:
        sumocfg: sumo_scenario/data/uncertain.sumocfg
      traffic: {}
      limits:
        t_max: 2500
      reward:
        beta_tilde: 5.0
        alpha: 1000.0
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
      gae_lambda: 0.99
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
    evaluation: sampled
    policy: beta_learned
    algorithm: ppo
    recurrent:
      lstm_hidden_size: 256
      n_lstm_layers: 1
      shared_lstm: false
      enable_critic_lstm: true
    checkpoint_every: 50000
    reasons:
      learner.learning_rate: "The paper's 1e-5 did not learn within 3e5 steps in SB3\
        \ (specification \xA77 measurements); 3e-4 did, with the mask scaled to [0,\
        \ 1]."
      observation_scale: With the raw 0-255 mask the networks saturate; scaling inside
        the policy keeps the env's observation space as the paper's.
      ppo.batch_size: Not stated by the paper; 128 instead of SB3's 64 halves the
        per-minibatch overhead, and learned the task as fast in a 3e5-step probe.
      ppo.n_epochs: Not stated by the paper; 5 instead of SB3's 10. The update's forward
        and backward passes through the 500-300-100 networks are compute-bound and
        cost about as much as simulating and acting; halving the epochs keeps the
        study within an hour on two cores. The agents reached their success plateau
        within the first quarter of the budget with 10 epochs, so the budget absorbs
        the slower learning per step.
      validation.include_final: 'The paper''s rule picks among the checkpoints of
        the three highest training returns. Here those came from the early, std-0.1
        phase, where the stochastic policy brakes by its noise and the deterministic
        one (used for testing) drove into the leader (the first full study: experiment
        1''s three candidates had 0 % validation success while its final policy had
        100 %). The final policy is validated as a fourth candidate; the same validation
        rule then chooses.'
      env.action: 'One signed value (throttle for a >= 0, brake below) instead of
        two pedals: the axis a Beta policy draws on, as Roach''s PPO drives (agent/learners/beta.py).'
      evaluation: 'Validated, selected and tested as it trained, drawing from the
        Beta (seeded by the episode): on three of four MPC agents the Beta''s mean,
        never taken in training, drove faster and collided more than its draws (docs/calibration.md,
        p004-p007).'
      exploration.schedule: 'The paper''s values ("reduced linearly") on a line instead
        of steps: with steps, one seed''s training collapsed at the 1.5e6-step drop
        from 0.05 to 0.025 (a 2e6-step probe of the default study). Every calibration
        point used the line.'
      validation.validated_k: The paper validates every 100 episodes; the 3 best of
        those validated checkpoints are candidates beside the top-3 by training return,
        whose deterministic policies mostly collided in validation. Both stage-2 calibration
        models were such checkpoints (episodes 900 and 1,800, validated at 100 % and
        65 %), not the final policies.
      leaders.cruise_speed: The paper's code drove the vehicles ahead at 25 % of Town
        2's 30 km/h (about 2.1 m/s); at the first decided 4 m/s the agents crawled
        44-84 m behind, beyond the mask's 40 m, so perception could not matter. At
        2.1 m/s every calibration point kept the front vehicle in the mask's reach
        in 100 % of the late steps.
      env.traffic: 'The uncertain traffic: in the paper''s scene the mask gives the
        perturbation away and a blind constant speed succeeds in every episode (results/task-calibration-paper),
        so neither seeing nor being told can be worth anything there.'
      env.limits.t_max: With the paper's 7500 steps a clean drive earns about 0.4
        points per second saved, so seeing (31 s sooner) is worth 5 % of the return;
        2500 steps (the route at 0.6 m/s) prices time (results/task-calibration, results/task-calibration-fine).
      env.reward.beta_tilde: 'The time bonus''s weight: 5 instead of 2 makes the time
        saved by seeing worth 17 % of idm_true''s return and by being told 7.5 % (criteria
        i and ii); the smallest weight of the fine grid that meets all four criteria.'
      env.reward.alpha: "A collision's price: 1000 instead of 50, so that a large\
        \ time bonus does not make crashing cheap (criterion iv: the best blind speed\
        \ collides in 7 %); the smallest of the fine grid that meets all four with\
        \ \u03B2\u0303 5."
      policy: 'A Beta policy whose alpha and beta (each 1 + softplus of the actor''s
        output) are learned (Chou et al. 2017; Roach): every sample is a valid action,
        none clipped. The learner calibration''s closest point to criterion 3 (docs/calibration.md,
        p019-p020).'
      exploration.initial: The calibration's stabilised learner's starting std (0.37);
        with beta_learned the concentration is learned and this only sets the unused
        fixed-concentration buffer.
      learner.normalize_observations: SB3's VecNormalize (RL Zoo's PPO on continuous
        control).
      learner.normalize_rewards: 'SB3''s VecNormalize: returns near 1000 with a -1000
        cliff at gamma 0.999 make the critic''s targets large.'
      learner.lr_schedule: RL Zoo's PPO decays the rate linearly to 0.
      ppo.target_kl: Stop an update's epochs once its approximate KL passes 1.5 x
        0.02 (SB3's rule; RL Zoo's PPO configs use 0.01-0.05).
      ppo.ent_coef: 'No entropy bonus (SB3''s, RL Zoo''s and CleanRL''s default on
        continuous control): with the project''s 0.01 the learned spread grew over
        training (docs/calibration.md, p000-p001).'
      ppo.gae_lambda: 'GAE''s lambda 0.99 instead of 0.95: with the critic explaining
        little of the return, advantages that lean on the observed returns passed
        criterion 3 on E1 and E2 on both seeds at 1e6 where 0.95 did not (docs/calibration.md,
        p017-p018).'
