# Experiment 1: PPO trained in condition 1, the paper's scenario 1
# (correct perception, no uncertainty information).
# Everything else: base.yaml (keys: agent/config.py, ExperimentConfig).
base: base.yaml
name: exp1
condition: 1
