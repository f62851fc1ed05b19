# Experiment 3: PPO trained in condition 3, the paper's scenario 3
# (perturbed perception (MPC), with uncertainty information).
# Everything else: base.yaml (keys: agent/config.py, ExperimentConfig).
base: base.yaml
name: exp3
condition: 3
