"""How a trained policy acts: its mean action (deterministic) or draws from its own
distribution (sampled), as ``policy(obs, info) -> action`` for the episodes."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

#: ``policy(obs, info) -> action``; learned policies use only ``obs``, the true-state
#: reference driver reads ``info``.
Policy = Callable[[np.ndarray, dict], np.ndarray]


#: Entropy mixed with an episode's seed for a sampled policy's noise, so that it is a
#: stream of its own beside the env's (``UncertainPerceptionEnv.reset``).
NOISE_STREAM = 0x5A3D1E



def _mean_action(policy) -> Callable[[np.ndarray], np.ndarray]:
    """``obs -> mean action`` (float32, unclipped) of an SB3 actor-critic policy, for
    this project's policy (:class:`agent.learners.gaussian.FixedStdPolicy`) without building the
    action distribution (together half of the cost per step)."""
    mean_of = getattr(policy, "actor_mean", None) or (
        lambda batch: policy.get_distribution(batch).get_actions(deterministic=True))

    def mean(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return mean_of(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0)).numpy()[0]

    return mean


def deterministic_policy(policy) -> Policy:
    """The mean action of an SB3 actor-critic policy for one observation, clipped to the
    action space: what ``model.predict(obs, deterministic=True)`` returns, without its
    input checks."""
    low, high = policy.action_space.low, policy.action_space.high
    mean = _mean_action(policy)

    def act(obs: np.ndarray, info: dict) -> np.ndarray:
        return np.clip(mean(obs), low, high)

    return act


class SampledPolicy:
    """Actions drawn from the policy's own distribution as it trained, clipped to the
    action space: the mean plus Gaussian noise at the fixed std (``exp(log_std)``, the
    exploration std its checkpoint trained with), or for a Beta policy
    (:class:`agent.learners.beta.BetaPolicy`) ``2x − 1`` with ``x ~ Beta(α, β)``. An episode's
    draws come from a generator seeded by its seed (:meth:`reset`), so they are the same
    whichever process runs it, and paired episodes share them."""

    def __init__(self, policy) -> None:
        self._policy = policy
        self._beta = hasattr(policy, "observation_parameters")
        if not self._beta:
            self._mean = _mean_action(policy)
            self._std = policy.log_std.detach().exp().numpy().astype(float)
        self._low, self._high = policy.action_space.low, policy.action_space.high
        self._rng: np.random.Generator | None = None

    def reset(self, seed: int) -> None:
        """Start the draws of the episode with ``seed``."""
        self._rng = np.random.default_rng([NOISE_STREAM, seed])

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self._rng is None:
            raise RuntimeError("reset(seed) before the first action")
        if self._beta:
            return np.clip(2.0 * self._rng.beta(*self._parameters(obs)) - 1.0,
                           self._low, self._high)
        noise = self._std * self._rng.standard_normal(self._std.shape)
        return np.clip(self._mean(obs) + noise, self._low, self._high)

    def _parameters(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.no_grad():
            alpha, beta = self._policy.observation_parameters(
                torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))
        return alpha.numpy()[0].astype(float), beta.numpy()[0].astype(float)
