"""Environments as the agent sees them: through Gymnasium only, each SUMO in a process.

libsumo holds one simulation per process, so training envs run in ``SubprocVecEnv``
workers and validation or test envs in a worker of their own.
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import SubprocVecEnv

log = logging.getLogger("pudrive")
ENV_ID = "UncertainPerception-v0"
LOST = "lost"  # the outcome of an episode cut short by a SUMO failure
START_METHOD = "forkserver"


class EnvFactory:
    """A picklable ``() -> gym.Env`` for the registered id with an env config dict.

    :param restart: wrap the env in :class:`RestartOnFailure` (training envs)
    """

    def __init__(self, config: dict[str, Any], restart: bool = False):
        self.config = config
        self.restart = restart

    def __call__(self) -> gym.Env:
        import sumo_scenario  # noqa: F401 - registers the id in a fresh process

        env = gym.make(ENV_ID, config=self.config)
        return RestartOnFailure(env) if self.restart else env


class RestartOnFailure(gym.Wrapper):
    """Turns a SUMO failure mid-episode into a lost, truncated episode.

    The step that fails returns the first observation of a fresh episode (SUMO restarted)
    with ``truncated=True`` and ``info["outcome"] = "lost"``; the failure is logged.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.lost = 0

    def step(self, action):
        from sumo_scenario.errors import SimulationError

        try:
            return self.env.step(action)
        except SimulationError as exc:
            self.lost += 1
            log.warning("%s; restarting SUMO, episode lost (%d so far in this env)",
                        exc, self.lost)
            obs, info = self.env.reset()
            return obs, 0.0, False, True, {**info, "outcome": LOST, "error": str(exc)}


def training_env(config: dict[str, Any], n_envs: int, seed: int) -> SubprocVecEnv:
    """``n_envs`` training envs in worker processes, seeded ``seed``, ``seed + 1``, …"""
    venv = SubprocVecEnv([EnvFactory(config, restart=True) for _ in range(n_envs)],
                         start_method=START_METHOD)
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
