# The uncertain-traffic scenario's calibration study (the information issue): experiment
# 1 alone on the drawn traffic, tested on correct perception (e) and the blind control
# beside idm_true, with the redundancy diagnostic under idm_true's and the trained E1's
# states. Its two criteria, and only these: held-out accuracy for "f1 hidden" from the
# uninformed observation <= 75 % (both drivers' states), and E1's criterion on e
# (success >= 80 %, front vehicle in reach >= 90 %, speed >= 0.85 of idm_true's).
# Never H4-H6. Run: pudrive study configs/study-uncertain-calibration.yaml
output: runs/study-uncertain-calibration
experiments: [exp1.yaml]
workers: 1
test:
  episodes: 20
  cases: [e, blind]
  condition4: false
  seed: 200000
  traces: 1
  reference_drivers: [idm_true]
redundancy: {episodes: 40}
overrides:
  env:
    sumo: {sumocfg: sumo_scenario/data/uncertain.sumocfg}
    traffic: {}
  reasons:
    env.traffic: >-
      The second scenario: in the paper's scene the mask gives the perturbation away,
      so being told cannot add much; here the traffic ahead is drawn per episode.
