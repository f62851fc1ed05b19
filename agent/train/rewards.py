"""The training rewards' normalisation (``learner.normalize_rewards``): SB3's
``VecNormalize`` on the rewards only, lean at one env.

SB3 scales each step's rewards by the running std of the discounted return and updates
that std at every step through numpy calls on one-element arrays, and deep-copies the
observations it does not normalise: at batch size 1 that costs more than the rest of a
lean rollout step's bookkeeping. :class:`RewardScaling` does the same arithmetic, in the
same order, on Python floats (IEEE doubles, as numpy's), so its rewards and statistics
are ``VecNormalize``'s bit for bit (tests/test_stabilisers.py).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from agent.config import ExperimentConfig


class RewardScaling(VecNormalize):
    """``VecNormalize(norm_obs=False, norm_reward=True)`` whose step, for one env, updates
    the return's running mean and variance and scales and clips the reward on floats
    (``RunningMeanStd.update`` with a batch of one: its variance is 0;
    ``normalize_reward``'s division by a float64 std, then float32) and passes the
    observations through uncopied (the envs return fresh arrays); for more envs, SB3's
    own step."""

    def __init__(self, venv: VecEnv, clip_reward: float, gamma: float):
        super().__init__(venv, training=True, norm_obs=False, norm_reward=True,
                         clip_reward=clip_reward, gamma=gamma)

    def step_wait(self) -> VecEnvStepReturn:
        if self.num_envs != 1 or self.norm_obs or not self.norm_reward:
            return super().step_wait()
        obs, rewards, dones, infos = self.venv.step_wait()
        self.old_obs, self.old_reward = obs, rewards
        reward = float(rewards[0])
        if self.training:
            self.returns[0] = float(self.returns[0]) * self.gamma + reward
            self._update_one(float(self.returns[0]))
        scaled = reward / math.sqrt(float(self.ret_rms.var) + self.epsilon)
        normalized = np.array([min(max(scaled, -self.clip_reward), self.clip_reward)],
                              dtype=np.float32)
        if dones[0]:
            self.returns[0] = 0.0
        return obs, normalized, dones, infos

    def _update_one(self, value: float) -> None:
        """``RunningMeanStd.update_from_moments(value, 0.0, 1)``, operation for operation
        (less its products by the batch's count 1 and its sum with the batch's zero
        variance, which change no value)."""
        rms = self.ret_rms
        mean, var, count = float(rms.mean), float(rms.var), float(rms.count)
        delta = value - mean
        total = count + 1.0
        rms.mean = np.float64(mean + delta / total)
        rms.var = np.float64((var * count + delta * delta * count / total) / total)
        rms.count = total


def reward_scaling(config: ExperimentConfig, venv: VecEnv) -> VecEnv:
    """The training envs, their rewards normalised if the config says so
    (``learner.normalize_rewards``)."""
    p = config.learner
    if not p.normalize_rewards:
        return venv
    return RewardScaling(venv, clip_reward=p.reward_clip, gamma=p.gamma)


def reward_scaling_state(venv: VecEnv) -> dict[str, Any] | None:
    """What continues the reward normalisation exactly: the running statistics of the
    discounted return and each env's return so far (None without normalisation)."""
    if not isinstance(venv, VecNormalize):
        return None
    return {"ret_rms": copy.deepcopy(venv.ret_rms), "returns": venv.returns.copy()}
