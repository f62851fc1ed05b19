"""Environments as the agent sees them: through Gymnasium only.

libsumo holds one simulation per process. A single training env runs in the trainer's
own process (no inter-process round trip per step); several run in ``SubprocVecEnv``
workers. Validation and test episodes run in worker processes of their own
(:mod:`agent.evaluation`).
"""

from __future__ import annotations

import logging
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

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


class InProcessVecEnv(DummyVecEnv):
    """``DummyVecEnv`` without its per-step deep copies: the env builds a fresh info dict
    every step, so nothing the caller keeps is overwritten later, and a Box observation
    buffer needs a plain array copy."""

    def step_wait(self):
        for i, env in enumerate(self.envs):
            obs, reward, terminated, truncated, info = env.step(self.actions[i])
            self.buf_rews[i] = reward
            self.buf_dones[i] = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self.buf_infos[i] = info
            self._save_obs(i, obs)
        return (self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones),
                list(self.buf_infos))

    def _obs_from_buf(self):
        if self.keys == [None]:
            return self.buf_obs[None].copy()
        return super()._obs_from_buf()


def training_env(config: dict[str, Any], n_envs: int, seed: int) -> VecEnv:
    """``n_envs`` training envs seeded ``seed``, ``seed + 1``, …"""
    return vectorize([EnvFactory(config, restart=True) for _ in range(n_envs)], seed)


def vectorize(factories: list, seed: int) -> VecEnv:
    """A vector env of ``factories``' envs: one runs in this process, more each in a
    worker process. Seeded ``seed``, ``seed + 1``, …"""
    if len(factories) == 1:
        venv: VecEnv = InProcessVecEnv(factories)
    else:
        venv = SubprocVecEnv(factories, start_method=START_METHOD)
    venv.seed(seed)
    return venv
