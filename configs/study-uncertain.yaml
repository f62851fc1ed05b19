# The second study scenario: traffic whose presence is uncertain (the paper's scenario,
# configs/study.yaml, stays the default reproduction). The same experiments and
# protocol; every experiment's env takes sumo_scenario/data/uncertain.sumocfg and draws,
# per episode from its seed, none to three leaders ahead at gaps from 3 m to beyond the
# mask's reach, their cruise speeds and braking, and whether the follower is there
# (sumo_scenario.config.TrafficDraws; the values are its defaults). Oncoming cars are
# SUMO's own randomness (a vTypeDistribution, probabilistic departures).
# Calibration (docs/calibration.md): chosen on the redundancy diagnostic and E1's
# criterion only, never H4-H6.
# Run: pudrive study configs/study-uncertain.yaml
output: runs/study-uncertain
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
  reasons:
    env.traffic: >-
      The second scenario: in the paper's scene the mask gives the perturbation away
      (held-out accuracy for "f1 hidden" 100 % under idm_true), so being told cannot
      add much; here the traffic ahead is drawn per episode.
