# Experiment 2: PPO trained in condition 2, the paper's scenario 2
# (perturbed perception (MPC), no uncertainty information).
# Everything else: base.yaml (keys: agent/config.py, ExperimentConfig).
base: base.yaml
name: exp2
condition: 2
