"""PPO whose rollout step runs the actor alone, its bookkeeping done once per rollout.

Stable-Baselines3's rollout step runs the actor and the critic and builds the action's
distribution at every step, and its loop copies and reshapes each step's data; at batch
size 1 on the paper's 500-300-100 networks that costs more than the actor itself. Here a
rollout step runs the actor alone, through numpy copies of its layers (torch's fixed
cost per operation is most of the actor's time at batch 1), draws the action from the
policy's distribution with torch's generator, as SB3 does, and writes the buffer's row in
place; the log-probabilities and the critic's values of the rollout come from one batched
pass each when it is complete, before returns and advantages are computed.

A policy that rolls out this way has two methods: ``numpy_actor()`` (its actor's output
layer on a float32 numpy batch of observations, through copies of the current
parameters: :func:`agent.learners.numpy_layers.numpy_actor`) and
``rollout_record(steps, shape)`` (a :class:`RolloutRecord` that draws each step's action
and keeps what its log-probability needs): the Gaussians of :mod:`agent.learners.gaussian`
and the Betas of :mod:`agent.learners.beta`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from agent.learners.numpy_layers import NumpyForward


class RolloutRecord(Protocol):
    """One rollout's draws: each step's action, and their log-probabilities at the end."""

    def draw(self, step: int, obs: np.ndarray, actor: NumpyForward | None) -> np.ndarray:
        """The action for the observations ``obs`` of rollout step ``step``, drawn from
        the policy's distribution (its actor's output through ``actor`` if given, else
        through torch's layers); kept for :meth:`fill_log_probs`."""

    def fill_log_probs(self, buffer: RolloutBuffer) -> None:
        """The buffer's log-probabilities of the drawn actions, in place."""


class DeferredValuePPO(PPO):
    """SB3's PPO with a leaner rollout loop (module doc).

    A rollout step draws its action through the policy's :class:`RolloutRecord`, steps
    the env and writes the buffer's row in place. What the step does not need waits for
    the rollout to be complete: the log-probabilities of its actions (one batched pass of
    the same element-wise operations, with each step's own distribution) and the critic's
    values (one batched pass), then returns and advantages. The buffer, the random draws
    and the callbacks' calls are those of SB3's ``collect_rollouts``; callbacks see the
    step's ``new_obs``, ``actions``, ``clipped_actions``, ``rewards``, ``dones`` and
    ``infos`` in ``self.locals`` (not yet its values or log-probabilities).

    The actor's output comes from numpy copies of its layers taken as the rollout starts
    (the parameters change only in the update), equal to torch's up to float32 rounding.
    With ``numpy_acting`` False the rollout acts through torch's layers (the Gaussian
    then trains exactly as SB3's loop does, bit for bit: tests/test_ppo_rollout.py).
    """

    #: Act through numpy copies of the actor's layers (False: torch's own layers).
    numpy_acting: bool = True

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                         rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        policy = self.policy
        if not hasattr(policy, "rollout_record"):
            raise TypeError(f"DeferredValuePPO cannot roll out a {type(policy).__name__}: "
                            "it has no rollout_record")
        if not isinstance(self.action_space, spaces.Box) or policy.squash_output:
            raise TypeError("DeferredValuePPO needs an unsquashed Box action space")
        policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        record = policy.rollout_record(n_rollout_steps, rollout_buffer.actions.shape[1:])
        actor = policy.numpy_actor() if self.numpy_acting else None
        for step in range(n_rollout_steps):
            if not self._rollout_step(env, callback, rollout_buffer, record, step, actor):
                return False
        record.fill_log_probs(rollout_buffer)
        fill_values(policy, rollout_buffer)
        with torch.no_grad():
            last = policy.predict_values(obs_as_tensor(self._last_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=last,
                                                     dones=self._last_episode_starts)
        callback.on_rollout_end()
        return True

    def train(self) -> None:
        """SB3's update; with an entropy coefficient of 0 the policy reports its entropy
        without differentiating it, where the gradient it would add is zeros."""
        set_entropy_gradient = getattr(self.policy, "set_entropy_gradient", None)
        if set_entropy_gradient is not None:
            set_entropy_gradient(self.ent_coef != 0)
        super().train()

    def _rollout_step(self, env: VecEnv, callback: BaseCallback, buffer: RolloutBuffer,
                      record: RolloutRecord, step: int, actor: NumpyForward | None) -> bool:
        """Draw (through ``actor`` if given), step the envs, call back and write row
        ``step``; False if a callback stops training."""
        actions = record.draw(step, self._last_obs, actor)
        clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)
        new_obs, rewards, dones, infos = env.step(clipped_actions)
        self.num_timesteps += env.num_envs
        callback.update_locals({"new_obs": new_obs, "actions": actions,
                                "clipped_actions": clipped_actions, "rewards": rewards,
                                "dones": dones, "infos": infos})
        if not callback.on_step():
            return False
        self._update_info_buffer(infos, dones)
        self._bootstrap_timeouts(rewards, dones, infos)
        _write_row(buffer, step, self._last_obs, actions, rewards, self._last_episode_starts)
        self._last_obs = new_obs
        self._last_episode_starts = dones
        return True

    def _bootstrap_timeouts(self, rewards: np.ndarray, dones: np.ndarray,
                            infos: list[dict]) -> None:
        """SB3's handling of truncated episodes: add the discounted critic's value of the
        terminal observation to the step's reward, in place."""
        for i, done in enumerate(dones):
            info = infos[i]
            if (done and info.get("terminal_observation") is not None
                    and info.get("TimeLimit.truncated", False)):
                terminal = self.policy.obs_to_tensor(info["terminal_observation"])[0]
                with torch.no_grad():
                    value = self.policy.predict_values(terminal)[0]
                rewards[i] += self.gamma * value


def _write_row(buffer: RolloutBuffer, step: int, obs: np.ndarray, actions: np.ndarray,
               rewards: np.ndarray, episode_starts: np.ndarray) -> None:
    """What ``RolloutBuffer.add`` writes, except the values and log-probabilities."""
    buffer.observations[step] = obs
    buffer.actions[step] = actions.reshape(buffer.actions.shape[1:])
    buffer.rewards[step] = rewards
    buffer.episode_starts[step] = episode_starts
    buffer.pos = step + 1
    buffer.full = buffer.pos == buffer.buffer_size


def fill_values(policy: ActorCriticPolicy, buffer: RolloutBuffer) -> None:
    """The critic's value of every observation in a full rollout buffer, in place."""
    steps, envs = buffer.values.shape
    flat = buffer.observations.reshape(steps * envs, *buffer.obs_shape)
    with torch.no_grad():
        values = policy.predict_values(torch.as_tensor(flat, device=policy.device))
    buffer.values[:] = values.cpu().numpy().reshape(steps, envs).astype(np.float32)
