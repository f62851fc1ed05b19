"""Environments as the agent sees them: through Gymnasium only.

libsumo holds one simulation per process. A single training env runs in the trainer's
own process (no inter-process round trip per step); several run in ``SubprocVecEnv``
workers. Validation and test episodes run in worker processes of their own
(:mod:`agent.evaluate.episodes`).
"""

from __future__ import annotations

import copy
import logging
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from agent.lifetime import worker_context
from sumo_scenario.config import EnvConfig

log = logging.getLogger("pudrive")
ENV_ID = "UncertainPerception-v0"
LOST = "lost"  # the outcome of an episode cut short by a SUMO failure


def make_env(config: EnvConfig, render_mode: str | None = None) -> gym.Env:
    """The registered env (``UncertainPerception-v0``) built in this process from
    ``config``: every env the agent trains, validates, tests or watches in."""
    import sumo_scenario  # noqa: F401 - registers the id in a fresh process

    return gym.make(ENV_ID, config=config, render_mode=render_mode)


class EnvFactory:
    """A picklable ``() -> gym.Env`` for the registered id with an env config.

    :param restart: wrap the env in :class:`RestartOnFailure` (training envs)
    """

    def __init__(self, config: EnvConfig, restart: bool = False):
        self.config = config
        self.restart = restart

    def __call__(self) -> gym.Env:
        env = make_env(self.config)
        return RestartOnFailure(EpisodeRecorder(env)) if self.restart else env


class WorkerEnv:
    """A factory called in a ``SubprocVecEnv`` worker: the worker dies with the process
    that made this object (:func:`agent.lifetime.die_with`), then builds ``factory``'s
    env."""

    def __init__(self, factory):
        import os

        self.factory = factory
        self.owner = os.getpid()

    def __call__(self) -> gym.Env:
        from agent.lifetime import die_with

        die_with(self.owner)
        return self.factory()


class EpisodeRecorder(gym.Wrapper):
    """Keeps what reproduces the current episode, so that a resumed training can bring a
    fresh env to exactly where the interrupted one was: the reset's arguments, the env's
    RNG state before it, and every action since (the env is deterministic given those).
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._record: dict[str, Any] = {"reset": {}, "rng": None}
        self._actions: list[np.ndarray] = []

    def reset(self, **kwargs):
        rng = None
        if kwargs.get("seed") is None:  # the episode seed is drawn from the env's RNG
            rng = copy.deepcopy(self.env.unwrapped.np_random.bit_generator.state)
        self._record = {"reset": dict(kwargs), "rng": rng}
        self._actions = []
        return self.env.reset(**kwargs)

    def step(self, action):
        self._actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def episode_record(self) -> dict[str, Any]:
        """What :meth:`replay_episode` needs (picklable)."""
        return {**self._record, "actions": [a.copy() for a in self._actions]}

    def replay_episode(self, record: dict[str, Any]) -> np.ndarray:
        """Reset as the recorded episode was reset and take its actions; returns the
        observation after the last one (the recorded episode's current observation)."""
        if record["rng"] is not None:
            self.env.unwrapped.np_random.bit_generator.state = copy.deepcopy(record["rng"])
        obs, _ = self.reset(**record["reset"])
        for action in record["actions"]:
            obs, _, terminated, truncated, _ = self.step(action)
            if terminated or truncated:
                raise RuntimeError("the replayed episode ended before its recorded actions "
                                   "did: the env is not the one that recorded them")
        return obs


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


def training_env(config: EnvConfig, n_envs: int, seed: int) -> VecEnv:
    """``n_envs`` training envs seeded ``seed``, ``seed + 1``, …"""
    return vectorize([EnvFactory(config, restart=True) for _ in range(n_envs)], seed)


def vectorize(factories: list, seed: int) -> VecEnv:
    """A vector env of ``factories``' envs: one runs in this process, more each in a
    worker process. Seeded ``seed``, ``seed + 1``, …"""
    if len(factories) == 1:
        venv: VecEnv = InProcessVecEnv(factories)
    else:
        venv = SubprocVecEnv([WorkerEnv(f) for f in factories],
                             start_method=worker_context().get_start_method())
    venv.seed(seed)
    return venv
