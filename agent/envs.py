"""Environments as the agent sees them: through Gymnasium only, each SUMO in a process.

libsumo holds one simulation per process, so training envs run in ``SubprocVecEnv``
workers and validation or test envs in a worker of their own.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import SubprocVecEnv

ENV_ID = "UncertainPerception-v0"
START_METHOD = "forkserver"


class EnvFactory:
    """A picklable ``() -> gym.Env`` for the registered id with an env config dict."""

    def __init__(self, config: dict[str, Any]):
        self.config = config

    def __call__(self) -> gym.Env:
        import sumo_scenario  # noqa: F401 - registers the id in a fresh process

        return gym.make(ENV_ID, config=self.config)


def training_env(config: dict[str, Any], n_envs: int, seed: int) -> SubprocVecEnv:
    """``n_envs`` training envs in worker processes, seeded ``seed``, ``seed + 1``, …"""
    venv = SubprocVecEnv([EnvFactory(config) for _ in range(n_envs)], start_method=START_METHOD)
    venv.seed(seed)
    return venv


class RemoteEnv:
    """One env in a worker process, with the plain Gymnasium ``reset``/``step`` calls
    (no auto-reset), for validation and test episodes."""

    def __init__(self, config: dict[str, Any]):
        self._venv = SubprocVecEnv([EnvFactory(config)], start_method=START_METHOD)
        self.observation_space = self._venv.observation_space
        self.action_space = self._venv.action_space

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        return self._venv.env_method("reset", seed=seed, options=options)[0]

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return self._venv.env_method("step", action)[0]

    def close(self) -> None:
        self._venv.close()
