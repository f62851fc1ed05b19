# Experiment 1: PPO trained on scenario 1 (correct perception, no uncertainty information).
# Everything else: base.yaml (keys: agent/config.py, ExperimentConfig).
base: base.yaml
name: exp1
scenario: 1
