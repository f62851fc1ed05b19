"""PPO training throughput on the real env against a null env with identical spaces.

Both runs use the experiment's network, hyperparameters and number of envs (vectorised as
in training: one env in the trainer's process, more each in a worker process); the null
env returns zeros and ends an episode every 800 steps. The ratio says how much of training
time the simulation costs.

Usage: python benchmarks/train_throughput.py [--config configs/exp3.yaml] [--steps N]
       [--repeats R]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from agent.config import load_experiment
from agent.envs import EnvFactory, vectorize
from agent.policy import configure_torch, make_model


class NullEnv(gym.Env):
    """The real env's spaces, no simulation."""

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box):
        self.observation_space = observation_space
        self.action_space = action_space
        self._zeros = np.zeros(observation_space.shape, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._zeros.copy(), {}

    def step(self, action):
        self._t += 1
        return self._zeros.copy(), 0.0, self._t >= 800, False, {}


class NullFactory:
    def __init__(self, observation_space, action_space):
        self.spaces = (observation_space, action_space)

    def __call__(self):
        return NullEnv(*self.spaces)


def rate(config, factory, steps: int) -> float:
    venv = vectorize([factory for _ in range(config.n_envs)], config.seed)
    model = make_model(config, venv, None)
    model.learn(config.ppo.n_steps * config.n_envs)  # warm-up: one rollout and update
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    elapsed = time.perf_counter() - start
    venv.close()
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/exp3.yaml")
    parser.add_argument("--steps", type=int, default=16384)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    configure_torch()
    config = load_experiment(args.config)
    real = EnvFactory(config.env_config_dict())
    probe = real()
    null = NullFactory(probe.observation_space, probe.action_space)
    probe.close()
    real_rates, null_rates = [], []
    for _ in range(args.repeats):
        real_rates.append(rate(config, real, args.steps))
        null_rates.append(rate(config, null, args.steps))
    r, n = statistics.median(real_rates), statistics.median(null_rates)
    print(f"config {args.config}: {config.n_envs} envs, batch {config.ppo.batch_size}, "
          f"{config.ppo.n_epochs} epochs, medians of {args.repeats}")
    print(f"PPO on the real env: {r:8.0f} steps/s")
    print(f"PPO on a null env:   {n:8.0f} steps/s")
    print(f"ratio real / null:   {r / n:8.2f}")


if __name__ == "__main__":
    main()
