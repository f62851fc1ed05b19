# The learner calibration on the priced task: the stabilised learner
# (configs/study-priced-calibration.yaml) at 1e6 steps on two seeds, then the other
# policies and learners with the same stabilisers. Seed 1 of every learner runs first
# (about 70 min a point on two cores), then seed 2, RecurrentPPO last. Chosen by criterion 3 only (learned,
# converged, final and chosen policies alike; agent/analyse/learning.py), never by
# E3 - E2 or H1-H6.
# Run: pudrive sweep configs/learner-calibration.yaml
output: runs/learner-calibration
base: study-priced-calibration.yaml
points:
  - {seed: 1}
  # p000's learned std grew from 0.37 to 0.51-0.75 over its training under the entropy
  # bonus (ppo.ent_coef 0.01, the project's default); SB3, RL Zoo and CleanRL train a
  # learned std on continuous control with none
  - {seed: 1, ppo.ent_coef: 0.0}
  # p001 came closer to criterion 3 than p000 on every experiment (docs/calibration.md):
  # the other learners carry it too (RecurrentPPO last of them, an order only: its
  # trainings ran at about 60 steps/s each beside other work, a third of the others')
  - {seed: 1, ppo.ent_coef: 0.0, env.action: pedals}
  # p001's E2 failed criterion 3(a) on MPC (68 % against blind_best's 92 %), its critic
  # explaining little of its return (explained variance 0.08-0.30): one mask does not
  # tell a hidden leader from an empty road; the past masks of Roach's offsets (0.8,
  # 0.55, 0.3, 0.05 s back), each encoded to 16 features
  - {seed: 1, ppo.ent_coef: 0.0, env.history: [16, 11, 6, 1], learner.past_mask_features: 16}
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned}
  # p001's E3 failed criterion 3(b) on its selection, not its training: the chosen
  # checkpoint was the best of ten 20-episode validations, validated again on the same
  # 20 episodes; its candidates validated on 100 episodes of their own instead
  - {seed: 1, ppo.ent_coef: 0.0, validation.selection_episodes: 100}
  # E2 passed criterion 3(a) and (b) only with the past masks (p003), E3 only with the
  # learned Beta (p004): the two together
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, env.history: [16, 11, 6, 1],
     learner.past_mask_features: 16}
  # p004's E3 and E2 failed criterion 3(c), and E2 3(a), acting with the Beta's mean:
  # their last training episodes, drawn from the Beta, succeeded in 96 % and 82 %, the
  # final policies acting with the mean in 82 % and 48 %, and the chosen E2 in 75 % with
  # its mean but 95 % drawn (test/both_ways); the Beta acting as it trained (base.yaml's
  # evaluation), its training p004's step for step
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled}
  - {seed: 2, ppo.ent_coef: 0.0}
  - {seed: 2, ppo.ent_coef: 0.0, env.action: pedals}
  - {seed: 2, ppo.ent_coef: 0.0, env.history: [16, 11, 6, 1], learner.past_mask_features: 16}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned}
  # RecurrentPPO last of all (an order only): it trains at a fraction of the others'
  # speed, and criterion 3 needs every seed of the others first
  - {seed: 1, ppo.ent_coef: 0.0, algorithm: recurrent_ppo}
  - {seed: 2, ppo.ent_coef: 0.0, algorithm: recurrent_ppo}
  # p007 (the learned Beta acting as it trained) came closest to criterion 3 on seed 1
  # (the smallest worst miss: E1 and E2's (a) passing, E3's (b) and (c)); its seed 2, after the list above so that the
  # points keep their numbers
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled}
  # p014 failed criterion 3 (E2's (b), E3's (a)); its E2 and E3 trained to 78 % and 87 % success in their last tenth (seed 2),
  # collisions rising after the first half, on rollouts of 2,048 steps: about two
  # episodes of some 900 steps per update, so one update sees a collision or none. Four
  # times the rollout (ppo.n_steps 8192, about nine episodes; the same minibatches and
  # epochs, so the same gradient steps per sample), p007's learner otherwise
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.n_steps: 8192}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.n_steps: 8192}
  # p015 failed criterion 3 (E2's and E3's (a)); its MPC trainings did no better on the longer rollouts (E2 68 %, E3 90 % in the
  # last quarter; the critics' explained variance 0.07-0.41 after the first fifth): a
  # collision's cost reaches the speed chosen seconds before it only through a critic
  # that does not predict it, GAE's lambda 0.95 looking some 20 steps (1 s) ahead; lambda
  # 0.99 some 90 steps (4.5 s; 1 / (1 - gamma lambda)), the returns themselves carrying more
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99}
  # p017 failed criterion 3 on E3 alone ((a): 84 % against idm_informed's 98.5 %; (b): 14 %
  # stuck in its third quarter), its training still learning at 1e6 steps (success 18, 46,
  # 77, 87 % and stuck 66, 37, 14, 9 % by quarter; docs/calibration.md): the same learner
  # at the paper's budget of 2e6 steps (the learning rate's linear decay stretched over it)
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     total_steps: 2000000}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     total_steps: 2000000}
  # p017 and p018 failed criterion 3 on E3 alone ((a) on both seeds: 84 % and 78 % against
  # idm_informed's 98.5 %), their critics explaining almost none of the return (explained
  # variance -0.17 to 0.07 by fifth of p018's E3 training, -0.11 to 0.32 of its E2's): the
  # return still to come depends on the distance left and the time bonus's remaining
  # weight, which the observation does not show. The critic reads both
  # (env.critic_state), the actor what it read before. p021 failed criterion 3 on all
  # three experiments (docs/calibration.md), so p022 was not run
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     env.critic_state: true}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     env.critic_state: true}
  # With lambda 0.99 the MPC experiments fail criterion 3(a) (E3 on both seeds at 1e6,
  # E2 and E3 on seed 2 at 2e6), each driving faster than its scripted driver and
  # colliding more. The scripted driver told that f1 is hidden brakes for f1 where it was
  # last seen; one mask has no "last seen". The past masks of Roach's offsets (each
  # encoded to 16 features) give the agent that memory: with them E3's training was the
  # best of any point (p006: 100 % in its last tenth). p023 failed criterion 3 on E3 ((a):
  # 80 % against 98.5 %; docs/calibration.md), so p024 was stopped in its first minute
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     env.history: [16, 11, 6, 1], learner.past_mask_features: 16}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     env.history: [16, 11, 6, 1], learner.past_mask_features: 16}
  # Every MPC training of lambda 0.99 failed criterion 3(a) with a critic that explains
  # almost none of its return (median explained variance by quarter of p020's E2 -0.04
  # to 0.05, E3 0.04 to 0.10; E1 0.09 to 0.27) and, on seed 2, E3's validations level at
  # 60-63 % over the second million steps (a longer budget is not what it lacks). At
  # gamma 0.999 the discounted return spans 1000 steps (50 s), the whole episode: it
  # depends on the distance left and the time bonus's weight, which the observation does
  # not show, and the critic reading them (p021) did worse. SB3's and RL Zoo's PPO default
  # gamma 0.99 spans 100 steps (5 s, with lambda 0.99 an advantage of some 50 steps),
  # enough to stop from the priced task's speeds: p017's learner at gamma 0.99. p025
  # failed criterion 3 on all three experiments (docs/calibration.md), so p026 was not run
  - {seed: 1, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     learner.gamma: 0.99}
  - {seed: 2, ppo.ent_coef: 0.0, policy: beta_learned, evaluation: sampled, ppo.gae_lambda: 0.99,
     learner.gamma: 0.99}
executor: local
workers: 1
retries: 1
