"""PPO with a fixed exploration std and the critic run once per rollout, not per step.

The paper's policy samples with a fixed, scheduled std, so a rollout step needs only the
actor's mean. Stable-Baselines3 also runs the critic and builds a ``Normal``
distribution at every step; at batch size 1 on the 500-300-100 networks that is
about three quarters of the policy's cost per step. Here a rollout step runs the actor
alone, and the critic's values of the rollout's observations come from one batched
pass when the rollout is complete, before returns and advantages are computed. The
values, log-probabilities and advantages are those SB3 would compute; only the order
of work changes.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

LOG_SQRT_2PI = math.log(math.sqrt(2.0 * math.pi))


class FixedStdPolicy(ActorCriticPolicy):
    """An actor-critic policy whose rollout step (``forward``) runs the actor only.

    ``forward`` returns NaN as the values: :class:`DeferredValuePPO` fills them in for the
    whole rollout at once. It calls the layers' ``forward`` directly (the same operations
    without ``nn.Module``'s call machinery) and reuses ``exp(±log_std)`` while ``log_std``
    is unchanged. Everything else (``evaluate_actions``, ``predict``, ``predict_values``)
    is SB3's.
    """

    _std_version: int = -1
    _std_terms: tuple[torch.Tensor, torch.Tensor] | None = None

    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        mean = self.actor_mean(obs)
        std, inverse = self._std_and_inverse()
        noise = 0.0 if deterministic else std * torch.randn_like(mean)
        actions = mean + noise
        log_prob = gaussian_log_prob(actions, mean, self.log_std, inverse)
        values = torch.full((obs.shape[0], 1), float("nan"))
        return actions, values, log_prob

    def actor_mean(self, obs: torch.Tensor) -> torch.Tensor:
        """The actor's mean action: what SB3's ``extract_features``, ``forward_actor``
        and ``action_net`` compute, operation for operation."""
        x = self.pi_features_extractor.forward(
            preprocess_obs(obs, self.observation_space, normalize_images=self.normalize_images))
        for layer in self.mlp_extractor.policy_net:
            x = layer.forward(x)
        return self.action_net.forward(x)

    def _std_and_inverse(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``exp(log_std)`` and ``exp(−log_std)``, recomputed when ``log_std`` changes."""
        version = self.log_std._version
        if self._std_terms is None or version != self._std_version:
            self._std_terms = (self.log_std.exp(), torch.exp(-self.log_std))
            self._std_version = version
        return self._std_terms


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor,
                      inverse_std: torch.Tensor | None = None) -> torch.Tensor:
    """Log-density of ``actions`` under a diagonal Gaussian, summed over action dims
    (``inverse_std``: ``exp(−log_std)`` if already at hand)."""
    inverse = torch.exp(-log_std) if inverse_std is None else inverse_std
    z = (actions - mean) * inverse
    return (-0.5 * z * z - log_std - LOG_SQRT_2PI).sum(dim=-1)


class DeferredValuePPO(PPO):
    """SB3's PPO with :class:`FixedStdPolicy`: after each rollout, the critic's values of
    all its observations in one batch, then returns and advantages from those."""

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                         rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        if not isinstance(self.policy, FixedStdPolicy):
            raise TypeError("DeferredValuePPO needs a FixedStdPolicy")
        complete = super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        if complete:
            fill_values(self.policy, rollout_buffer)
            with torch.no_grad():
                last = self.policy.predict_values(obs_as_tensor(self._last_obs, self.device))
            rollout_buffer.compute_returns_and_advantage(last_values=last,
                                                         dones=self._last_episode_starts)
        return complete


def fill_values(policy: ActorCriticPolicy, buffer: RolloutBuffer) -> None:
    """The critic's value of every observation in a full rollout buffer, in place."""
    steps, envs = buffer.values.shape
    flat = buffer.observations.reshape(steps * envs, *buffer.obs_shape)
    with torch.no_grad():
        values = policy.predict_values(torch.as_tensor(flat, device=policy.device))
    buffer.values[:] = values.cpu().numpy().reshape(steps, envs).astype(np.float32)
